# force_sensor_driver node parameters (force_graph.params.load_schema): one declaration each.
preset: {type: str, default: lord1993, choices: [lord1993, modern],
         description: "lord1993: the Lord 15-50 of Volpe & Khosla (416 Hz sets, clumped transfers); modern: 1-7 kHz"}
set_rate: {type: float, default: 0.0, unit: Hz, range: [0.0, 7000.0], description: "set rate; 0: the preset's (416 / 1000)"}
noise_force: {type: float, default: 0.1, unit: N, range: [0.0, 10.0], description: "equivalent force noise rms (sec. 6.2)"}
seed: {type: int, default: 0, range: [0, 2147483647], description: "seed of noise, bias, timing and fault draws"}
decimation: {type: str, default: all, description: "'all', '300hz' (keep 3 of 4, sec. 6.2) or 'K/N'"}
output_frame: {type: str, default: ft_sensor, choices: [ft_sensor, tool0, base_link], description: "frame_id of /ft_sensor/wrench"}
sensor_frame_id: {type: str, default: ft_sensor, description: "frame_id required on /sim/wrench; gauges frame_id"}
tare_sets: {type: int, default: 32, range: [1, 100000], description: "sets averaged per tare"}
tare_max_force: {type: float, default: 3.0, unit: N, range: [0.0, 1000.0],
                 description: "a tare is refused while the output force exceeds this (it would zero a contact force; 0: never refuse)"}
compensate_tool: {type: bool, default: true, description: "subtract the tool weight (eqs 28-33)"}
tool_mass: {type: float, default: 0.57, unit: kg, range: [0.0, 50.0], description: "m_e (sec. 6.2)"}
tool_com_offset: {type: float, default: 0.041, unit: m, range: [0.0, 1.0], description: "l_e along sensor z (sec. 6.2)"}
tool_tip_offset: {type: float, default: 0.10, unit: m, range: [0.0, 1.0], description: "sensor origin -> tool0 along z"}
lowpass_order: {type: int, default: 0, choices: [0, 1, 2], description: "force low-pass order (0: off)"}
lowpass_cutoff: {type: float, default: 30.0, unit: Hz, range: [0.01, 3500.0], description: "low-pass -3 dB cut-off"}
gap_invalidates: {type: bool, default: false, description: "also drop the first set after lost sets"}
fault_drop: {type: float, default: 0.0, range: [0.0, 1.0], description: "probability a set is lost in transport"}
fault_duplicate: {type: float, default: 0.0, range: [0.0, 1.0], description: "probability a set arrives twice"}
input_timeout: {type: float, default: 0.1, unit: s, range: [0.0, 10.0], description: "older true wrench is invalid (0: never)"}
poll_period: {type: float, default: 0.001, unit: s, range: [0.0001, 0.1], description: "sim time: how often the sensor clock is looked at; realtime: the first look (then the node wakes at each set's 8th transfer)"}
diagnostics_period: {type: float, default: 1.0, unit: s, range: [0.05, 60.0], description: "/diagnostics period"}

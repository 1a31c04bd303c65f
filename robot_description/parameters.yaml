# robot_state_publisher node parameters (force_graph.params.load_schema): one declaration each; the
# cross-check (surface.normal) is in robot_description/node.py.  The tool.* defaults are robot_models.ToolParams'
# (test/unit/robot_description/test_parameters_yaml.py holds them equal).
publish_frequency: {type: float, default: 50.0, unit: Hz, range: [0.1, 10000.0], dynamic: true,
                    description: "maximum /tf rate (one per /joint_states sample at most)"}
tool.mass: {type: float, default: 0.57, unit: kg, range: [0.0, 50.0], description: "tool mass m_e"}
tool.com_offset: {type: float, default: 0.041, unit: m, range: [0.0, 1.0],
                  description: "tool centre of mass along ft_sensor z (l_e)"}
tool.tip_offset: {type: float, default: 0.1, unit: m, range: [0.0, 1.0],
                  description: "ft_sensor origin -> tool0 along ft_sensor z"}
surface.enabled: {type: bool, default: true, description: "add the contact surface link"}
surface.point: {type: list, default: [0.0, 0.0, 0.0], unit: m, range: [-10.0, 10.0], length: 3,
                description: "a point of the surface, frame base_link (sim_plant: 0, 0, contact.height)"}
surface.normal: {type: list, default: [0.0, 0.0, 1.0], range: [-1.0, 1.0], length: 3,
                 description: "surface normal, frame base_link"}

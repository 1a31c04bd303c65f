"""The whole graph in realtime: does every loop hold its rate, and where do the microseconds go?

    .venv/bin/python bench/graph_rates.py [--seconds 10] [--presets paper modern] [--no-recorder]
                                          [--no-baselines] [--fifo] [--out DIR]

``--fifo``: every node at ``fgraph up``'s SCHED_FIFO priority (plant and servo 60, ...), as the
realtime graph runs; without it, the normal scheduler.

Per preset it starts sim_plant (PUMA 560, realtime), force_sensor_driver, torque_servo
(robot:=puma560), dynamics_coefficients, opspace_controller and ``fgraph bag record`` of the
control topics as separate processes, lets them settle, and measures for ``--seconds``:

- per loop (sensor = /ft_sensor/wrench, torque servo = /actuator_command, opspace =
  /joint_torque_command, coefficients = /dynamics/coefficients, plant = /joint_states): achieved
  rate and missed-deadline fraction, from the writers' DDS source time stamps (a gap of g periods
  counts round(g) - 1 missed periods; the sensor uses its acquisition stamps, its transfers are
  clumped), and the CPU share of that loop's process (/proc utime + stime over the window);
- sensor -> amplifier-command latency: each /sim/wrench write w, the first /ft_sensor/wrench
  written after it, the first /joint_torque_command after that and the first /actuator_command
  after that (all DDS source stamps, one clock): its write time minus w -- what a timer-driven
  chain of loops adds, waits for the next tick included;
- coefficient age at use (OpspaceState.coefficients_age), messages lost by the recorder.

Baselines measured in the same run (bench/dds_latency.py's functions): a node -> node hop with
the wait-set executor, the bare Python UDP floor, and ddsperf (if installed) -- all on the
project's loopback-only Cyclone configuration.  Presets:

- paper: sensor 416 Hz (Lord 15-50), torque servo 500 Hz, opspace 200 Hz, coefficients 100 Hz
  (plant control period 2 ms);
- modern: sensor, torque servo and opspace 1 kHz, coefficients 500 Hz (plant 1 ms).

Prints one table and writes it to ``--out`` (default ``out/bench/graph_rates``).  Never asserts
timing.  Domain $ROS_DOMAIN_ID, else 100 + pid % 50.
"""
from __future__ import annotations

import argparse
import os
import re
import struct
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from force_graph import dds_config, progress, qos  # noqa: E402
from force_graph_bringup.up import REALTIME  # noqa: E402
from force_graph.launch import Graph, fgraph_argv  # noqa: E402
from force_graph.node import Node  # noqa: E402
from robot_models import PUMA560_JOINTS  # noqa: E402
from proc_stat import cpu_seconds  # noqa: E402 (bench/, the script's folder)

JOINTS = list(PUMA560_JOINTS)
PRESETS = {
    "paper": {"sensor": ("lord1993", 416.0), "servo": 500.0, "opspace": 200.0, "coefficients": 100.0, "plant": 500.0},
    "modern": {"sensor": ("modern", 1000.0), "servo": 1000.0, "opspace": 1000.0, "coefficients": 500.0,
               "plant": 1000.0},
}
# loop -> (topic, process label, time base: "src" DDS source stamp or "hdr" header stamp)
LOOPS = {"sensor": ("/ft_sensor/wrench", "force_sensor_driver", "hdr"),
         "torque servo": ("/actuator_command", "torque_servo", "src"),
         "opspace": ("/joint_torque_command", "opspace_controller", "src"),
         "coefficients": ("/dynamics/coefficients", "dynamics_coefficients", "src"),
         "plant": ("/joint_states", "sim_plant", "src")}
RECORDED = ["/joint_states", "/ft_sensor/wrench", "/joint_torque_command", "/actuator_command",
            "/dynamics/coefficients", "/opspace/state"]
TYPES = {"/ft_sensor/wrench": ("geometry_msgs/msg/WrenchStamped", qos.SENSOR_DATA),
         "/sim/wrench": ("geometry_msgs/msg/WrenchStamped", qos.DEFAULT),
         "/actuator_command": ("force_graph_msgs/msg/ActuatorCommand", qos.DEFAULT),
         "/joint_torque_command": ("force_graph_msgs/msg/JointTorqueCommand", qos.DEFAULT),
         "/dynamics/coefficients": ("force_graph_msgs/msg/DynamicsCoefficients", qos.DEFAULT),
         "/joint_states": ("sensor_msgs/msg/JointState", qos.DEFAULT)}
_HDR = struct.Struct("<iI")  # std_msgs/Header stamp right after the 4-byte encapsulation header


def _miss_fraction(t_ns: np.ndarray, rate: float, window_s: float) -> tuple[float, float]:
    """(achieved rate [Hz], missed periods / expected periods) from write or acquisition times."""
    if t_ns.size < 2:
        return 0.0, 1.0
    t = np.sort(t_ns)
    period = 1e9 / rate
    missed = np.maximum(np.rint(np.diff(t) / period) - 1, 0).sum()
    expected = max(rate * window_s, 1.0)
    return t.size / window_s, float(min(1.0, missed / expected))


def _first_after(t: np.ndarray, after: np.ndarray) -> np.ndarray:
    """For each value of ``after``, the first element of sorted ``t`` >= it (nan if none)."""
    idx = np.searchsorted(t, after, side="left")
    out = np.full(after.shape, np.nan)
    ok = idx < t.size
    out[ok] = t[idx[ok]]
    return out


def measure(domain: int, preset: str, seconds: float, settle: float, recorder: bool, out: Path,
            fifo: bool = False) -> dict:
    pr = PRESETS[preset]
    sensor_preset, sensor_rate = pr["sensor"]
    times = {topic: [] for topic in TYPES}
    ages = []
    with Graph(domain, log=lambda name, line: None) as g, \
            Node("graph_rates_probe", domain_id=domain, install_signal_handlers=False) as probe:
        recording = [False]

        def sink(topic, base):
            lst = times[topic]

            def cb(item):
                if recording[0]:
                    data, info = item
                    if base == "hdr":
                        sec, nsec = _HDR.unpack_from(data, 4)
                        lst.append(sec * 1_000_000_000 + nsec)
                        written.append(int(info.source_timestamp))
                    else:
                        lst.append(int(info.source_timestamp))
            written = times.setdefault(topic + "#written", [])
            return cb
        bases = {t: b for t, _, b in LOOPS.values()}
        for topic, (ros_type, profile) in TYPES.items():
            probe.create_subscription(ros_type, topic, sink(topic, bases.get(topic, "src")), profile,
                                      raw=True, inline=True)
        probe.create_subscription("force_graph_msgs/msg/OpspaceState", "/opspace/state",
                                  lambda m: recording[0] and ages.append(m.coefficients_age), qos.DEFAULT,
                                  inline=True)
        rec = None
        if recorder:
            bag = out / f"bag_{preset}"
            if bag.exists():
                import shutil
                shutil.rmtree(bag)
            rec = g.start_command(fgraph_argv("bag", "record", "-o", str(bag), *RECORDED), "recorder")
        prio = lambda n: {"realtime_priority": REALTIME[n]["realtime_priority"]} if fifo else {}
        procs = {
            "torque_servo": g.start("torque_servo", params={"mode": "realtime", "robot": "puma560", "joints": JOINTS,
                                                            "rate": pr["servo"], "diagnostics_period": 1.0,
                                                            **prio("torque_servo")}),
            "force_sensor_driver": g.start("force_sensor_driver", params={"preset": sensor_preset,
                                                                          "set_rate": sensor_rate,
                                                                          **prio("force_sensor_driver")}),
            "dynamics_coefficients": g.start("dynamics_coefficients", params={"mode": "realtime",
                                                                              "rate": pr["coefficients"],
                                                                              **prio("dynamics_coefficients")}),
            "opspace_controller": g.start("opspace_controller", params={"mode": "realtime", "rate": pr["opspace"],
                                                                        "coefficients_rate": pr["coefficients"],
                                                                        **prio("opspace_controller")}),
        }
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/ft_sensor/wrench", publishers=1, subscribers=1, timeout=60)
        subscribed = lambda: sum("subscribed to topic" in line for line in rec.lines)
        if rec:  # every recorded topic but /joint_states has its writer now
            g.wait(lambda: subscribed() >= len(RECORDED) - 1, 60, "the recorder's subscriptions")
        procs["sim_plant"] = g.start("sim_plant", params={"mode": "realtime", "control_period": 1.0 / pr["plant"],
                                                          "diagnostics_period": 1.0, **prio("sim_plant")})
        probe.spin(until=lambda: probe.subscriptions[0].received > 50, timeout=60)
        if rec:
            g.wait(lambda: subscribed() >= len(RECORDED), 60, "the recorder's /joint_states subscription")
        probe.spin(timeout=settle)
        g.check_alive()
        cpu0 = {k: cpu_seconds(p.popen.pid, 0.0) for k, p in procs.items()}
        if rec:
            cpu0["recorder"] = cpu_seconds(rec.popen.pid, 0.0)
        t0 = time.monotonic()
        recording[0] = True
        probe.spin(timeout=seconds)
        recording[0] = False
        window = time.monotonic() - t0
        cpu = {k: (cpu_seconds((procs.get(k) or rec).popen.pid, 0.0) - c) / window * 100 for k, c in cpu0.items()}
        g.check_alive()
        lost = None
        if rec:
            g.stop(rec, timeout=30)
            m = next((re.search(r"lost messages: (\d+) known", line) for line in rec.lines
                      if "lost messages:" in line), None)
            lost = int(m.group(1)) if m else None
    arr = {k: np.array(sorted(v), dtype=np.float64) for k, v in times.items()}
    loops = {}
    for name, (topic, proc, _base) in LOOPS.items():
        rate = {"sensor": sensor_rate, "torque servo": pr["servo"], "opspace": pr["opspace"],
                "coefficients": pr["coefficients"], "plant": pr["plant"]}[name]
        achieved, missed = _miss_fraction(arr[topic], rate, window)
        loops[name] = {"nominal": rate, "achieved": achieved, "missed": missed, "cpu": cpu.get(proc, float("nan")),
                       "process": proc}
    w = arr["/sim/wrench"]
    f = _first_after(arr["/ft_sensor/wrench#written"], w)  # the driver's write times, not its acquisition stamps
    j = _first_after(arr["/joint_torque_command"], np.nan_to_num(f, nan=np.inf))
    a = _first_after(arr["/actuator_command"], np.nan_to_num(j, nan=np.inf))
    lat = (a - w)[np.isfinite(a - w)] / 1e3
    ages_us = np.array(ages) * 1e6
    pct = lambda x, q: float(np.percentile(x, q)) if x.size else float("nan")
    return {"preset": preset, "window_s": window, "loops": loops, "cpu": cpu, "recorder_lost": lost,
            "lat_us": (pct(lat, 50), pct(lat, 99), float(lat.max()) if lat.size else float("nan")),
            "age_us": (pct(ages_us, 50), pct(ages_us, 99), float(ages_us.max()) if ages_us.size else float("nan"))}


def baselines(domain: int, seconds: float) -> dict:
    import dds_latency
    return {"hop": dds_latency.run_ours(domain, 1000.0, seconds, "waitset"),
            "udp": dds_latency.run_python_udp(1000.0, seconds, 47600 + os.getpid() % 300),
            "ddsperf": dds_latency.run_ddsperf(domain, 1000.0, seconds)}


def table(results: list[dict], base: dict | None, command: str) -> str:
    L = [f"command: {command}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", "",
         "| preset | quantity | nominal | achieved / p50 | missed / p99 | max | CPU [%] |",
         "|---|---|---|---|---|---|---|"]
    for r in results:
        p = r["preset"]
        for name, lp in r["loops"].items():
            L.append(f"| {p} | {name} rate [Hz] ({lp['process']}) | {lp['nominal']:.0f} | {lp['achieved']:.1f} | "
                     f"{lp['missed'] * 100:.2f} % | - | {lp['cpu']:.0f} |")
        lat, age = r["lat_us"], r["age_us"]
        L.append(f"| {p} | sensor -> amplifier command [us] | - | {lat[0]:.0f} | {lat[1]:.0f} | {lat[2]:.0f} | - |")
        L.append(f"| {p} | coefficient age at use [us] | - | {age[0]:.0f} | {age[1]:.0f} | {age[2]:.0f} | - |")
        lost = "-" if r["recorder_lost"] is None else str(r["recorder_lost"])
        cpu = r["cpu"].get("recorder", float("nan"))
        L.append(f"| {p} | recorder: messages lost | 0 | {lost} | - | - | {cpu:.0f} |")
    if base:
        h, u, c = base["hop"], base["udp"], base["ddsperf"]
        L.append(f"| baseline | node -> node hop, waitset [us] | - | {h['p50']:.0f} | {h['p99']:.0f} | "
                 f"{h['max']:.0f} | - |")
        L.append(f"| baseline | bare Python UDP floor [us] | - | {u['p50']:.0f} | {u['p99']:.0f} | "
                 f"{u['max']:.0f} | - |")
        if c:
            L.append(f"| baseline | ddsperf ping-pong / 2 [us] | - | {c['p50']:.0f} | {c['p99']:.0f} | "
                     f"{c['max']:.0f} | - |")
        else:
            L.append("| baseline | ddsperf [us] | - | not installed | - | - | - |")
        L.append(f"| baseline | hop / UDP floor [x] | 2 / 3 (p50 / p99 targets) | {h['p50'] / u['p50']:.1f} | "
                 f"{h['p99'] / u['p99']:.1f} | - | - |")
    L.append("")
    L.append("missed = periods without an output (write-time gaps of g periods count round(g) - 1) / expected; "
             "sensor -> amplifier = /sim/wrench write -> first /ft_sensor/wrench write after -> first "
             "/joint_torque_command write after -> first /actuator_command write after; CPU = process share of "
             "one core")
    return "\n".join(L)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="measurement window per preset [s]")
    ap.add_argument("--settle", type=float, default=2.0, help="run before measuring [s]")
    ap.add_argument("--presets", nargs="+", choices=sorted(PRESETS), default=["paper", "modern"])
    ap.add_argument("--no-recorder", action="store_true", help="without fgraph bag record")
    ap.add_argument("--no-baselines", action="store_true", help="skip the hop / UDP / ddsperf baselines")
    ap.add_argument("--fifo", action="store_true", help="each node at fgraph up's SCHED_FIFO priority "
                    "(force_graph_bringup.up.REALTIME; refused without the privilege, as the nodes' warnings say)")
    ap.add_argument("--out", type=Path, default=Path("out/bench/graph_rates"), help="output directory")
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    domain = dds_config.free_domain_id(100, 50)
    command = " ".join([Path(sys.executable).name, *sys.argv])
    with progress.Bar(len(args.presets) + (0 if args.no_baselines else 1), "graph rates", "run") as bar:
        base = None if args.no_baselines else baselines(domain, min(args.seconds, 5.0))
        bar.update()  # an update past the total (--no-baselines) only clamps
        results = []
        for p in args.presets:
            results.append(measure(domain, p, args.seconds, args.settle, not args.no_recorder, out, args.fifo))
            bar.update()
    text = table(results, base, command)
    print(text, flush=True)
    (out / "graph_rates.md").write_text(text + "\n")
    progress.done([out], file=sys.stderr)  # stderr: stdout is the table, byte for byte
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

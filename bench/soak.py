"""Soak: the graph in realtime for ``--seconds`` (default 600) with ``fgraph bag record`` running;
prints and writes (``--out``, default out/bench/soak/soak.json) what a long run must keep flat:

- deadline misses: sim_plant periods stepped without the servo's answer to their own state
  (``late_command_periods / steps``), periods at 0 V for want of a fresh command (the amplifier
  watchdog, ``stale_command_periods``), the servo's missed samples and timer overruns, torque_servo
  watchdog trips, sim_plant's dropped periods (real-time factor < 1).  Nodes run with the
  realtime priorities of `fgraph up` (force_graph_bringup.up.REALTIME);
- latency: probe receive time - ActuatorCommand stamp (the system-clock stamp of the sensor sample it
  answers): sensor sample -> command received, p50 / p99 / max;
- memory: RSS of every node process from /proc/<pid>/status each ``--sample-period``; growth per
  minute is the least-squares slope over the run after ``--settle`` s (flat: |slope| small);
- recorder loss: the recorder's own summary (lost known, received vs recorded).

``--graph arm``: the full PUMA 560 graph (sim_plant, torque_servo, force_sensor_driver,
dynamics_coefficients, opspace_controller holding its start pose); ``--graph rig``: Pfeffer's joint-3
rig with the square-wave commander (light: the CI smoke).  Figures measured on a shared, loaded
machine are not rates of the design.  Never asserts.  Domain $ROS_DOMAIN_ID, else 150 + pid % 50.

    .venv/bin/python bench/soak.py [--seconds 600] [--graph arm|rig] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import re
import signal
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from force_graph import dds_config  # noqa: E402
from force_graph_bringup.commanders import commander_argv  # noqa: E402
from experiments.common.output import DEFAULT_ROOT, out_dir  # noqa: E402
from force_graph_bringup.up import REALTIME  # noqa: E402
from force_graph.clock import stamp_to_ns  # noqa: E402
from force_graph.fault_inject import DiagnosticsWatch, rss_bytes  # noqa: E402
from force_graph.launch import Graph, fgraph_argv  # noqa: E402
from force_graph.node import Node  # noqa: E402
from robot_models import PUMA560_JOINTS  # noqa: E402

PUMA_JOINTS = list(PUMA560_JOINTS)
RECORDED = ["/joint_states", "/actuator_command", "/joint_torque_command", "/diagnostics"]


def start_graph(g: Graph, kind: str, bag: Path, diag_period: float):
    rec = g.start_command(fgraph_argv("bag", "record", "-o", str(bag), "--flush-interval", "0.5", *RECORDED),
                          "recorder")
    g.wait(lambda: any(line.startswith("recording to") for line in rec.lines), 30, "recorder start")
    def d(node: str) -> dict:                  # realtime mode and priority as `fgraph up` runs them
        return {**REALTIME[node], "diagnostics_period": diag_period}
    if kind == "rig":
        g.start("torque_servo", params=d("torque_servo"))
        g.start_command(commander_argv("/", {"control_period": 0.002}), "commander")
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=2, timeout=60)
        g.start("sim_plant", params={**d("sim_plant"), "robot": "rig_free"})
    else:
        g.start("torque_servo", params={**d("torque_servo"), "robot": "puma560", "joints": PUMA_JOINTS,
                                        "command_timeout": 7.5})   # as the paper preset: 3 opspace periods
        g.start("force_sensor_driver", params=d("force_sensor_driver"))
        g.start("dynamics_coefficients", params=d("dynamics_coefficients"))
        g.start("opspace_controller", params=d("opspace_controller"))
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=2, timeout=90)
        g.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=90)
        g.start("sim_plant", params={**d("sim_plant"), "robot": "puma560"})
    return rec


def _int(d: dict, key: str) -> int:
    return int(float(d.get(key, 0) or 0))


def soak(seconds: float, kind: str, out: Path, domain: int, settle: float = 3.0,
         sample_period: float = 1.0, log=print) -> dict:
    out = out_dir(out)
    bag = out / "bag"
    if bag.exists():
        import shutil
        shutil.rmtree(bag)
    ages: list[int] = []
    rss: dict[str, list[tuple[float, int]]] = {}
    with Graph(domain, log=lambda name, line: None) as g, \
            Node("soak_probe", domain_id=domain, install_signal_handlers=False) as probe:
        diag = DiagnosticsWatch(probe)
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command",
                                  lambda m: ages.append(time.time_ns() - stamp_to_ns(m.header.stamp)), inline=True)
        rec = start_graph(g, kind, bag, min(sample_period, 1.0))
        probe.spin(until=lambda: len(ages) > 50, timeout=120)
        g.check_alive()
        probe.spin(timeout=settle)
        nodes = {p.name: p for p in g.procs if p.name != "recorder"}
        first = {fq: dict(v) for fq, v in diag.latest.items()}
        n_age0, t0 = len(ages), time.monotonic()
        while time.monotonic() - t0 < seconds:
            t = time.monotonic() - t0
            for name, p in list(nodes.items()) + [("recorder", rec)]:
                if p.alive:
                    rss.setdefault(name, []).append((t, rss_bytes(p.popen.pid)))
            probe.spin(timeout=min(sample_period, max(0.0, seconds - t)))
        g.check_alive()
        last = {fq: dict(v) for fq, v in diag.latest.items()}
        window_ages = np.array(ages[n_age0:], dtype=float) * 1e-9
        alive = {name: p.alive for name, p in nodes.items()}
        rec.signal(signal.SIGINT)
        rec.popen.wait(60)
        g.wait(lambda: any(line.startswith("lost messages") for line in rec.lines), 10, "recorder summary")
    text = rec.output()
    lost = re.search(r"lost messages: (\d+) known \(received (\d+)", text)
    recorded = re.search(r"recorded (\d+) messages", text)

    def delta(node, key):
        return _int(last.get(node, {}), key) - _int(first.get(node, {}), key)
    steps = delta("/sim_plant", "steps")
    stale = delta("/sim_plant", "stale_command_periods")
    late = delta("/sim_plant", "late_command_periods")
    memory = {}
    for name, series in rss.items():
        t, b = np.array(series, dtype=float).T
        slope = float(np.polyfit(t, b, 1)[0]) * 60.0 if len(t) > 2 else float("nan")
        half = t >= t[-1] / 2                         # after warm-up (caches, allocator pools)
        slope2 = float(np.polyfit(t[half], b[half], 1)[0]) * 60.0 if half.sum() > 2 else float("nan")
        memory[name] = {"rss_start_mb": b[0] / 2**20, "rss_end_mb": b[-1] / 2**20, "rss_max_mb": b.max() / 2**20,
                        "growth_mb_per_min": slope / 2**20, "growth_2nd_half_mb_per_min": slope2 / 2**20,
                        "samples": int(len(t))}
    report = {
        "graph": kind, "seconds": seconds, "domain": domain, "alive": alive,
        "plant_steps": steps, "stale_command_periods": stale, "late_command_periods": late,
        "deadline_miss_rate": late / steps if steps else float("nan"),
        "plant_dropped_periods": delta("/sim_plant", "dropped_periods"),
        "plant_real_time_factor": float(last.get("/sim_plant", {}).get("real_time_factor", "nan")),
        "servo_missed_samples": delta("/torque_servo", "missed_samples"),
        "servo_watchdog_trips": delta("/torque_servo", "watchdog_trips"),
        "servo_timer_overruns": _int(last.get("/torque_servo", {}), "overruns"),
        "latency_p50_s": float(np.percentile(window_ages, 50)) if window_ages.size else float("nan"),
        "latency_p99_s": float(np.percentile(window_ages, 99)) if window_ages.size else float("nan"),
        "latency_max_s": float(window_ages.max()) if window_ages.size else float("nan"),
        "commands_seen": int(window_ages.size),
        "memory": memory,
        "recorder": {"lost_known": int(lost.group(1)) if lost else -1, "received": int(lost.group(2)) if lost else -1,
                     "recorded": int(recorded.group(1)) if recorded else -1},
    }
    (out / "soak.json").write_text(json.dumps(report, indent=2))
    log(format_report(report))
    return report


def format_report(r: dict) -> str:
    lines = [f"soak: graph {r['graph']}, {r['seconds']:g} s realtime, domain {r['domain']} "
             "(shared machine: figures under load)",
             "| figure | value |", "|---|---|"]
    for key in ("plant_steps", "stale_command_periods", "late_command_periods", "deadline_miss_rate",
                "plant_dropped_periods", "plant_real_time_factor", "servo_missed_samples", "servo_watchdog_trips",
                "servo_timer_overruns", "latency_p50_s", "latency_p99_s", "latency_max_s", "commands_seen"):
        v = r[key]
        lines.append(f"| {key} | {v:.4g} |" if isinstance(v, float) else f"| {key} | {v} |")
    rec = r["recorder"]
    lines.append(f"| recorder lost (known) | {rec['lost_known']} (received {rec['received']}, "
                 f"recorded {rec['recorded']}) |")
    lines += ["", "| process | RSS start [MB] | RSS end [MB] | growth [MB/min] | 2nd half [MB/min] |",
              "|---|---|---|---|---|"]
    for name, m in sorted(r["memory"].items()):
        lines.append(f"| {name} | {m['rss_start_mb']:.1f} | {m['rss_end_mb']:.1f} | {m['growth_mb_per_min']:+.3f} "
                     f"| {m['growth_2nd_half_mb_per_min']:+.3f} |")
    lines.append("all nodes alive: " + ("yes" if all(r["alive"].values()) else f"NO {r['alive']}"))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0, help="soak length [s] (default 600)")
    ap.add_argument("--graph", choices=("arm", "rig"), default="arm", help="full PUMA graph or the joint-3 rig")
    ap.add_argument("--sample-period", type=float, default=1.0, help="RSS sampling period [s]")
    ap.add_argument("--settle", type=float, default=3.0, help="seconds after start-up before measuring")
    ap.add_argument("--out", type=Path, default=DEFAULT_ROOT / "bench" / "soak", help="output folder")
    args = ap.parse_args(argv)
    domain = dds_config.free_domain_id(150, 50)
    r = soak(args.seconds, args.graph, args.out, domain, settle=args.settle, sample_period=args.sample_period)
    return 0 if all(r["alive"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())

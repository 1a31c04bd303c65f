"""Does the whole graph hold the arm still?  `fgraph up` with no command, recorded, then judged.

    .venv/bin/python bench/holds_still.py [--seconds 10] [--mode realtime|lockstep] [--delay D]
                                          [--config graph.yaml] [--out DIR]

Starts ``fgraph up --record`` (paper preset) for ``--seconds`` with nobody commanding: the
opspace servo holds the start pose (``--delay``: lockstep with sim_plant ``lockstep_delay``,
the realtime graph's transport delay made exact).  From the bag, per second of plant time: the spread (standard
deviation) of the joint torque the opspace servo commands [N m] per shoulder joint 1-3, the
drift of the tool position [mm] and orientation [deg] from the first state, and per joint the
share of ActuatorCommand voltages at the amplifier limit (a loop in a saturated limit cycle).
Then the counters the nodes report (plant zero-volt periods, servo watchdog trips, joint-stop
hits, realtime deadline misses), the graph's sample -> command latencies and each node's CPU share
of one core over the middle of the run.  A still arm:
torque spread well under 1 N m (lockstep: about 0.2), drift of a few mm, no joint at the limit.
Never asserts; prints one table and writes it to ``--out`` (default ``out/bench/holds_still``).
Domain $ROS_DOMAIN_ID, else 100 + pid % 50.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from force_graph import dds_config
from force_graph.bag.reader import read
from force_graph.launch import fgraph_argv
from proc_stat import children_cpu_seconds  # bench/, the script's folder

U_LIMIT = 10.0  # amplifier rated input [V] (robot data: every PUMA drive)


NAMES = {"sim_plant.node": "sim_plant", "torque_servo.node": "torque_servo", "opspace_controller.node":
         "opspace_controller", "opspace_controller.dynamics_node": "dynamics_coefficients",
         "force_sensor_driver.node": "force_sensor_driver"}


def _children_cpu(parent: int) -> dict[str, float]:
    """CPU time [s] (user + system, /proc) of each node process ``fgraph up`` started, by node name
    (the recorder as 'recorder')."""
    out = {}
    for cmd, cpu in children_cpu_seconds(parent):
        name = next((n for mod, n in NAMES.items() if f"from {mod} import" in cmd),
                    "recorder" if "record" in cmd else None)
        if name:
            out[name] = cpu
    return out


def record(seconds: float, mode: str, config: str | None, delay: int, folder: Path, domain: int) -> dict:
    """Run the graph, recorded; returns each node's CPU share of one core over the middle of the run."""
    argv = fgraph_argv() + ["up", "--mode", mode, "--duration", str(seconds), "--record", str(folder)]
    if delay:                                  # the given config plus sim_plant's lockstep_delay
        data = (yaml.safe_load(Path(config).read_text()) or {}) if config else {}
        data.setdefault("sim_plant", {}).setdefault("ros__parameters", {})["lockstep_delay"] = delay
        config = str(folder.parent / "config.yaml")
        Path(config).write_text(yaml.safe_dump(data))
    argv += ["--config", config] if config else []
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    up, samples = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL), []
    while up.poll() is None:
        cpu = _children_cpu(up.pid)
        if len(cpu) >= len(NAMES):
            samples.append((time.monotonic(), cpu))
        time.sleep(0.5)                                  # a sampling interval, not a wait for a state
    if up.returncode:
        raise subprocess.CalledProcessError(up.returncode, argv)
    if len(samples) < 5:
        return {}
    (t0, a), (t1, b) = samples[len(samples) // 5], samples[-2]
    return {n: (b[n] - a[n]) / (t1 - t0) for n in a if n in b}


def judge(folder: Path) -> tuple[list[list[str]], dict]:
    """Rows per second of plant time and the nodes' last diagnostics."""
    states, volts, diags = [], [], {}
    for topic, _, m in read(folder, ["/opspace/state", "/actuator_command", "/diagnostics"]):
        if topic == "/opspace/state":
            t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            p, o = m.pose.position, m.pose.orientation
            states.append((t, [p.x, p.y, p.z], [o.x, o.y, o.z, o.w], list(m.joint_torque)[:3]))
        elif topic == "/actuator_command":
            volts.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, list(m.voltage)))
        else:
            diags.update({s.name: {kv.key: kv.value for kv in s.values} for s in m.status})
    if not states:
        raise SystemExit(f"{folder}: no /opspace/state recorded")
    t0, x0, q0 = states[0][0], np.array(states[0][1]), np.array(states[0][2])
    rows = []
    for sec in range(int(states[-1][0] - t0) + 1):
        win = [s for s in states if sec <= s[0] - t0 < sec + 1]
        vw = [v for t, v in volts if sec <= t - t0 < sec + 1]
        if len(win) < 2:
            continue
        tau = np.array([s[3] for s in win])
        x, q = np.array(win[-1][1]), np.array(win[-1][2])
        angle = np.degrees(2 * np.arccos(min(1.0, abs(float(q @ q0)))))
        sat = (np.abs(np.array(vw)) >= U_LIMIT - 1e-9).mean(axis=0) if vw else np.zeros(6)
        at_limit = " ".join(f"j{j + 1} {100 * f:.0f}%" for j, f in enumerate(sat) if f > 0) or "-"
        rows.append([f"{sec}-{sec + 1}", *(f"{s:.2f}" for s in tau.std(axis=0)),
                     f"{1e3 * np.linalg.norm(x - x0):.1f}", f"{angle:.1f}", at_limit])
    return rows, diags


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    ap.add_argument("--config", help="params file overriding the paper preset (ROS 2 layout)")
    ap.add_argument("--delay", type=int, default=0, help="lockstep: sim_plant lockstep_delay [periods]")
    ap.add_argument("--out", type=Path, default=Path("out/bench/holds_still"))
    a = ap.parse_args(argv)
    domain = dds_config.free_domain_id(100, 50)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "bag"
        print(f"fgraph up --mode {a.mode} for {a.seconds:g} s, recording ...", flush=True)
        cpu = record(a.seconds, a.mode, a.config, a.delay, folder, domain)
        rows, d = judge(folder)
    head = ["plant time [s]", "tau1 std [N m]", "tau2 std", "tau3 std", "tool drift [mm]", "tilt [deg]",
            "commands at +-10 V, per joint"]
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    lines = [f"holds_still: fgraph up --mode {a.mode}{' --config ' + a.config if a.config else ''}"
             f"{f', lockstep_delay {a.delay} periods' if a.delay else ''}, {a.seconds:g} s, no command",
             "  ".join(h.rjust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    sp, ts, op = d.get("/sim_plant", {}), d.get("/torque_servo", {}), d.get("/opspace_controller", {})
    stops = sum(int(v) for k, v in sp.items() if k.startswith("limit_hits."))
    lines += [f"sim_plant: zero-volt periods {sp.get('stale_command_periods', '?')} of {sp.get('steps', '?')} "
              f"steps, joint-stop hits {stops}, real-time factor {sp.get('real_time_factor', '?')}"
              + (f", deadline misses (periods without the answer to their own state) "
                 f"{sp.get('late_command_periods', '?')}" if a.mode == "realtime" else ""),
              f"torque_servo: {ts.get('rate_achieved_hz', '?')} Hz, watchdog trips {ts.get('watchdog_trips', '?')}, "
              f"sample -> command p50 / p99 {ts.get('latency_p50_s', '?')} / {ts.get('latency_p99_s', '?')} s",
              f"opspace_controller: {op.get('rate_achieved_hz', '?')} Hz, holds {op.get('holds', '?')}, "
              f"state -> command p50 / p99 {op.get('latency_p50_s', '?')} / {op.get('latency_p99_s', '?')} s",
              "CPU, share of one core (/proc, middle of the run): " + (", ".join(
                  f"{n} {100 * c:.0f} %" for n, c in sorted(cpu.items())) + "; nodes "
                  f"{100 * sum(c for n, c in cpu.items() if n != 'recorder'):.0f} %" if cpu else "not sampled")]
    text = "\n".join(lines)
    print(text)
    a.out.mkdir(parents=True, exist_ok=True)
    out = a.out / f"holds_still_{a.mode}{f'_delay{a.delay}' if a.delay else ''}.txt"
    out.write_text(text + "\n")
    print(f"table: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The realtime torque loop's deadline misses, as ``fgraph up`` runs the graph: the figure of issue 16.

    .venv/bin/python bench/deadline_misses.py [--runs 3] [--warm-up 2000] [--periods 5000]
                                              [--config graph.yaml] [--preset paper|modern]

Per run: ``fgraph up`` (realtime, nobody commanding, no recorder); after ``--warm-up`` plant
periods, over the next ``--periods``: the periods stepped without the servo's answer to their own
state (sim_plant ``late_command_periods``), zero-volt periods, servo watchdog trips, the misses of
the median and of the worst second (from sim_plant's 1 s /diagnostics), and each node's CPU share
of one core (/proc).  To compare two commits, run it from a worktree of each, interleaved.
Domain $ROS_DOMAIN_ID, else 201 + pid % 20.  Asserts nothing.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time

import numpy as np

from force_graph import dds_config, progress
from force_graph.launch import fgraph_argv
from force_graph.node import Node
from proc_stat import children_cpu_seconds  # bench/, the script's folder

MODULES = {"sim_plant.node": "sim_plant", "torque_servo.node": "torque_servo",
           "opspace_controller.node": "opspace_controller", "force_sensor_driver.node": "force_sensor_driver",
           "opspace_controller.dynamics_node": "dynamics_coefficients"}


def node_cpu(parent: int) -> dict[str, float]:
    """CPU time [s] (user + system) of each node process started by ``parent``, by node name."""
    out = {}
    for cmd, cpu in children_cpu_seconds(parent):
        for mod, name in MODULES.items():
            if f"from {mod} import" in cmd:
                out[name] = cpu
    return out


def one_run(domain: int, warm_up: int, periods: int, extra: list[str]) -> dict:
    up = subprocess.Popen(fgraph_argv("up", "--duration", str(int(10 + (warm_up + periods) * 0.002 * 2)), *extra),
                          env=dds_config.child_env(domain), text=True, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT)
    diag, seconds = {}, []
    try:
        with Node("deadline_misses", domain_id=domain, install_signal_handlers=False) as probe:
            def on_diag(m):
                diag.update({s.name: {kv.key: kv.value for kv in s.values} for s in m.status})
                if any(s.name == "/sim_plant" for s in m.status):
                    seconds.append((int(diag["/sim_plant"]["steps"]), int(diag["/sim_plant"]["late_command_periods"])))
            probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", on_diag)
            steps = lambda: int(diag.get("/sim_plant", {}).get("steps", 0))
            probe.spin(until=lambda: steps() >= warm_up, timeout=90)
            a, i0, c0, t0 = {k: dict(v) for k, v in diag.items()}, len(seconds) - 1, node_cpu(up.pid), time.monotonic()
            probe.spin(until=lambda: steps() >= int(a["/sim_plant"]["steps"]) + periods, timeout=periods * 0.004 + 30)
            b, c1, t1 = {k: dict(v) for k, v in diag.items()}, node_cpu(up.pid), time.monotonic()
    finally:
        up.send_signal(signal.SIGINT)
        up.communicate(timeout=60)
    d = lambda node, key: int(b[node][key]) - int(a[node][key])
    per_s = [(m1 - m0) / (s1 - s0) for (s0, m0), (s1, m1) in zip(seconds[i0:], seconds[i0 + 1:]) if s1 > s0]
    return {"steps": d("/sim_plant", "steps"), "misses": d("/sim_plant", "late_command_periods"),
            "zero_volt": d("/sim_plant", "stale_command_periods"),
            "trips": d("/torque_servo", "watchdog_trips"), "scheduling": b["/sim_plant"].get("scheduling", "?"),
            "median_s": float(np.median(per_s)) if per_s else float("nan"),
            "worst_s": max(per_s) if per_s else float("nan"),
            "cpu": {n: (c1[n] - c0.get(n, 0.0)) / (t1 - t0) for n in c1}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--warm-up", type=int, default=2000, help="plant periods before the window")
    ap.add_argument("--periods", type=int, default=5000, help="plant periods in the window")
    ap.add_argument("--config", help="params file for fgraph up (ROS 2 layout)")
    ap.add_argument("--preset", choices=("paper", "modern"), default="paper")
    a = ap.parse_args(argv)
    domain = dds_config.free_domain_id(201, 20)
    extra = ["--preset", a.preset] + (["--config", a.config] if a.config else [])
    runs = progress.track(range(a.runs), "deadline misses", "run")
    rows = [one_run(domain, a.warm_up, a.periods, extra) for _ in runs]
    print(f"command: python bench/deadline_misses.py --runs {a.runs} --warm-up {a.warm_up} --periods {a.periods} "
          f"--preset {a.preset}{' --config ' + a.config if a.config else ''}; {rows[0]['scheduling']}; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    names = sorted(MODULES.values())
    print("| run | misses | share | median second | worst second | zero-volt | trips | CPU [% of a core]: "
          + ", ".join(names) + " | nodes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for i, r in enumerate(rows, 1):
        cpu = r["cpu"]
        print(f"| {i} | {r['misses']} / {r['steps']} | {100 * r['misses'] / max(r['steps'], 1):.2f} % | "
              f"{100 * r['median_s']:.2f} % | {100 * r['worst_s']:.2f} % | {r['zero_volt']} | {r['trips']} | "
              + ", ".join(f"{100 * cpu.get(n, 0):.0f}" for n in names) + f" | {100 * sum(cpu.values()):.0f} |")
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""What one wake-up and one fanned-out topic cost on this machine, per executor.

    .venv/bin/python bench/wakeup_cost.py [--rate 500] [--seconds 5] [--subscribers 3]

Three measurements, each the process CPU (user + system, /proc) over ``--seconds`` as a share of
one core:

- **bare loop**: plain Python sleeping to a ``--rate`` grid (the floor of any Python loop here);
- **idle timer**: a Node with one no-op ``--rate`` timer, per executor (listener, waitset, paced);
- **fan-out**: a publisher node (paced, one ``--rate`` timer) writing JointState(6) to
  ``--subscribers`` subscriber processes, each a Node with its own ``--rate`` no-op timer (as the
  graph's loops have), per subscriber executor and per reliability (reliable KEEP_LAST 10, and best
  effort).

The graph's realtime loops are bound by these wake-ups rather than by their laws (issue 16 note).
Runs on the project's loopback-only Cyclone configuration, domain ``--domain`` (default
201 + pid % 20, outside the tests' 1..200).  Asserts nothing; the load average is printed with the table.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

from force_graph import dds_config, progress, qos
from proc_stat import cpu_seconds  # noqa: E402 (bench/, the script's folder)

EXECUTORS = ("listener", "waitset", "paced")
JOINT_STATE = "sensor_msgs/msg/JointState"
TOPIC = "/bench/wakeup"


def _share(cpu0: float, cpu1: float, wall: float) -> float:
    return (cpu1 - cpu0) / wall * 100.0


def bare_loop(rate: float, seconds: float) -> float:
    period, pid = 1.0 / rate, os.getpid()
    c0, t0 = cpu_seconds(pid), time.monotonic()
    nxt = t0
    while time.monotonic() - t0 < seconds:
        nxt += period
        time.sleep(max(0.0, nxt - time.monotonic()))
    return _share(c0, cpu_seconds(pid), time.monotonic() - t0)


def idle_timer(domain: int, executor: str, rate: float, seconds: float) -> float:
    from force_graph.node import Node
    with Node("bench_idle", domain_id=domain, executor=executor, install_signal_handlers=False) as node:
        node.create_timer(1.0 / rate, lambda: None)
        node.spin(timeout=0.5)
        c0, t0 = cpu_seconds(os.getpid()), time.monotonic()
        node.spin(timeout=seconds)
        return _share(c0, cpu_seconds(os.getpid()), time.monotonic() - t0)


def role_sub(domain: int, executor: str, reliable: bool, rate: float) -> None:
    from force_graph.node import Node
    profile = qos.DEFAULT if reliable else qos.SENSOR_DATA
    node = Node("bench_wake_sub", domain_id=domain, executor=executor)
    node.create_subscription(JOINT_STATE, TOPIC, lambda m: None, profile)
    node.create_timer(1.0 / rate, lambda: None)
    node.spin()
    node.destroy()


def fan_out(domain: int, executor: str, reliable: bool, rate: float, seconds: float, n_subs: int
            ) -> tuple[float, list[float]]:
    from force_graph.node import Node
    argv = [sys.executable, __file__, "--role", "sub", "--domain", str(domain), "--executor", executor,
            "--rate", str(rate)] + ([] if reliable else ["--best-effort"])
    subs = [subprocess.Popen(argv, env=dds_config.child_env(domain)) for _ in range(n_subs)]
    try:
        with Node("bench_wake_pub", domain_id=domain, executor="paced", install_signal_handlers=False) as node:
            pub = node.create_publisher(JOINT_STATE, TOPIC, qos.DEFAULT if reliable else qos.SENSOR_DATA)
            node.spin(until=lambda: pub.matched_count >= n_subs, timeout=30)
            if pub.matched_count < n_subs:
                raise RuntimeError(f"only {pub.matched_count} of {n_subs} subscribers matched")
            msg = pub.msg_type(name=[f"joint{i + 1}" for i in range(6)], position=[0.1] * 6, velocity=[0.1] * 6,
                               effort=[0.0] * 6)
            node.create_timer(1.0 / rate, lambda: pub.publish(msg))
            node.spin(timeout=1.0)
            pids = [os.getpid()] + [s.pid for s in subs]
            c0, t0 = [cpu_seconds(p) for p in pids], time.monotonic()
            node.spin(timeout=seconds)
            c1, wall = [cpu_seconds(p) for p in pids], time.monotonic() - t0
    finally:
        for s in subs:
            s.terminate()
        for s in subs:
            s.wait(timeout=30)
    shares = [_share(a, b, wall) for a, b in zip(c0, c1)]
    return shares[0], shares[1:]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--role", choices=["sub"])
    ap.add_argument("--executor", default="paced", choices=EXECUTORS)
    ap.add_argument("--best-effort", action="store_true")
    ap.add_argument("--domain", type=int, default=201 + os.getpid() % 20)  # the tests use 1..200
    ap.add_argument("--rate", type=float, default=500.0, help="loop rate [Hz]")
    ap.add_argument("--seconds", type=float, default=5.0, help="measured window per case [s]")
    ap.add_argument("--subscribers", type=int, default=3, help="subscriber processes in the fan-out")
    args = ap.parse_args()
    dds_config.ensure_config()
    if args.role == "sub":
        role_sub(args.domain, args.executor, not args.best_effort, args.rate)
        return 0
    cases = [("bare", None, None)] + [("idle", ex, None) for ex in EXECUTORS] + \
        [("fan", ex, True) for ex in EXECUTORS] + [("fan", "paced", False)]
    rows = []
    for kind, ex, reliable in progress.track(cases, "wake-up cost", "case"):
        if kind == "bare":
            rows.append(f"| bare Python loop | - | {bare_loop(args.rate, args.seconds):.1f} | - |")
        elif kind == "idle":
            share = idle_timer(args.domain, ex, args.rate, args.seconds)
            rows.append(f"| node, no-op timer | {ex} | {share:.1f} | - |")
        else:
            pub, subs = fan_out(args.domain, ex, reliable, args.rate, args.seconds, args.subscribers)
            what = f"JointState to {args.subscribers} processes, {'reliable' if reliable else 'best effort'}"
            rows.append(f"| {what} | {ex} | {pub:.1f} | {' / '.join(f'{s:.1f}' for s in subs)} |")
    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.rate:g} Hz, {args.seconds:g} s per case")
    print("| case | executor (subscribers) | CPU [% of a core] (publisher) | subscribers [% of a core] |")
    print("|---|---|---|---|")
    print("\n".join(rows))
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

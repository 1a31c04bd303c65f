"""CPU time per published and per received message, WrenchStamped and JointState(6), both executors.

    .venv/bin/python bench/cpu_per_message.py [--n 20000] [--rate 1000] [--seconds 5] [--profile]

Two measurements per message type:

- **burst, two processes**: a publisher process sends ``--n`` messages back to back (reliable,
  KEEP_ALL; CPU of its publishing thread, ``time.thread_time``: encode + Cyclone's write and
  send), this process receives them with each executor (process CPU, all threads: Cyclone's
  receive thread, take, decode, dispatch).  Per message with few wake-ups: the warm cost.
  (Not in one process: Cyclone delivers locally inside ``write`` there, mixing the two sides.)
- **paced, two processes** at ``--rate`` Hz for ``--seconds``: the process CPU (all threads, user +
  system) of the publisher and of the subscriber divided by the messages, per executor; this
  includes one wake-up per message (the realistic figure for a 1 kHz loop).

``--profile`` prints cProfile's top functions of the burst publish and receive paths.  Under
load the numbers rise (CPU time of a descheduled thread does not, but cache misses do); the
command line and load average are printed with the table.  Asserts nothing.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import subprocess
import sys
import time

from force_graph import dds_config, progress

TYPES = {"WrenchStamped": "geometry_msgs/msg/WrenchStamped", "JointState(6)": "sensor_msgs/msg/JointState"}
TOPIC = "/bench/cpu"


def _sample(cls):
    msg = cls()
    if hasattr(msg, "position"):  # JointState with six joints, as sim_plant publishes
        msg.header.frame_id = "base_link"
        msg.name = [f"joint{i}" for i in range(1, 7)]
        msg.position, msg.velocity, msg.effort = [0.1] * 6, [0.2] * 6, [0.3] * 6
    else:
        msg.header.frame_id = "ft_sensor"
        msg.wrench.force.z = -10.0
    return msg


def _wait(pred, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError("no match")
        time.sleep(0.01)


def role_burst_pub(domain: int, ros_type: str, n: int, profile: bool) -> None:
    from force_graph import qos
    from force_graph.node import Node
    keep_all = qos.DEFAULT.replace(history=qos.KEEP_ALL)
    with Node("cpu_burst_pub", domain_id=domain, install_signal_handlers=False) as node:
        pub = node.create_publisher(ros_type, TOPIC, keep_all)
        _wait(lambda: pub.matched_count, 30)
        msg = _sample(pub.msg_type)
        for _ in range(200):  # warm-up, counted by the receiver
            pub.publish(msg)
        prof = cProfile.Profile() if profile else None
        t0 = time.thread_time()
        if prof:
            prof.enable()
        for _ in range(n):
            while True:
                try:
                    pub.publish(msg)
                    break
                except RuntimeError:  # KEEP_ALL back-pressure (write TIMEOUT): resend
                    pass
        if prof:
            prof.disable()
        cpu = time.thread_time() - t0
        pub.wait_for_acks(60)
        if prof:
            pstats.Stats(prof, stream=sys.stderr).sort_stats("tottime").print_stats(10)
        print(json.dumps({"publish_us": cpu / n * 1e6}), flush=True)


def burst(domain: int, ros_type: str, n: int, executor: str, profile: bool) -> dict:
    """Publisher process sends 200 + n back to back; this process receives with ``executor``."""
    from force_graph import qos
    from force_graph.node import Node
    keep_all = qos.DEFAULT.replace(history=qos.KEEP_ALL)
    with Node("cpu_burst_sub", domain_id=domain, install_signal_handlers=False, executor=executor) as node:
        got = [0]
        c0 = [0.0]

        def cb(m):
            got[0] += 1
            if got[0] == 200:
                c0[0] = time.process_time()
        node.create_subscription(ros_type, TOPIC, cb, keep_all)
        pub = subprocess.Popen([sys.executable, __file__, "--role", "burst_pub", "--domain", str(domain),
                                "--type", ros_type, "--n", str(n)] + (["--profile"] if profile else []),
                               env=dds_config.child_env(domain), stdout=subprocess.PIPE, text=True)
        prof = cProfile.Profile() if profile and executor == "waitset" else None
        node.spin(until=lambda: got[0] >= 200, timeout=60)
        if prof:
            prof.enable()
        node.spin(until=lambda: got[0] >= n + 200, timeout=120)
        if prof:
            prof.disable()
        receive_us = (time.process_time() - c0[0]) / n * 1e6
        out, _ = pub.communicate(timeout=120)
    return {"publish_us": json.loads(out.strip().splitlines()[-1])["publish_us"], "receive_us": receive_us,
            "receive_profile": prof}


def role_sub(domain: int, ros_type: str, executor: str, expected: int) -> None:
    from force_graph import qos
    from force_graph.node import Node
    node = Node("cpu_sub", domain_id=domain, executor=executor, install_signal_handlers=False)
    cnt, c0 = [0], [0.0]

    def cb(m):
        cnt[0] += 1
        if cnt[0] == 1:
            c0[0] = time.process_time()
    node.create_subscription(ros_type, TOPIC, cb, qos.DEFAULT)
    node.spin(until=lambda: cnt[0] >= expected, timeout=120)
    print(json.dumps({"n": cnt[0], "cpu_s": time.process_time() - c0[0]}), flush=True)
    node.destroy()


def paced(domain: int, ros_type: str, executor: str, rate: float, seconds: float) -> dict:
    from force_graph import qos
    from force_graph.node import Node
    n = int(rate * seconds)
    sub = subprocess.Popen([sys.executable, __file__, "--role", "sub", "--domain", str(domain), "--type", ros_type,
                            "--executor", executor, "--expected", str(n)], env=dds_config.child_env(domain),
                           stdout=subprocess.PIPE, text=True)
    with Node("cpu_paced_pub", domain_id=domain, install_signal_handlers=False, executor=executor) as node:
        pub = node.create_publisher(ros_type, TOPIC, qos.DEFAULT)
        _wait(lambda: pub.matched_count, 30)
        msg = _sample(pub.msg_type)
        sent = [0]

        def tick():
            pub.publish(msg)
            sent[0] += 1
        node.create_timer(1.0 / rate, tick)
        c0 = time.process_time()
        node.spin(until=lambda: sent[0] >= n, timeout=seconds * 5 + 30)
        pub_us = (time.process_time() - c0) / max(sent[0], 1) * 1e6
        out, _ = sub.communicate(timeout=120)
    s = json.loads(out.strip().splitlines()[-1])
    return {"publish_us": pub_us, "receive_us": s["cpu_s"] / max(s["n"] - 1, 1) * 1e6, "received": s["n"], "sent": n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--role", choices=["sub", "burst_pub"])
    ap.add_argument("--type", default=TYPES["WrenchStamped"])
    ap.add_argument("--executor", default="waitset")
    ap.add_argument("--expected", type=int, default=0)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("FG_BENCH_DOMAIN", 150 + os.getpid() % 40)))
    ap.add_argument("--n", type=int, default=20000, help="burst messages per type")
    ap.add_argument("--rate", type=float, default=1000.0, help="paced rate [Hz]")
    ap.add_argument("--seconds", type=float, default=5.0, help="paced run per type and executor [s]")
    ap.add_argument("--profile", action="store_true", help="print cProfile of the burst paths")
    args = ap.parse_args()
    dds_config.ensure_config()
    if args.role == "sub":
        role_sub(args.domain, args.type, args.executor, args.expected)
        return 0
    if args.role == "burst_pub":
        role_burst_pub(args.domain, args.type, args.n, args.profile)
        return 0
    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("| message | burst publish [us] | burst receive, waitset [us] | burst receive, listener [us] | "
          "paced publish [us] | paced receive, waitset [us] | paced receive, listener [us] |")
    print("|---|---|---|---|---|---|---|")
    profiles = []
    for label, ros_type in progress.track(TYPES.items(), "message types", "type"):
        b = {ex: burst(args.domain + 3 + i, ros_type, args.n, ex, args.profile)
             for i, ex in enumerate(("waitset", "listener"))}
        p = {ex: paced(args.domain + 1 + i, ros_type, ex, args.rate, args.seconds)
             for i, ex in enumerate(("waitset", "listener"))}
        progress.echo(f"| {label} | {b['waitset']['publish_us']:.1f} | {b['waitset']['receive_us']:.1f} | "
                      f"{b['listener']['receive_us']:.1f} | {p['waitset']['publish_us']:.1f} | "
                      f"{p['waitset']['receive_us']:.1f} | {p['listener']['receive_us']:.1f} |", flush=True)
        profiles.append((label, b["waitset"]))
    print(f"burst: {args.n} messages, publish = publishing thread CPU, receive = receiving process CPU; paced: "
          f"{args.rate:.0f} Hz for {args.seconds:.0f} s, process CPU (all threads) per message incl. wake-ups "
          "(publisher column: a waitset-executor publisher process)")
    if args.profile:
        for label, b in profiles:
            print(f"\n--- {label} receive, waitset (burst, cProfile, tottime; publisher's profile on stderr) ---")
            pstats.Stats(b["receive_profile"]).sort_stats("tottime").print_stats(10)
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""One-way DDS latency between two force_graph node processes, beside Cyclone's ddsperf.

    .venv/bin/python bench/dds_latency.py [--seconds 10] [--rate 1000] [--executors waitset listener inline]

A publisher process sends ``geometry_msgs/WrenchStamped`` at ``--rate`` Hz, stamping
each message with the wall clock just before ``publish``; a subscriber process records
``receive time - stamp`` (one clock, one machine) and the sequence number carried in
``wrench.force.x`` for loss, once per executor: ``waitset`` (the node's spinning thread waits
on a DDS wait-set and takes the sample itself), ``listener`` (Cyclone's listener thread takes
and queues it, the spinning thread runs the callback) and ``inline`` (callback on the listener
thread, ``inline=True``); both processes of a row use that executor.  The process CPU time
of each side over the run, per message, is printed too. In the same run,
Cyclone's C tool ``ddsperf`` (Debian package cyclonedds-tools) measures ping-pong
round trips at the same rate; half its round trip is the C one-way baseline. Both
use the project's loopback-only DDS configuration. Prints one table; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np


from force_graph import dds_config, progress  # noqa: E402

TOPIC = "/bench/latency"
TYPE = "geometry_msgs/msg/WrenchStamped"
EXECUTORS = ("waitset", "listener", "inline")


def _node_executor(executor: str) -> str:
    return "listener" if executor == "inline" else executor


def role_pub(domain: int, rate: float, seconds: float, executor: str = "waitset") -> None:
    from force_graph import qos
    from force_graph.clock import ns_to_stamp
    from force_graph.node import Node
    node = Node("latency_pub", domain_id=domain, executor=_node_executor(executor))
    pub = node.create_publisher(TYPE, TOPIC, qos.DEFAULT)
    node.spin(until=lambda: pub.matched_count > 0, timeout=20)
    msg = pub.msg_type()
    seq = [0]

    def tick():
        msg.wrench.force.x = float(seq[0])
        ns_to_stamp(time.time_ns(), msg.header.stamp)
        pub.publish(msg)
        seq[0] += 1
    tm = node.create_timer(1.0 / rate, tick)
    c0 = time.process_time()
    node.spin(until=lambda: seq[0] >= int(rate * seconds))
    cpu = time.process_time() - c0
    print(json.dumps({"sent": seq[0], "timer": tm.stats.summary(), "cpu_s": cpu}), flush=True)
    # keep the writer alive until the last samples are acknowledged
    try:
        pub.wait_for_acks(2)
    except Exception:
        pass
    node.destroy()


def role_sub(domain: int, expected: int, seconds: float, executor: str = "waitset") -> None:
    from force_graph import qos
    from force_graph.clock import stamp_to_ns
    from force_graph.node import Node
    node = Node("latency_sub", domain_id=domain, executor=_node_executor(executor))
    lat, seqs = [], []
    cpu0 = []

    def on_msg(msg):
        lat.append(time.time_ns() - stamp_to_ns(msg.header.stamp))
        seqs.append(int(msg.wrench.force.x))
        if len(seqs) == 1:
            cpu0.append(time.process_time())
    node.create_subscription(TYPE, TOPIC, on_msg, qos.DEFAULT, inline=executor == "inline")
    node.spin(until=lambda: len(seqs) >= expected, timeout=seconds + 30)
    cpu = time.process_time() - cpu0[0] if cpu0 else 0.0
    print(json.dumps({"lat_ns": lat, "seqs": seqs, "cpu_s": cpu}), flush=True)
    node.destroy()


def run_ours(domain: int, rate: float, seconds: float, executor: str = "waitset") -> dict:
    env = dds_config.child_env(domain)
    me = [sys.executable, __file__, "--executor", executor]
    expected = int(rate * seconds)
    sub = subprocess.Popen(me + ["--role", "sub", "--domain", str(domain), "--expected", str(expected),
                                 "--seconds", str(seconds)], env=env, stdout=subprocess.PIPE, text=True)
    pub = subprocess.Popen(me + ["--role", "pub", "--domain", str(domain), "--rate", str(rate),
                                 "--seconds", str(seconds)], env=env, stdout=subprocess.PIPE, text=True)
    pub_out, _ = pub.communicate(timeout=seconds + 60)
    sub_out, _ = sub.communicate(timeout=seconds + 60)
    p = json.loads(pub_out.strip().splitlines()[-1])
    s = json.loads(sub_out.strip().splitlines()[-1])
    lat = np.array(s["lat_ns"]) / 1e3
    received = len(set(s["seqs"]))
    return {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99)), "max": float(lat.max()),
            "sent": p["sent"], "received": received, "lost": p["sent"] - received,
            "in_order": s["seqs"] == sorted(s["seqs"]), "timer": p["timer"], "executor": executor,
            "pub_cpu_us": p["cpu_s"] / max(p["sent"], 1) * 1e6, "sub_cpu_us": s["cpu_s"] / max(received, 1) * 1e6}


def role_udp_sub(port: int, expected: int) -> None:
    import socket
    import struct
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.settimeout(30)
    lat = []
    while len(lat) < expected:
        data = sock.recv(256)
        lat.append(time.time_ns() - struct.unpack_from("<q", data)[0])
    print(json.dumps({"lat_ns": lat[100:]}), flush=True)  # first 100: warm-up


def run_python_udp(rate: float, seconds: float, port: int = 47611) -> dict:
    """Floor of any Python transport: a bare UDP datagram on loopback, stamped and received in Python."""
    import socket
    import struct
    n = int(rate * seconds)
    sub = subprocess.Popen([sys.executable, __file__, "--role", "udp_sub", "--expected", str(n + 100),
                            "--port", str(port)], stdout=subprocess.PIPE, text=True)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pad = b"\0" * 60  # about a WrenchStamped's CDR size
    deadline = time.monotonic() + 1.0  # let the receiver bind
    while time.monotonic() < deadline:
        time.sleep(0.01)
    t = time.monotonic()
    for _ in range(n + 400):   # extra datagrams cover any sent before the receiver was ready
        t += 1.0 / rate
        while time.monotonic() < t:
            time.sleep(max(0.0, min(0.0005, t - time.monotonic())))
        sock.sendto(struct.pack("<q", time.time_ns()) + pad, ("127.0.0.1", port))
        if sub.poll() is not None:
            break
    out, _ = sub.communicate(timeout=30)
    lat = np.array(json.loads(out.strip().splitlines()[-1])["lat_ns"]) / 1e3
    return {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99)), "max": float(lat.max()),
            "n": int(lat.size)}


_LINE = re.compile(r"50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max ([\d.]+)us cnt (\d+)")


def run_ddsperf(domain: int, rate: float, seconds: float) -> dict | None:
    exe = shutil.which("ddsperf")
    if exe is None:
        return None
    env = dds_config.child_env(domain)
    secs = str(int(seconds))
    pong = subprocess.Popen([exe, "-i", str(domain), "-D", str(int(seconds) + 3), "pong"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        out = subprocess.run([exe, "-i", str(domain), "-D", secs, "-Qminmatch:1", "-Qinitwait:10", "ping",
                              f"{int(rate)}Hz", "size", "96"], env=env, capture_output=True, text=True,
                             timeout=seconds + 30).stdout
    finally:
        pong.terminate()
        pong.wait(10)
    rows = [tuple(map(float, m.groups())) for m in _LINE.finditer(out)]
    if not rows:
        return None
    # ddsperf prints per-second percentiles; weight each second by its count
    cnt = np.array([r[4] for r in rows])
    p50 = float(np.average([r[0] for r in rows], weights=cnt))
    p99 = float(np.average([r[2] for r in rows], weights=cnt))
    mx = float(max(r[3] for r in rows))
    return {"rt_p50": p50, "rt_p99": p99, "rt_max": mx, "p50": p50 / 2, "p99": p99 / 2, "max": mx / 2,
            "roundtrips": int(cnt.sum())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--role", choices=["pub", "sub", "udp_sub"])
    ap.add_argument("--port", type=int, default=47611)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("FG_BENCH_DOMAIN", "181")))
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--expected", type=int, default=0)
    ap.add_argument("--executor", choices=EXECUTORS, default="waitset", help=argparse.SUPPRESS)
    ap.add_argument("--executors", nargs="+", choices=EXECUTORS, default=list(EXECUTORS),
                    help="subscriber/publisher executors to measure, one row each")
    args = ap.parse_args()
    dds_config.ensure_config()
    if args.role == "pub":
        return role_pub(args.domain, args.rate, args.seconds, args.executor)
    if args.role == "sub":
        return role_sub(args.domain, args.expected, args.seconds, args.executor)
    if args.role == "udp_sub":
        return role_udp_sub(args.port, args.expected)

    with progress.Bar(2 + len(args.executors), "latency runs", "run") as bar:
        c = run_ddsperf(args.domain, args.rate, args.seconds)
        bar.update()
        rows = []
        for i, ex in enumerate(args.executors):
            rows.append(run_ours(args.domain + 1 + i, args.rate, args.seconds, ex))
            bar.update()
        udp = run_python_udp(args.rate, min(args.seconds, 5.0), args.port)
        bar.update()
    print(f"one-way latency, {TYPE} at {args.rate:.0f} Hz for {args.seconds:.0f} s, loopback "
          f"(command: {' '.join(sys.argv)}; load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores)")
    print("| path | p50 [us] | p99 [us] | max [us] | samples | lost | CPU/msg pub [us] | CPU/msg sub [us] |")
    print("|---|---|---|---|---|---|---|---|")
    for ours in rows:
        print(f"| force_graph node -> node, {ours['executor']} executor | {ours['p50']:.1f} | {ours['p99']:.1f} | "
              f"{ours['max']:.1f} | {ours['received']} | {ours['lost']} | {ours['pub_cpu_us']:.0f} | "
              f"{ours['sub_cpu_us']:.0f} |")
    print(f"| bare Python UDP datagram, no DDS (interpreter floor) | {udp['p50']:.1f} | {udp['p99']:.1f} | "
          f"{udp['max']:.1f} | {udp['n']} | - | - | - |")
    if c:
        print(f"| ddsperf C ping-pong / 2 | {c['p50']:.1f} | {c['p99']:.1f} | {c['max']:.1f} | "
              f"{c['roundtrips']} | - | - | - |")
    print()
    for ours in rows:
        line = f"{ours['executor']}: loss {ours['lost']} (target 0), in order: {ours['in_order']}"
        line += (f"; vs UDP floor p50 {ours['p50'] / udp['p50']:.1f}x (target <= 2x), "
                 f"p99 {ours['p99'] / udp['p99']:.1f}x (<= 3x)")
        if c:
            line += f"; vs ddsperf p50 {ours['p50'] / c['p50']:.1f}x, p99 {ours['p99'] / c['p99']:.1f}x"
        t = ours["timer"]
        print(line + f"; publisher timer overruns {t['overruns']}, jitter p50 {t['jitter_p50_s'] * 1e6:.0f} us "
              f"p99 {t['jitter_p99_s'] * 1e6:.0f} us")
    if not c:
        print("ddsperf not found (apt-get install cyclonedds-tools) - no C baseline")
    print("CPU/msg = process CPU time (user + system, all threads) over the run / messages: publisher incl. its "
          "timer wake-ups, subscriber from its first sample on")
    progress.done(None, file=sys.stderr)


if __name__ == "__main__":
    main()

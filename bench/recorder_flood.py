"""Recorder under a flood: does a 1 kHz control topic survive a flooded neighbour topic?

Three processes on a private loopback domain (issue 10 item 1):

- a flood publisher: pre-serialised WrenchStamped on ``/flood`` as fast as one
  Python process can write (reliable, keep-last 10, like a careless ``topic pub``);
- a control publisher: ``force_graph_msgs/msg/ActuatorCommand`` on ``/actuator_command``
  at 1 kHz with ``sequence`` = 0, 1, 2, ... (default QoS, as torque_servo publishes);
- ``fgraph bag record -a``, stopped with SIGINT after the control publisher is done.

Prints, per topic, what was published, what reached the bag, the distinct
sequence numbers stored, and what the recorder itself said it lost. Bounded in
time: ``--seconds`` of control traffic plus a few seconds of start-up and drain.

Usage: ``PYTHONPATH=. .venv/bin/python bench/recorder_flood.py [--seconds 3] [--no-flood] [--out DIR]``
"""

from __future__ import annotations

import argparse
import shutil
import signal
import struct
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from force_graph import dds_config, progress  # noqa: E402

CONTROL = "/actuator_command"
CONTROL_TYPE = "force_graph_msgs/msg/ActuatorCommand"
FLOOD = "/flood"
FLOOD_TYPE = "geometry_msgs/msg/WrenchStamped"


def _flood_role(seconds: float) -> None:
    """Publish /flood as fast as possible for ``seconds``; print the count."""
    from force_graph import cdr, msgs, qos
    from force_graph.node import Node

    node = Node("flood_pub")
    pub = node.create_publisher(FLOOD_TYPE, FLOOD, qos.DEFAULT)
    msg = msgs.get(FLOOD_TYPE)()
    msg.header.frame_id = "ft_sensor"
    data = cdr.serialize(msg)
    print("flood ready", flush=True)
    end = time.monotonic() + seconds
    n = 0
    while time.monotonic() < end:
        for _ in range(1000):
            pub.publish_raw(data)
        n += 1000
    print(f"flood published {n}", flush=True)
    node.destroy()


def _control_role(rate_hz: float, count: int, depth: int) -> None:
    """Wait for one subscriber, publish ``count`` sequenced commands at ``rate_hz``, print the count."""
    from force_graph import msgs, qos
    from force_graph.node import Node

    node = Node("control_pub")
    pub = node.create_publisher(CONTROL_TYPE, CONTROL, qos.DEFAULT.replace(depth=depth))
    deadline = time.monotonic() + 20.0
    while pub.matched_count < 1 and time.monotonic() < deadline:
        node.spin_once(0.01)
    cls = msgs.get(CONTROL_TYPE)
    sent = [0]

    def tick() -> None:
        msg = cls()
        msg.name = ["joint_3"]
        msg.voltage = [0.0]
        msg.sequence = sent[0]
        pub.publish(msg)
        sent[0] += 1

    node.create_timer(1.0 / rate_hz, tick)
    node.spin(until=lambda: sent[0] >= count)
    try:
        pub.wait_for_acks(2)
    except Exception:  # cyclonedds 11 raises on its own timeout path
        pass
    print(f"control published {sent[0]}", flush=True)
    node.destroy()


def _sequence_of(data: bytes) -> int:
    """``sequence`` of a serialised ActuatorCommand (its last field, uint64, 8-aligned)."""
    return struct.unpack_from("<Q", data, len(data) - 8)[0]


def run(seconds: float, flood: bool, out: Path, rate_hz: float = 1000.0, depth: int = 10) -> dict:
    from force_graph.bag import read_raw
    from force_graph.launch import Graph, fgraph_argv

    domain = dds_config.free_domain_id(150, 50)
    bag = out / "flood_bag"
    if bag.exists():
        shutil.rmtree(bag)
    me = [sys.executable, str(Path(__file__).resolve())]
    count = int(seconds * rate_hz)
    lines: list[str] = []
    with Graph(domain, log=lambda name, line: lines.append(f"[{name}] {line}"),
               env={"PYTHONPATH": str(Path(__file__).resolve().parents[1])}) as graph:
        rec = graph.start_command(fgraph_argv("bag", "record", "-a", "-o", str(bag)), "recorder")
        graph.wait(lambda: any(ln.startswith("recording to") for ln in rec.lines), 30, "recorder start")
        if flood:
            fl = graph.start_command(me + ["--role", "flood", "--seconds", str(seconds + 4.0)], "flood")
            graph.wait(lambda: any(f"'{FLOOD}'" in ln for ln in rec.lines), 30, "recorder on /flood")
        ctl = graph.start_command(me + ["--role", "control", "--count", str(count), "--rate", str(rate_hz),
                                        "--control-depth", str(depth)],
                                  "control")
        t0 = time.monotonic()
        with progress.Bar(seconds, "control traffic", "s", precision=1) as bar:  # the publisher's wall time
            graph.wait(lambda: bar.set(min(time.monotonic() - t0, seconds)) or not ctl.alive, seconds * 3 + 30,
                       "the control publisher to finish")
        graph.wait_for_exit(ctl, 30)
        if flood:
            graph.wait_for_exit(fl, 30)
        graph.stop(rec, timeout=60)
    pub_counts = {}
    for ln in lines:
        for who, topic in (("flood", FLOOD), ("control", CONTROL)):
            if ln.startswith(f"[{who}] {who} published "):
                pub_counts[topic] = int(ln.rsplit(" ", 1)[1])
    stored: dict[str, int] = {}
    seqs: set[int] = set()
    for m in read_raw(bag):
        stored[m.topic] = stored.get(m.topic, 0) + 1
        if m.topic == CONTROL:
            seqs.add(_sequence_of(m.data))
    summary = [ln.split("] ", 1)[1] for ln in lines if ln.startswith("[recorder]")]
    return {"published": pub_counts, "stored": stored, "distinct_sequences": len(seqs),
            "recorder": summary}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0, help="control traffic duration [s]")
    p.add_argument("--no-flood", action="store_true", help="baseline without the flood")
    p.add_argument("--control-depth", type=int, default=10,
                   help="writer history depth of the 1 kHz publisher (default 10, ROS default QoS)")
    p.add_argument("--role", choices=["flood", "control"], help=argparse.SUPPRESS)
    p.add_argument("--count", type=int, default=3000, help=argparse.SUPPRESS)
    p.add_argument("--rate", type=float, default=1000.0, help=argparse.SUPPRESS)
    p.add_argument("--out", help="folder for the bag (default: a temporary folder, removed)")
    args = p.parse_args(argv)
    if args.role == "flood":
        _flood_role(args.seconds)
        return 0
    if args.role == "control":
        _control_role(args.rate, args.count, args.control_depth)
        return 0
    tmp = None
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
    else:
        tmp = out = Path(tempfile.mkdtemp(prefix="recorder_flood_"))
    try:
        t0 = time.monotonic()
        r = run(args.seconds, not args.no_flood, out, depth=args.control_depth)
        print(f"recorder_flood: {args.seconds:g} s of 1 kHz {CONTROL}"
              f"{'' if args.no_flood else ' beside a flood on ' + FLOOD}, writer depth {args.control_depth} "
              f"({time.monotonic() - t0:.1f} s wall)")
        print(f"{'topic':<20} {'published':>10} {'in bag':>10}")
        for topic in (CONTROL, FLOOD):
            if topic in r["published"] or topic in r["stored"]:
                print(f"{topic:<20} {r['published'].get(topic, '?'):>10} {r['stored'].get(topic, 0):>10}")
        print(f"distinct sequence numbers of {CONTROL} in the bag: {r['distinct_sequences']}")
        print("recorder said:")
        for ln in r["recorder"]:
            if not ln.startswith(("subscribed", "recording to", "recording: ", "outputs in:")):
                print(f"  {ln}")
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    progress.done([out / "flood_bag"] if tmp is None else None,
                  note="" if tmp is None else "the bag was in a temporary folder, removed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.exit(main())

"""``make demo`` for now: a two-process pub/sub graph on a private domain, measured.

Starts ``wrench_talker`` (100 Hz force command) and ``wrench_listener`` as separate
processes, receives the same topic in this process, and prints the rate and the
one-way age of each message. Replaced by the whole-graph demo when it exists.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from force_graph import qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import Graph
from force_graph.node import Node


def main(seconds: float = 5.0) -> int:
    domain = int(os.environ.get("ROS_DOMAIN_ID", "77"))
    with Graph(domain, log=lambda name, line: None) as graph:
        graph.start("wrench_talker", params={"rate": 100.0, "force_z": -10.0})
        graph.start("wrench_listener")
        graph.wait_for_nodes(["/wrench_talker", "/wrench_listener"], timeout=30)
        ages, stamps = [], []
        with Node("demo_probe", domain_id=domain, install_signal_handlers=False) as probe:
            def on_msg(msg):
                ages.append((probe.now_ns() - stamp_to_ns(msg.header.stamp)) / 1e9)
                stamps.append(probe.now_ns() / 1e9)
            probe.create_subscription("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", on_msg,
                                      qos.DEFAULT)
            probe.spin(timeout=seconds)
        listener_lines = [l for l in graph.procs[1].lines if "force z" in l]
    if len(stamps) < 2:
        print("demo: no messages received", file=sys.stderr)
        return 1
    a = np.array(ages) * 1e3
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    print(f"domain {domain}: wrench_talker -> wrench_listener (+ this probe), {seconds:.0f} s")
    print(f"  received {len(stamps)} messages at {rate:.1f} Hz (talker set to 100 Hz)")
    print(f"  one-way age p50 {np.percentile(a, 50):.3f} ms, p99 {np.percentile(a, 99):.3f} ms, max {a.max():.3f} ms")
    print(f"  listener process logged {len(listener_lines)} messages; last: {listener_lines[-1] if listener_lines else '-'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

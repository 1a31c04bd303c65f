"""Serialise/deserialise cost: the generated codec (force_graph.cdr) vs cyclonedds' and rosbags' own.

    .venv/bin/python bench/cdr_codec.py [--n 20000]

Prints microseconds per call for the message types on the graph's hot paths.
"""

from __future__ import annotations

import argparse
import sys
import time

from force_graph import cdr, convert, msgs, progress


def _per_call_us(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def samples():
    W = msgs.get("geometry_msgs/msg/WrenchStamped")
    w = W()
    w.header.frame_id, w.wrench.force.z = "ft_sensor", -10.0
    J = msgs.get("sensor_msgs/msg/JointState")
    j = J(name=[f"joint{i}" for i in range(1, 7)], position=[0.1] * 6, velocity=[0.2] * 6, effort=[0.3] * 6)
    G = msgs.get("force_graph_msgs/msg/StrainGauges")
    g = G(gauges=list(range(8)), transfer_offset=[1e-4 * i for i in range(8)])
    D = msgs.get("force_graph_msgs/msg/DynamicsCoefficients")
    d = D(q=[0.0] * 6, qd=[0.0] * 6, n=6, m=6, jacobian=[0.1] * 36, mass_matrix=[0.2] * 36, lambda_matrix=[0.3] * 36,
          jacobian_bar=[0.4] * 36, coriolis=[0.5] * 90, centrifugal=[0.6] * 36, gravity=[0.7] * 6)
    return [w, j, g, d]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000)
    n = ap.parse_args().n
    store = msgs.typestore()
    print("| type | bytes | force_graph.cdr ser / de [us] | cyclonedds ser / de [us] | rosbags ser / de [us] |")
    print("|---|---|---|---|---|")
    for msg in progress.track(samples(), "codecs", "type"):
        name = msgs.ros_type_of(msg)
        data = cdr.serialize(msg)
        rb = convert.to_rosbags(msg)
        cls = type(msg)
        row = [_per_call_us(lambda: cdr.serialize(msg), n), _per_call_us(lambda: cdr.deserialize(cls, data), n),
               _per_call_us(msg.serialize, n // 4), _per_call_us(lambda: cls.deserialize(data), n // 4),
               _per_call_us(lambda: store.serialize_cdr(rb, name), n // 4),
               _per_call_us(lambda: store.deserialize_cdr(data, name), n // 4)]
        progress.echo(f"| {name} | {len(data)} | {row[0]:.1f} / {row[1]:.1f} | {row[2]:.1f} / {row[3]:.1f} | "
                      f"{row[4]:.1f} / {row[5]:.1f} |")
    progress.done(None, file=sys.stderr)


if __name__ == "__main__":
    main()

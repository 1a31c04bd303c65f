"""Bag write throughput, in process (no DDS): WrenchStamped + JointState at 10 kHz aggregate.

Prints, per chunk compression: messages/s and MB/s the writer sustains, CPU
time per message (``time.process_time``), and the file size one minute of the
same 10 kHz mix takes on disk. CDR serialisation (rosbags) is timed apart,
since the recorder receives bytes already serialised and never pays it.

Usage: ``PYTHONPATH=. .venv/bin/python bench/bag_throughput.py [--seconds 10]``
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from rosbags.typesys import Stores, get_typestore

from force_graph.bag import SENSOR_DATA_QOS, BagWriter, read_raw
from force_graph.bag.samples import JOINT_STATE, WRENCH, joint_state, wrench_stamped

T0 = 1_700_000_000_000_000_000  # [ns]


def make_stream(seconds: float, rate_hz: float) -> tuple[list[tuple[str, bytes, int]], float]:
    """Interleaved (topic, cdr, log_time_ns) for both topics at rate_hz/2 each; returns CPU s spent."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    period_ns = int(2e9 / rate_hz)  # each topic runs at half the aggregate rate
    n = int(seconds * rate_hz / 2)
    out = []
    cpu0 = time.process_time()
    for i in range(n):
        t = T0 + i * period_ns
        out.append(("/ft/wrench", bytes(ts.serialize_cdr(wrench_stamped(ts, i, t), WRENCH)), t))
        out.append(("/joint_states", bytes(ts.serialize_cdr(joint_state(ts, i, t), JOINT_STATE)), t + period_ns // 2))
    return out, time.process_time() - cpu0


def bench(stream: list[tuple[str, bytes, int]], seconds: float, compression: str, root: Path) -> dict[str, float]:
    """Write ``stream`` once; return throughput and size figures."""
    folder = root / f"bench_{compression}"
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with BagWriter(
        folder,
        [("/ft/wrench", WRENCH, SENSOR_DATA_QOS), ("/joint_states", JOINT_STATE)],
        compression=compression,
    ) as bag:
        for topic, data, t in stream:
            bag.write(topic, data, t)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    payload = sum(len(d) for _, d, _ in stream)
    size = sum(p.stat().st_size for p in folder.glob("*.mcap"))
    read0 = time.perf_counter()
    n_read = sum(1 for _ in read_raw(folder))
    read_s = time.perf_counter() - read0
    assert n_read == len(stream)
    return {
        "msgs_per_s": len(stream) / wall,
        "mb_per_s": payload / wall / 1e6,
        "cpu_us_per_msg": cpu / len(stream) * 1e6,
        "mib_per_minute": size / seconds * 60 / 2**20,
        "ratio": payload / size,
        "read_msgs_per_s": n_read / read_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated recording length [s]")
    parser.add_argument("--rate", type=float, default=10_000.0, help="aggregate message rate [Hz]")
    args = parser.parse_args()
    stream, ser_cpu = make_stream(args.seconds, args.rate)
    payload = sum(len(d) for _, d, _ in stream)
    print(
        f"{len(stream)} messages = {args.seconds:g} s at {args.rate:g} Hz aggregate "
        f"(WrenchStamped + 7-joint JointState, {payload / len(stream):.0f} B CDR mean)"
    )
    print(f"rosbags serialize_cdr (not paid by the recorder): {ser_cpu / len(stream) * 1e6:.1f} us CPU/msg")
    print(
        f"{'compression':<12}{'msgs/s':>10}{'MB/s':>8}{'CPU us/msg':>12}{'core %':>8}"
        f"{'MiB/min':>9}{'ratio':>7}{'read msgs/s':>13}"
    )
    root = Path(tempfile.mkdtemp(prefix="bag_bench_"))
    try:
        for compression in ("zstd", "lz4", "none"):
            r = bench(stream, args.seconds, compression, root)
            print(
                f"{compression:<12}{r['msgs_per_s']:>10.0f}{r['mb_per_s']:>8.2f}{r['cpu_us_per_msg']:>12.2f}"
                f"{args.rate * r['cpu_us_per_msg'] * 1e-4:>8.1f}"
                f"{r['mib_per_minute']:>9.2f}{r['ratio']:>7.2f}{r['read_msgs_per_s']:>13.0f}"
            )
    finally:
        shutil.rmtree(root)
    print(f"core % = CPU share of one core the writer takes at {args.rate:g} Hz; MiB/min = disk per minute")


if __name__ == "__main__":
    main()

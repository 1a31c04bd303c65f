"""Bag write throughput: WrenchStamped + JointState at 10 kHz aggregate, in process and over DDS.

In process (no DDS), per chunk compression: messages/s and MB/s the writer
sustains, CPU time per message (``time.process_time``), and the file size one
minute of the same 10 kHz mix takes on disk. CDR serialisation (rosbags) is
timed apart, since the recorder receives bytes already serialised.

Over DDS (``--dds``): a real ``fgraph bag record`` process records what a
publisher process sends (reliable, pre-serialised CDR in 1 kHz bursts) on a
private loopback domain; prints received/lost counts, the recorder's CPU per
message from ``/proc/PID/stat`` over the publishing window, and its queue peak.

Usage: ``PYTHONPATH=. .venv/bin/python bench/bag_throughput.py [--seconds 10] [--dds] [--dds-only]``
"""

from __future__ import annotations

import argparse
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from rosbags.typesys import Stores, get_typestore

from force_graph import progress
from force_graph.bag import BagWriter, read_raw
from force_graph.qos import SENSOR_DATA
from proc_stat import cpu_seconds  # noqa: E402 (bench/, the script's folder)

ROOT = Path(__file__).resolve().parents[1]


def _load_samples():
    """test/fixtures/bag_samples.py (a test fixture, not shipped), loaded by path."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bag_samples", ROOT / "test" / "fixtures" / "bag_samples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_samples = _load_samples()
JOINT_STATE, WRENCH = _samples.JOINT_STATE, _samples.WRENCH
joint_state, wrench_stamped = _samples.joint_state, _samples.wrench_stamped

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
        [("/ft/wrench", WRENCH, SENSOR_DATA), ("/joint_states", JOINT_STATE)],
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


PUBLISHER = textwrap.dedent(
    """
    import importlib.util, sys, time
    from force_graph import msgs, qos
    from force_graph.node import Node

    spec = importlib.util.spec_from_file_location("bag_samples", sys.argv[3])  # test/fixtures/bag_samples.py
    samples = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(samples)
    JOINT_STATE, WRENCH, joint_state, wrench_stamped = (samples.JOINT_STATE, samples.WRENCH,
                                                        samples.joint_state, samples.wrench_stamped)

    seconds, rate = float(sys.argv[1]), float(sys.argv[2])
    ts = msgs.typestore()
    node = Node("bench_publisher", install_signal_handlers=False)
    pubs = [node.create_publisher(WRENCH, "/ft/wrench", qos.DEFAULT),
            node.create_publisher(JOINT_STATE, "/joint_states", qos.DEFAULT)]
    data = [[bytes(ts.serialize_cdr(wrench_stamped(ts, i, i), WRENCH)) for i in range(100)],
            [bytes(ts.serialize_cdr(joint_state(ts, i, i), JOINT_STATE)) for i in range(100)]]
    node.spin(until=lambda: all(p.matched_count for p in pubs), timeout=30)
    burst = int(rate / 2 / 1000)  # per topic per 1 ms tick
    ticks, sent = int(seconds * 1000), [0]
    def tick():
        for _ in range(burst):
            for pub, cdr in zip(pubs, data):
                pub.publish_raw(cdr[sent[0] % 100])
            sent[0] += 1
    timer = node.create_timer(0.001, tick)
    print("start", flush=True)
    node.spin(until=lambda: sent[0] >= ticks * burst, timeout=seconds * 5)
    timer.cancel()
    for p in pubs:
        p.wait_for_acks(10)
    print("published", 2 * sent[0], flush=True)
    node.destroy()
    """
)


def bench_dds(seconds: float, rate: float, root: Path, domain_id: int, realtime: bool) -> dict[str, float]:
    """Record ``rate`` Hz aggregate for ``seconds`` through the real recorder process."""
    from force_graph import dds_config
    from force_graph.bag import bag_info
    from force_graph.launch import fgraph_argv

    env = dds_config.child_env(domain_id, None)
    folder = root / "dds"
    rec_argv = fgraph_argv("bag", "record", "-o", str(folder), "/ft/wrench", "/joint_states")
    rec = subprocess.Popen(rec_argv + (["--realtime"] if realtime else []), env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pub = subprocess.Popen([sys.executable, "-c", PUBLISHER, str(seconds), str(rate),
                            str(ROOT / "test" / "fixtures" / "bag_samples.py")], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = pub.stdout.readline()
        if not line.startswith("start"):
            raise RuntimeError(f"publisher failed: {line}{pub.stdout.read()}")
        cpu0, wall0 = cpu_seconds(rec.pid), time.perf_counter()
        line = pub.stdout.readline()
        cpu1, wall1 = cpu_seconds(rec.pid), time.perf_counter()
        published = int(line.split()[1])
        pub.wait(30)
        rec.send_signal(signal.SIGINT)
        out, _ = rec.communicate(timeout=60)
    finally:
        for proc in (pub, rec):
            if proc.poll() is None:
                proc.kill()
    lost = next(int(l.split()[2]) for l in out.splitlines() if l.startswith("lost messages:"))
    peak = next(int(l.split("queue peak ")[1].split(",")[0]) for l in out.splitlines() if "queue peak" in l)
    info = bag_info(folder)
    return {
        "published": published,
        "recorded": info.message_count,
        "lost": lost,
        "wall_s": wall1 - wall0,
        "msgs_per_s": info.message_count / (wall1 - wall0),
        "cpu_us_per_msg": (cpu1 - cpu0) / max(info.message_count, 1) * 1e6,
        "core_pct": (cpu1 - cpu0) / (wall1 - wall0) * 100,
        "queue_peak": peak,
        "mib": info.size_bytes / 2**20,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated recording length [s]")
    parser.add_argument("--rate", type=float, default=10_000.0, help="aggregate message rate [Hz]")
    parser.add_argument("--dds", action="store_true", help="also record over DDS through `fgraph bag record`")
    parser.add_argument("--dds-only", action="store_true", help="only the DDS measurement")
    parser.add_argument("--realtime", action="store_true", help="run the recorder with --realtime")
    parser.add_argument("--domain", type=int, default=187, help="private DDS domain id for --dds")
    args = parser.parse_args()
    if not args.dds_only:
        bench_in_process(args)
    if args.dds or args.dds_only:
        root = Path(tempfile.mkdtemp(prefix="bag_bench_dds_"))
        try:
            with progress.Bar(1, "recording over DDS", "run"):  # one step: the recorder process's whole run
                r = bench_dds(args.seconds, args.rate, root, args.domain, args.realtime)
        finally:
            shutil.rmtree(root)
        print(
            f"DDS: {r['published']} published in {r['wall_s']:.2f} s -> {r['recorded']} recorded, "
            f"{r['lost']} lost in the recorder, {r['published'] - r['recorded']} not recorded in all; "
            f"{r['msgs_per_s']:.0f} msgs/s, recorder CPU {r['cpu_us_per_msg']:.1f} us/msg "
            f"({r['core_pct']:.0f} % of a core), queue peak {r['queue_peak']}, {r['mib']:.2f} MiB (zstd)"
        )
    progress.done(None, note="bags written to temporary folders, removed", file=sys.stderr)


def bench_in_process(args: argparse.Namespace) -> None:
    """The no-DDS writer figures per compression."""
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
        for compression in progress.track(("zstd", "lz4", "none"), "writer per compression", "run"):
            r = bench(stream, args.seconds, compression, root)
            progress.echo(
                f"{compression:<12}{r['msgs_per_s']:>10.0f}{r['mb_per_s']:>8.2f}{r['cpu_us_per_msg']:>12.2f}"
                f"{args.rate * r['cpu_us_per_msg'] * 1e-4:>8.1f}"
                f"{r['mib_per_minute']:>9.2f}{r['ratio']:>7.2f}{r['read_msgs_per_s']:>13.0f}"
            )
    finally:
        shutil.rmtree(root)
    print(f"core % = CPU share of one core the writer takes at {args.rate:g} Hz; MiB/min = disk per minute")


if __name__ == "__main__":
    main()

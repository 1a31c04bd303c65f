"""``fgraph bag info | reindex | record | play`` (the lead mounts these under ``fgraph bag``).

Usage standalone: ``python -m force_graph.bag.cli info bags/NAME``. A bad or
damaged bag prints one ``error: ...`` line on stderr and exits with status 1;
a bad option value exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

from ..dds_config import default_domain_id
from ..progress import done
from .errors import BagError
from .info import bag_info, format_info
from .realtime import enable_realtime
from .reindex import reindex


def _cmd_info(args: argparse.Namespace) -> int:
    print(format_info(bag_info(args.bag)))
    return 0


def _cmd_reindex(args: argparse.Namespace) -> int:
    report = reindex(args.bag, keep_original=args.keep_original)
    for f in report.files:
        if f.rewritten:
            tail = f", dropped {f.dropped_bytes} tail bytes" if f.dropped_bytes else ""
            bad = f", {f.bad_chunks} corrupt chunks skipped" if f.bad_chunks else ""
            print(f"{f.path.name}: rebuilt, {f.messages} messages recovered{tail}{bad}")
        else:
            print(f"{f.path.name}: intact, {f.messages} messages")
    if report.metadata is not None:
        meta = report.metadata
        print(f"metadata.yaml written: {meta.message_count} messages in {len(meta.files)} file(s)")
    elif report.note:
        print(report.note)
    if args.keep_original and any(f.rewritten for f in report.files):
        print("originals kept as <file>.orig")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    from .recorder import RecordOptions, record

    output = args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    options = RecordOptions(
        output=Path(output),
        topics=tuple(args.topics),
        all_topics=args.all,
        include_hidden=args.include_hidden,
        compression=args.compression,
        max_bag_size=args.max_bag_size or None,
        max_bag_duration_s=args.max_bag_duration or None,
        flush_period_s=args.flush_interval,
    )
    if args.realtime:
        print(enable_realtime(), flush=True)
    summary = record(options)
    for line in summary.lines():
        print(line, flush=True)
    done([options.output])
    return 0


def _cmd_play(args: argparse.Namespace) -> int:
    from .play import play
    from .playback import PlayOptions, parse_remaps

    options = PlayOptions(
        rate=None if args.fast else args.rate,
        topics=tuple(args.topics) if args.topics else None,
        remap=parse_remaps(args.remap),
        start_offset_s=args.start_offset,
        loop=args.loop,
        clock_hz=args.clock,
        read_ahead=args.read_ahead,
    )
    if args.realtime:
        print(enable_realtime(), flush=True)
    stats = play(args.bag, options, wait_for_subscribers_s=args.wait_for_subscribers, delay_s=args.delay)
    done(None, note=f"{stats.published} messages published on DDS domain {default_domain_id()}, no files written")
    return 0


def guarded(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Wrap a command so BagError/OSError print one ``error: ...`` line and return status 1."""

    def run(args: argparse.Namespace) -> int:
        try:
            return int(func(args))
        except BagError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        except OSError as exc:
            print(f"error: {exc.filename or ''}: {exc.strerror}", file=sys.stderr)
            return 1
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    return run


def add_parsers(subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """Add ``info`` and ``reindex`` subcommands; each sets ``func(args) -> exit code``.

    The funcs are :func:`guarded`, so a host CLI may call ``args.func(args)`` directly.
    """
    p = subparsers.add_parser("info", help="print what `ros2 bag info` prints")
    p.add_argument("bag", help="bag folder or .mcap file")
    p.set_defaults(func=guarded(_cmd_info))
    p = subparsers.add_parser("reindex", help="recover a bag whose recorder was killed")
    p.add_argument("bag", help="bag folder, or one .mcap file (only that file is rewritten)")
    p.add_argument("--keep-original", action="store_true",
                   help="keep each rewritten file's original as <file>.orig")
    p.set_defaults(func=guarded(_cmd_reindex))

    p = subparsers.add_parser("record", help="record topics from DDS into a rosbag2/MCAP bag (SIGINT ends)")
    p.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    p.add_argument("-a", "--all", action="store_true", help="record every topic, also ones that appear later")
    p.add_argument("-o", "--output", help="bag folder to create (default rosbag2_<date>-<time>)")
    p.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd",
                   help="chunk compression (default zstd)")
    p.add_argument("--max-bag-size", type=int, default=0, metavar="BYTES",
                   help="split to a new file at this size [bytes] (0 = never)")
    p.add_argument("--max-bag-duration", type=float, default=0.0, metavar="S",
                   help="split to a new file after this many seconds (0 = never)")
    p.add_argument("--include-hidden", action="store_true", help="with -a, also record hidden topics")
    p.add_argument("--flush-interval", type=float, default=0.01, metavar="S",
                   help="close a chunk at least this often [s]; bounds what a SIGKILL loses (default 0.01)")
    p.add_argument("--realtime", action="store_true",
                   help="run on SCHED_RR (root/CAP_SYS_NICE) for sub-ms timing on a loaded machine")
    p.set_defaults(func=guarded(_cmd_record))

    p = subparsers.add_parser("play", help="republish a bag with its original timing")
    p.add_argument("bag", help="bag folder or .mcap file")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="speed factor (default 1.0)")
    p.add_argument("--fast", action="store_true", help="publish as fast as possible (ignore timing)")
    p.add_argument("-l", "--loop", action="store_true", help="repeat until interrupted")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    p.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish a topic under another name")
    p.add_argument("--start-offset", type=float, default=0.0, metavar="S", help="skip this much bag time [s]")
    p.add_argument("--clock", nargs="?", type=float, const=40.0, default=None, metavar="HZ",
                   help="publish /clock from bag time at HZ (default 40)")
    p.add_argument("--read-ahead", action="store_true",
                   help="load the bag into memory before playing (default: stream from disk)")
    p.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                   help="wait up to S seconds until every topic has a subscriber before playing")
    p.add_argument("--delay", type=float, default=0.0, metavar="S",
                   help="wait S seconds more before the first message (as rosbag2's --delay: lets new "
                        "readers finish matching the player's writers)")
    p.add_argument("--realtime", action="store_true",
                   help="run on SCHED_RR (root/CAP_SYS_NICE) for sub-ms timing on a loaded machine")
    p.set_defaults(func=guarded(_cmd_play))


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone entry: ``main(["info", "bags/NAME"])``."""
    parser = argparse.ArgumentParser(prog="fgraph bag", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    add_parsers(sub)
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())

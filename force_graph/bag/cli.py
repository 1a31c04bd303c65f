"""``fgraph bag info | reindex`` (the lead mounts these under ``fgraph bag``; record/play come later).

Usage standalone: ``python -m force_graph.bag.cli info bags/NAME``. A bad or
damaged bag prints one ``error: ...`` line on stderr and exits with status 1.
"""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from .errors import BagError
from .info import bag_info, format_info
from .reindex import reindex


def _cmd_info(args: argparse.Namespace) -> int:
    print(format_info(bag_info(args.bag)))
    return 0


def _cmd_reindex(args: argparse.Namespace) -> int:
    report = reindex(args.bag)
    for f in report.files:
        if f.rewritten:
            tail = f", dropped {f.dropped_bytes} tail bytes" if f.dropped_bytes else ""
            bad = f", {f.bad_chunks} corrupt chunks skipped" if f.bad_chunks else ""
            print(f"{f.path.name}: rebuilt, {f.messages} messages recovered{tail}{bad}")
        else:
            print(f"{f.path.name}: intact, {f.messages} messages")
    print(f"metadata.yaml written: {report.messages} messages in {len(report.files)} file(s)")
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

    return run


def add_parsers(subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """Add ``info`` and ``reindex`` subcommands; each sets ``func(args) -> exit code``.

    The funcs are :func:`guarded`, so a host CLI may call ``args.func(args)`` directly.
    """
    p = subparsers.add_parser("info", help="print what `ros2 bag info` prints")
    p.add_argument("bag", help="bag folder or .mcap file")
    p.set_defaults(func=guarded(_cmd_info))
    p = subparsers.add_parser("reindex", help="recover a bag whose recorder was killed")
    p.add_argument("bag", help="bag folder (or one of its .mcap files)")
    p.set_defaults(func=guarded(_cmd_reindex))


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone entry: ``main(["info", "bags/NAME"])``."""
    parser = argparse.ArgumentParser(prog="fgraph bag", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    add_parsers(sub)
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())

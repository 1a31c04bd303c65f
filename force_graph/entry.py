"""A node process's entry point: ``main_wrapper`` (build, spin, exit codes) and ``NODE --help``."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Callable

from . import names, parent, pipes, ros_args
from .params import ParameterError

if TYPE_CHECKING:
    from .node import Node


def main_wrapper(build: Callable[[list[str]], Node], argv: list[str] | None = None) -> int:
    """Console-script entry: build the node, spin until SIGINT/SIGTERM; bad arguments exit 2.

    ``build(argv)`` constructs the node (declaring its parameters); any ParameterError,
    RosArgsError or name error becomes one clear line on stderr and exit code 2.
    """
    # Node processes keep the listener executor by default: the wait-set takes samples only when
    # the node spins, so a burst into a KEEP_LAST(10) reader loses all but the newest ten (a
    # torque_servo fed 1000 lockstep samples at once answered 62 of them in 60 s with the
    # wait-set, all 1000 in 0.9 s with the listener; the bag replay test depends on it).  The
    # wait-set wins on latency (bench/dds_latency.py): opt in with executor= or FG_EXECUTOR=waitset.
    argv = list(sys.argv[1:] if argv is None else argv)
    parent.die_with_parent()
    want_help = False
    try:
        want_help = any(a in ("-h", "--help") for a in ros_args.parse(argv).user_args)
        if want_help:
            argv = [a for a in argv if a not in ("-h", "--help")]
        node = build(argv)
        node.check_parameters()
    except (ParameterError, ros_args.RosArgsError, names.NameError_, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if want_help:
        try:
            _print_help(node)
        except BrokenPipeError:             # `NODE --help | head`
            pipes.silence_stdout()
        node.destroy()
        return 0
    try:
        node.spin()
    finally:
        node.destroy()
    return 0


def _print_help(node) -> None:
    """``NODE --help``: usage, the module's description, topics and the parameter table."""
    print(f"usage: {node.name} [--ros-args [-r from:=to] [-p name:=value] [--params-file FILE]]\n")
    module_doc = sys.modules[type(node).__module__].__doc__ if type(node).__module__ in sys.modules else None
    print((module_doc or type(node).__doc__ or "").strip() + "\n")
    hidden = {"/rosout", "/parameter_events"}
    pubs = sorted({(p.topic_name, p.ros_type) for p in node.publishers if p.topic_name not in hidden})
    subs = sorted({(s.topic_name, s.ros_type) for s in node.subscriptions if s.topic_name not in hidden})
    print("publishes:\n" + "".join(f"  {t}  [{ty}]\n" for t, ty in pubs))
    print("subscribes:\n" + "".join(f"  {t}  [{ty}]\n" for t, ty in subs))
    print("parameters:\n" + node.parameters.table())
    sys.stdout.flush()                      # a closed pipe raises here, not in the exit-time flush

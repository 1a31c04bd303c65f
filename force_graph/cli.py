"""``fgraph``: the ``ros2`` command-line verbs for a force_graph domain.

    fgraph topic list | info TOPIC [-v] | echo TOPIC [TYPE] [--once] [--field a.b] | hz TOPIC
    fgraph topic pub [-r HZ] [-t N] [--once] TOPIC TYPE "{yaml}"
    fgraph node list
    fgraph interface list | show TYPE
    fgraph run NODE [--ros-args ...]
    fgraph bag info | reindex | record | play ...

The domain id comes from ``ROS_DOMAIN_ID`` and DDS uses the project's loopback
configuration unless ``CYCLONEDDS_URI`` is set. User errors (bad options included)
print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import time

import yaml

from . import dds_config, msgs, names, parent, qos as qos_mod, ros_args
from . import cli_services, pipes, plugins

EXIT_USAGE = 2
#: Fastest ``topic pub`` rate [Hz]: a node timer publishing from Python keeps up to about
#: 10 kHz (one tick per 100 us); faster rates would only count overruns, and rates past
#: 1 GHz round the timer period to 0 ns.
MAX_PUB_RATE_HZ = 10_000.0
#: Options whose value may be a negative number (argparse would read ``-5`` as an option).
_NUMERIC_OPTIONS = {"-r", "--rate", "-t", "--times", "--count", "--timeout", "--spin-time", "--duration",
                    "--qos-depth", "-w", "--wait-matching-subscriptions", "--max-wait-time-secs", "-p",
                    "--print", "--keep-alive", "--max-bag-size", "--max-bag-duration", "--flush-interval",
                    "--start-offset", "--clock", "--wait-for-subscribers", "--window"}
_NEGATIVE_NUMBER = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one ``fgraph: error: ...`` line (not the usage block)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        where = self.prog.removeprefix("fgraph").strip()
        sys.stderr.write(f"fgraph: error: {where + ': ' if where else ''}{message} (see --help)\n")
        raise SystemExit(EXIT_USAGE)


def _join_negative_values(argv: list[str]) -> list[str]:
    """``-r -5`` -> ``-r=-5`` for numeric options, so the range check (one clear line) sees it."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in _NUMERIC_OPTIONS and i + 1 < len(argv) and _NEGATIVE_NUMBER.match(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


# ----- helpers ----------------------------------------------------------------------------------

def _observer():
    from .graph import GraphObserver
    return GraphObserver()


def _topic_type(obs, topic: str, given: str | None, wait_s: float) -> str:
    if given:
        try:
            msgs.get(given)
        except msgs.UnknownTypeError as exc:
            raise CliError(str(exc)) from None
        return msgs.normalize_name(given)
    found: set[str] = set()

    def seen(o):
        found.clear()
        found.update(o.topics().get(topic, set()))
        return bool(found)
    first = min(0.5, wait_s)  # discovery of a running graph takes a few hundred ms
    if not obs.wait_for(seen, first):
        hint = names.did_you_mean(topic, obs.topics())
        print(f"waiting up to {wait_s:g} s for topic '{topic}'{hint} to appear, to learn its type "
              f"(give the type as an argument to wait as long as it takes)", file=sys.stderr, flush=True)
        if not obs.wait_for(seen, max(wait_s - first, 0.0)):
            raise CliError(f"topic '{topic}' not found{names.did_you_mean(topic, obs.topics())} "
                           "(give its type as an argument to wait for it)")
    if len(found) > 1:
        raise CliError(f"topic '{topic}' has several types: {', '.join(sorted(found))}")
    return found.pop()


def _profile_from_args(args, base: qos_mod.QosProfile) -> qos_mod.QosProfile:
    changes = {}
    if getattr(args, "qos_profile", None):
        base = qos_mod.by_name(args.qos_profile)
    if getattr(args, "qos_reliability", None):
        changes["reliability"] = args.qos_reliability
    if getattr(args, "qos_durability", None):
        changes["durability"] = args.qos_durability
    if getattr(args, "qos_depth", None):
        changes["depth"] = args.qos_depth
    return base.replace(**changes)


def _add_qos_args(p, verb: str = "subscribe"):
    base = ("default: adapted to the publishers (best effort if any is, transient local if all are)"
            if verb == "subscribe" else "default: the 'default' profile, reliable, volatile, depth 10")
    p.add_argument("--qos-profile", choices=sorted(qos_mod.PROFILES),
                   help=f"QoS preset to {verb} with ({base})")
    p.add_argument("--qos-reliability", choices=[qos_mod.RELIABLE, qos_mod.BEST_EFFORT],
                   help="reliability, overriding the one of --qos-profile")
    p.add_argument("--qos-durability", choices=[qos_mod.VOLATILE, qos_mod.TRANSIENT_LOCAL],
                   help="durability, overriding the one of --qos-profile")
    p.add_argument("--qos-depth", type=int, metavar="N", help="history depth, overriding the one of --qos-profile")


def _make_node(name: str):
    from .node import Node
    return Node(f"{name}_{os.getpid()}", install_signal_handlers=True)


# ----- topic ------------------------------------------------------------------------------------

def cmd_topic_list(args) -> int:
    with _observer() as obs:
        obs.wait_for(lambda o: False, args.spin_time)
        topics = obs.topics(include_hidden=args.include_hidden_topics)
    for name in sorted(topics):
        print(f"{name} [{', '.join(sorted(topics[name]))}]" if args.show_types else name)
    return 0


def cmd_topic_info(args) -> int:
    topic = names.resolve(args.topic)
    with _observer() as obs:
        typ = _topic_type(obs, topic, None, args.spin_time)
        pubs, subs = obs.publishers(topic), obs.subscribers(topic)
    print(f"Type: {typ}")
    print(f"Publisher count: {len(pubs)}")
    if args.verbose:
        for ep in pubs:
            print(f"  endpoint gid {ep.guid}  participant {ep.participant}  qos {ep.qos}")
    print(f"Subscription count: {len(subs)}")
    if args.verbose:
        for ep in subs:
            print(f"  endpoint gid {ep.guid}  participant {ep.participant}  qos {ep.qos}")
    return 0


def _field(value: dict, path: str | None):
    if not path:
        return value
    for part in path.split("."):
        if not isinstance(value, dict) or part not in value:
            raise CliError(f"field '{path}' not in message")
        value = value[part]
    return value


def cmd_topic_echo(args) -> int:
    from .convert import to_dict
    topic = names.resolve(args.topic)
    with _observer() as obs:
        typ = _topic_type(obs, topic, args.type, args.spin_time)
        profile = _profile_from_args(args, obs.adapted_qos(topic))
    if args.field:  # validate the field path on an empty message before subscribing
        _field(to_dict(msgs.get(typ)()), args.field)
    node = _make_node("fgraph_echo")
    count = [0]
    closed = [False]  # stdout's reader went away (`| head`): stop, quietly

    def on_msg(msg):
        if closed[0]:
            return
        value = _field(to_dict(msg), args.field)
        text = yaml.safe_dump(value, sort_keys=False, default_flow_style=False, allow_unicode=True)
        try:
            sys.stdout.write(text if isinstance(value, dict) else text.replace("\n...\n", "\n"))
            sys.stdout.write("---\n")
            sys.stdout.flush()
        except BrokenPipeError:
            closed[0] = True
            return
        count[0] += 1
    sub = node.create_subscription(typ, topic, on_msg, profile)

    def say_waiting():
        if not count[0] and not sub.publisher_count:
            print(f"waiting for a publisher on '{topic}' [{typ}]", file=sys.stderr, flush=True)
        waiting.cancel()
    waiting = node.create_timer(1.0, say_waiting)
    limit = 1 if args.once else args.count
    try:
        node.spin(until=lambda: closed[0] or (limit is not None and count[0] >= limit), timeout=args.timeout)
    finally:
        node.destroy()
    if closed[0]:
        pipes.silence_stdout()
    return 0


def cmd_topic_hz(args) -> int:
    import numpy as np
    topic = names.resolve(args.topic)
    with _observer() as obs:
        typ = _topic_type(obs, topic, args.type, args.spin_time)
        profile = _profile_from_args(args, obs.adapted_qos(topic))
    node = _make_node("fgraph_hz")
    stamps: list[float] = []
    node.create_subscription(typ, topic, lambda data: stamps.append(time.monotonic()), profile, raw=True,
                             inline=True)
    def report():
        window = np.diff(np.array(stamps[-(args.window + 1):])) if len(stamps) > 1 else np.array([])
        if window.size:
            print(f"average rate: {1.0 / window.mean():.3f}\n\tmin: {window.min():.6f}s max: {window.max():.6f}s "
                  f"std dev: {window.std():.6f}s window: {window.size + 1}", flush=True)
        else:
            print("no new messages", flush=True)
    node.create_timer(1.0, report)
    try:
        node.spin(timeout=args.duration)
    finally:
        node.destroy()
    return 0


def _check_pub_topic(topic: str, ros_type: str, force: bool) -> None:
    """Refuse a type other than the one the topic's endpoints use (``--force``: publish anyway);
    warn, with the close names, when nothing on the graph uses the topic."""
    with _observer() as obs:
        obs.wait_for(lambda o: topic in o.topics(include_hidden=True), 0.5)   # discovery: a few 100 ms
        types = obs.topics(include_hidden=True).get(topic, set())
        if types and ros_type not in types:
            n = len(obs.subscribers(topic)) + len(obs.publishers(topic))
            msg = (f"topic '{topic}' carries {', '.join(sorted(types))} ({n} endpoint(s)), not {ros_type}: "
                   "nothing there would receive it")
            if not force:
                raise CliError(msg + " (--force publishes anyway)")
            print(f"warning: {msg}; publishing anyway (--force)", file=sys.stderr, flush=True)
        elif not types:
            print(f"warning: no node uses topic '{topic}' yet{names.did_you_mean(topic, obs.topics())}",
                  file=sys.stderr, flush=True)


def cmd_topic_pub(args) -> int:
    from .clock import stamp_to_ns
    from .convert import MessageValueError, from_dict
    topic = names.resolve(args.topic)
    try:
        cls = msgs.get(args.type)
    except msgs.UnknownTypeError as exc:
        raise CliError(str(exc)) from None
    try:
        data = ros_args.yaml_load(args.values) if args.values else {}
    except yaml.YAMLError as exc:
        raise CliError(f"values are not valid YAML: {ros_args.yaml_error_line(exc)}") from None
    if data is not None and not isinstance(data, dict):
        raise CliError(f"values must be a YAML mapping like \"{{field: value}}\", got {args.values!r}")
    try:
        from_dict(cls, data)  # validate fully before anything is published
    except MessageValueError as exc:
        raise CliError(str(exc)) from None
    if not (0 < args.rate <= MAX_PUB_RATE_HZ):  # NaN fails too
        raise CliError(f"rate must be > 0 and <= {MAX_PUB_RATE_HZ:g} Hz (what a node timer keeps up with), "
                       f"got {args.rate:g}")
    if args.times is not None and args.times < 1:
        raise CliError(f"times must be >= 1, got {args.times}")
    if args.print_every < 1:
        raise CliError(f"print must be >= 1, got {args.print_every}")
    if not (args.max_wait_time_secs >= 0):
        raise CliError(f"max-wait-time-secs must be >= 0 s, got {args.max_wait_time_secs:g}")
    if args.wait_matching_subscriptions is not None and args.wait_matching_subscriptions < 0:
        raise CliError(f"wait-matching-subscriptions must be >= 0, got {args.wait_matching_subscriptions}")
    profile = _profile_from_args(args, qos_mod.DEFAULT)
    _check_pub_topic(topic, msgs.ros_type_of(cls), args.force)
    times = 1 if args.once else args.times
    wait_subs = args.wait_matching_subscriptions
    if wait_subs is None:
        wait_subs = 1 if times else 0
    node = _make_node("fgraph_pub")
    # 'header: auto' / 'stamp: now' on a graph that publishes /clock (lockstep) take sim time, as the
    # graph's own nodes stamp: a wall-clock stamp would lie hours ahead of every sample
    sim_now = [None]
    uses_now = from_dict(cls, data, now_ns=1) != from_dict(cls, data, now_ns=2)
    try:
        pub = node.create_publisher(cls, topic, profile)
        clock = node.create_subscription("rosgraph_msgs/msg/Clock", "/clock", lambda m: sim_now.__setitem__(
            0, stamp_to_ns(m.clock)), qos_mod.CLOCK) if uses_now else None
        if wait_subs > 0:
            t0 = time.monotonic()
            deadline = t0 + args.max_wait_time_secs
            node.spin_once(0.05)  # a subscriber already running matches within a few ms
            if pub.matched_count < wait_subs:
                print(f"waiting for {wait_subs} matching subscription(s) on '{topic}' "
                      f"(up to {args.max_wait_time_secs:g} s, -w/--max-wait-time-secs)", flush=True)
            while pub.matched_count < wait_subs and time.monotonic() < deadline and node.ok:
                node.spin_once(0.01)
            if pub.matched_count < wait_subs:
                print(f"{pub.matched_count} of {wait_subs} subscription(s) matched after "
                      f"{time.monotonic() - t0:.1f} s: publishing anyway", flush=True)
        if clock is not None:
            node.spin(until=lambda: clock.publisher_count > 0, timeout=0.2)     # discovery of a /clock writer
            if clock.publisher_count:
                node.spin(until=lambda: sim_now[0] is not None, timeout=2.0)
            if sim_now[0] is not None and not args.quiet:
                print(f"stamping with the graph's /clock (sim time {sim_now[0] * 1e-9:.4f} s)", flush=True)
        sent = [0]

        def tick():
            msg = from_dict(cls, data, now_ns=node.now_ns() if sim_now[0] is None else sim_now[0])
            pub.publish(msg)
            sent[0] += 1
            if not args.quiet and (sent[0] - 1) % args.print_every == 0:
                print(f"publishing #{sent[0]}: {msgs.ros_type_of(cls)}", flush=True)
        tick()
        if times is None or times > 1:
            node.create_timer(1.0 / args.rate, tick)
            node.spin(until=lambda: times is not None and sent[0] >= times)
        # let reliable readers acknowledge the last samples before the writer goes away
        pub.wait_for_acks(1.0)
        if args.keep_alive > 0:
            node.spin(timeout=args.keep_alive)
    finally:
        node.destroy()
    return 0


# ----- node / interface / run ------------------------------------------------------------------

def cmd_node_list(args) -> int:
    with _observer() as obs:
        obs.wait_for(lambda o: False, args.spin_time)
        nodes = obs.nodes()
    if len(set(nodes)) != len(nodes):                 # as ros2 node list does
        print("WARNING: Be aware that there are nodes in the graph that share an exact name, which can have "
              "unintended side effects: " + ", ".join(sorted({n for n in nodes if nodes.count(n) > 1})),
              file=sys.stderr)
    for n in nodes:
        print(n)
    return 0


def _service_of(topic: str) -> str | None:
    """rq/<name>Request -> /<name> (the service a request topic belongs to), else None."""
    if topic.startswith("rq/") and topic.endswith("Request"):
        return "/" + topic[3:-len("Request")]
    return None


def cmd_node_info(args) -> int:
    """Publishers, subscribers and services of a node, shaped like ``ros2 node info``."""
    name = args.node if args.node.startswith("/") else "/" + args.node
    with _observer() as obs:
        obs.wait_for(lambda o: name in o.nodes(), args.spin_time)
        if name not in obs.nodes():
            raise CliError(f"node '{name}' not found (known: {', '.join(obs.nodes()) or 'none'})")
        writers, readers = obs.node_endpoints(name)
    topic_rows = lambda eps: sorted({(e.topic, e.type) for e in eps if e.topic.startswith("/")})
    service_rows = sorted({(_service_of(e.topic), e.type.replace("_Request", "").replace("::", "/"))
                           for e in readers if _service_of(e.topic)})
    client_rows = sorted({(_service_of(e.topic), e.type.replace("_Request", "").replace("::", "/"))
                          for e in writers if _service_of(e.topic)})
    print(name)
    for title, rows in (("Subscribers", topic_rows(readers)), ("Publishers", topic_rows(writers)),
                        ("Service Servers", service_rows), ("Service Clients", client_rows)):
        print(f"  {title}:")
        for topic, typ in rows:
            print(f"    {topic}: {typ}")
    return 0


def cmd_interface_list(args) -> int:
    for name in sorted(msgs.typestore().fielddefs):
        if "/msg/" in name:
            print(name)
    return 0


def cmd_interface_show(args) -> int:
    name = msgs.normalize_name(args.type)
    try:
        msgs.get(name)
    except msgs.UnknownTypeError as exc:
        raise CliError(str(exc)) from None
    pkg, _, base = name.split("/")
    if pkg == msgs.MSG_PACKAGE:
        print((msgs.msg_dir() / f"{base}.msg").read_text(), end="")
    else:
        print(msgs.msgdef(name).split("=" * 80)[0], end="")
    return 0


def cmd_run(args, rest: list[str]) -> int:
    target = plugins.nodes().get(args.node)
    if target is None:
        raise CliError(f"unknown node '{args.node}' (known: {', '.join(sorted(plugins.nodes()))})")
    module, func = target.split(":")
    return int(getattr(importlib.import_module(module), func)(rest) or 0)


# ----- parser -----------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="fgraph", description="ROS 2-style tools for a force_graph domain "
                      "(domain from ROS_DOMAIN_ID).")
    sub = p.add_subparsers(dest="verb", required=True)

    topic = sub.add_parser("topic", help="topics").add_subparsers(dest="sub", required=True)
    t = topic.add_parser("list", help="list topics")
    t.add_argument("-t", "--show-types", action="store_true")
    t.add_argument("--include-hidden-topics", action="store_true")
    t.add_argument("--spin-time", type=float, default=1.0, help="discovery wait [s]")
    t.set_defaults(func=cmd_topic_list)

    t = topic.add_parser("info", help="type and endpoint counts of a topic")
    t.add_argument("topic")
    t.add_argument("-v", "--verbose", action="store_true")
    t.add_argument("--spin-time", type=float, default=2.0)
    t.set_defaults(func=cmd_topic_info)

    t = topic.add_parser("echo", help="print messages as YAML")
    t.add_argument("topic")
    t.add_argument("type", nargs="?")
    t.add_argument("--once", action="store_true")
    t.add_argument("--count", type=int, help="exit after N messages")
    t.add_argument("--field", help="print only this field (dotted path)")
    t.add_argument("--timeout", type=float, help="exit after this many seconds")
    t.add_argument("--spin-time", type=float, default=5.0, help="wait for the topic to appear [s]")
    _add_qos_args(t)
    t.set_defaults(func=cmd_topic_echo)

    t = topic.add_parser("hz", help="print the receive rate")
    t.add_argument("topic")
    t.add_argument("type", nargs="?")
    t.add_argument("-w", "--window", type=int, default=10000)
    t.add_argument("--duration", type=float, help="exit after this many seconds")
    t.add_argument("--spin-time", type=float, default=5.0)
    _add_qos_args(t)
    t.set_defaults(func=cmd_topic_hz)

    t = topic.add_parser(
        "pub", help="publish messages given as YAML",
        description="Publish a message, filled from YAML, once, N times or until Ctrl-C (as `ros2 topic pub`). "
                    "With --once or --times it first waits for one matching subscription (and says so), "
                    "so the messages are not sent into the void.")
    t.add_argument("topic", help="topic to publish on, e.g. /opspace/force_command")
    t.add_argument("type", help="message type, e.g. geometry_msgs/msg/WrenchStamped")
    t.add_argument("values", nargs="?", default="{}",
                   help="field values as a YAML mapping, e.g. \"{wrench: {force: {z: -10.0}}}\"; fields not "
                        "given keep their defaults; 'header: auto' / 'stamp: now' take the current time "
                        "(default: {}, all defaults)")
    t.add_argument("--force", action="store_true",
                   help="publish even when the topic's endpoints use another type")
    t.add_argument("-r", "--rate", type=float, default=1.0, metavar="HZ",
                   help=f"publishing rate [Hz], 0 < HZ <= {MAX_PUB_RATE_HZ:g} (default: 1)")
    t.add_argument("-p", "--print", dest="print_every", type=int, default=1, metavar="N",
                   help="print only every N-th published message (default: 1, all)")
    g = t.add_mutually_exclusive_group()
    g.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    g.add_argument("-t", "--times", type=int, metavar="N", help="publish N messages at --rate, then exit")
    t.add_argument("-w", "--wait-matching-subscriptions", type=int, metavar="N",
                   help="before the first message, wait until N subscriptions match (default: 1 with "
                        "--once/--times, else 0); the wait is announced and bounded by --max-wait-time-secs")
    t.add_argument("--max-wait-time-secs", type=float, default=5.0, metavar="S",
                   help="longest wait for matching subscriptions [s]; then it publishes anyway (default: 5)")
    t.add_argument("--keep-alive", type=float, default=0.0, metavar="S",
                   help="keep the publisher alive this long after the last message [s] (default: 0; "
                        "reliable subscribers' acknowledgements are awaited up to 1 s anyway)")
    t.add_argument("-q", "--quiet", action="store_true", help="print nothing per published message")
    _add_qos_args(t, "publish")
    t.set_defaults(func=cmd_topic_pub)

    node = sub.add_parser("node", help="nodes").add_subparsers(dest="sub", required=True)
    t = node.add_parser("list")
    t.add_argument("--spin-time", type=float, default=1.0)
    t.set_defaults(func=cmd_node_list)
    t = node.add_parser("info", help="publishers, subscribers and services of a node")
    t.add_argument("node")
    t.add_argument("--spin-time", type=float, default=2.0, help="discovery wait [s]")
    t.set_defaults(func=cmd_node_info)

    iface = sub.add_parser("interface", help="message types").add_subparsers(dest="sub", required=True)
    iface.add_parser("list").set_defaults(func=cmd_interface_list)
    t = iface.add_parser("show")
    t.add_argument("type")
    t.set_defaults(func=cmd_interface_show)

    t = sub.add_parser("run", help="run a node of this package (ros2 run force_graph NODE)")
    t.add_argument("node")
    t.set_defaults(func=None)

    try:
        from .bag import cli as bag_cli
    except ImportError:
        bag_cli = None
    if bag_cli is not None:
        bag = sub.add_parser("bag", help="record, play and inspect MCAP bags").add_subparsers(dest="sub",
                                                                                             required=True)
        bag_cli.add_parsers(bag)
    cli_services.add_subparsers(sub)                  # param, service, bridge
    # verbs of the packages above the runtime (entry points force_graph.verbs, e.g. up, impedance-limits)
    # are dispatched in main() before parsing: they import the robot data and the graph
    for verb in sorted(plugins.group(plugins.VERBS)):
        sub.add_parser(verb, add_help=False, help=f"{plugins.summary(plugins.VERBS, verb)} (fgraph {verb} --help)")
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    except BrokenPipeError:                 # `fgraph ... | head`: the reader has what it wanted
        pipes.silence_stdout()
        return 0


def _main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parent.die_with_parent()
    dds_config.ensure_config()
    parser = build_parser()
    if argv[:1] and argv[0] in plugins.group(plugins.VERBS):
        return int(plugins.load(plugins.VERBS, argv[0])(argv[1:]) or 0)
    if argv[:1] == ["run"]:
        if len(argv) < 2 or argv[1].startswith("-"):
            parser.parse_args(argv)  # prints usage / help
            return EXIT_USAGE
        try:
            return cmd_run(argparse.Namespace(node=argv[1]), argv[2:])
        except CliError as exc:
            print(f"fgraph: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
    args = parser.parse_args(_join_negative_values(argv))
    try:
        return int(args.func(args) or 0)
    except (CliError, ValueError) as exc:
        print(f"fgraph: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    raise SystemExit(main())

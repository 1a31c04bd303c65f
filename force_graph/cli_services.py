"""``fgraph param``, ``fgraph service`` and ``fgraph bridge``: the ``ros2 param`` / ``ros2 service`` verbs.

    fgraph param list [NODE] [--filter REGEX]
    fgraph param get NODE NAME
    fgraph param set NODE NAME VALUE            # VALUE as YAML, like ros2: 2.5, true, "[1.0, 2.0]"
    fgraph param describe NODE NAME [NAME ...]
    fgraph param dump NODE [--output-dir DIR]   # YAML in the node: ros__parameters: layout
    fgraph param load NODE FILE
    fgraph service list [-t]
    fgraph service type SERVICE
    fgraph service call SERVICE TYPE ["{yaml}"] [-r HZ] [--timeout S]
    fgraph bridge [--ros-args -p port:=8765]    # Foxglove WebSocket server (force_graph.bridge)

Same output shapes as ``ros2``.  A user error (unknown node or service, bad YAML, timeout)
prints one line on stderr and exits with status 2 (``fgraph`` main turns the ``ValueError``
subclass raised here into that line).  Hooked into ``fgraph`` by
``cli_services.add_subparsers(sub)`` in ``force_graph.cli.build_parser``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

import yaml

from . import dds_config, msgs, names

EXIT_USAGE = 2


class CliError(ValueError):
    """A user error: one line on stderr, exit status 2."""


def _node(kind: str):
    from .node import Node
    dds_config.ensure_config()
    return Node(f"fgraph_{kind}_{os.getpid()}", install_signal_handlers=True, parameter_services=False)


def _fq(node_name: str) -> str:
    try:
        return names.resolve(node_name if node_name.startswith("/") else "/" + node_name)
    except names.NameError_ as exc:
        raise CliError(str(exc)) from None


def _param_client(cli_node, target: str, timeout: float):
    from .param_services import ParameterClient
    return ParameterClient(cli_node, _fq(target), timeout=timeout)


def _call(fn, target: str):
    from .graph import GraphObserver
    from .services import ServiceTimeout
    try:
        return fn()
    except ServiceTimeout as exc:
        with GraphObserver() as obs:             # a mistyped node name: say which ones are there
            obs.wait_for(lambda o: _fq(target) in o.nodes(), 1.0)       # discovery: a few 100 ms
            nodes = obs.nodes()
        hint = "" if _fq(target) in nodes else f"; no node '{_fq(target)}' on the graph" + (
            names.did_you_mean(_fq(target), nodes) or f" (nodes: {', '.join(sorted(nodes)) or 'none'})")
        raise CliError(f"node '{target}' did not answer: {exc}{hint}") from None


def _yaml_value(text: str):
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CliError(f"value is not valid YAML: {str(exc).splitlines()[0]}") from None


# ----- output shapes of ros2 param -------------------------------------------------------------------

def value_line(value) -> str:
    """``ros2 param get``'s line for a value."""
    from . import param_services as ps
    if value is None:
        return "Parameter not set."
    t = ps.type_of_value(value)
    label = {ps.BOOL: "Boolean value is", ps.INTEGER: "Integer value is", ps.DOUBLE: "Double value is",
             ps.STRING: "String value is", ps.BYTE_ARRAY: "Byte values are", ps.BOOL_ARRAY: "Boolean values are",
             ps.INTEGER_ARRAY: "Integer values are", ps.DOUBLE_ARRAY: "Double values are",
             ps.STRING_ARRAY: "String values are"}[t]
    if t == ps.INTEGER_ARRAY:
        value = f"array('q', {list(value)})"
    elif t == ps.DOUBLE_ARRAY:
        value = f"array('d', {[float(v) for v in value]})"
    return f"{label}: {value}"


def describe_text(d) -> str:
    from . import param_services as ps
    lines = [f"Parameter name: {d.name}", f"  Type: {ps.TYPE_NAMES.get(d.type, d.type)}"]
    if d.description:
        lines.append(f"  Description: {d.description}")
    lines.append("  Constraints:")
    if d.read_only:
        lines.append("    Read only: true")
    for r in d.floating_point_range or d.integer_range:
        lines += [f"    Min value: {r.from_value}", f"    Max value: {r.to_value}"]
        if r.step:
            lines.append(f"    Step: {r.step}")
    if d.additional_constraints:
        lines.append(f"    {d.additional_constraints}")
    return "\n".join(lines)


# ----- param ------------------------------------------------------------------------------------------

def cmd_param_list(args) -> int:
    node = _node("param")
    try:
        if args.node_name:
            targets = [_fq(args.node_name)]
        else:
            from .graph import GraphObserver
            with GraphObserver() as obs:
                obs.wait_for(lambda o: bool(o.nodes()), min(args.timeout, 2.0))
                targets = [n for n in obs.nodes() if not n.rsplit("/", 1)[-1].startswith("fgraph_")]
        pattern = re.compile(args.filter) if args.filter else None
        for target in targets:
            pc = _param_client(node, target, args.timeout)
            try:
                found = pc.list()
            except Exception as exc:  # noqa: BLE001  one dead node must not hide the others
                if args.node_name:
                    raise CliError(f"node '{target}' did not answer: {exc}") from None
                print(f"{target}: (no answer: {exc})", file=sys.stderr)
                continue
            if not args.node_name:
                print(f"{target}:")
            for name in found:
                if pattern is None or pattern.search(name):
                    print(f"  {name}")
    finally:
        node.destroy()
    return 0


def cmd_param_get(args) -> int:
    node = _node("param")
    try:
        pc = _param_client(node, args.node_name, args.timeout)
        value, = _call(lambda: pc.get([args.parameter_name]), args.node_name)
        print(value_line(value))
    finally:
        node.destroy()
    return 0 if value is not None else 1


def cmd_param_set(args) -> int:
    value = _yaml_value(args.value)
    node = _node("param")
    try:
        pc = _param_client(node, args.node_name, args.timeout)
        (ok, reason), = _call(lambda: pc.set({args.parameter_name: value}), args.node_name)
    finally:
        node.destroy()
    print("Set parameter successful" if ok else f"Set parameter failed: {reason}")
    return 0 if ok else 1


def cmd_param_describe(args) -> int:
    node = _node("param")
    try:
        pc = _param_client(node, args.node_name, args.timeout)
        descs = _call(lambda: pc.describe(args.parameter_names), args.node_name)
    finally:
        node.destroy()
    if not descs:
        raise CliError(f"node '{args.node_name}' declares none of: {', '.join(args.parameter_names)}")
    print("\n".join(describe_text(d) for d in descs))
    return 0


def dump_params(pc, target: str) -> dict:
    """``{"/node": {"ros__parameters": {...}}}`` of a node's current parameters (dotted names nested)."""
    names_ = _call(pc.list, target)
    values = _call(lambda: pc.get(names_), target) if names_ else []
    params: dict = {}
    for name, value in zip(names_, values):
        d = params
        parts = name.split(".")
        for part in parts[:-1]:
            d = d.setdefault(part, {})
        d[parts[-1]] = value
    return {target: {"ros__parameters": params}}


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def cmd_param_dump(args) -> int:
    node = _node("param")
    target = _fq(args.node_name)
    try:
        pc = _param_client(node, target, args.timeout)
        text = yaml.safe_dump(dump_params(pc, target), sort_keys=False, default_flow_style=None)
    finally:
        node.destroy()
    if args.output_dir:
        out = Path(args.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / (target.strip("/").replace("/", "__") + ".yaml")
        path.write_text(text)
        print(f"Saving to:  {path}")
    else:
        sys.stdout.write(text)
    return 0


def cmd_param_load(args) -> int:
    path = Path(args.parameter_file)
    if not path.is_file():
        raise CliError(f"parameter file not found: {path}")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise CliError(f"{path} is not valid YAML: {str(exc).splitlines()[0]}") from None
    target = _fq(args.node_name)
    if not isinstance(doc, dict):
        raise CliError(f"{path}: expected 'node_name: ros__parameters: ...' mappings")
    section = None
    for key in (target, target.lstrip("/"), "/**", "**"):
        if isinstance(doc.get(key), dict) and "ros__parameters" in doc[key]:
            section = doc[key]["ros__parameters"] or {}
            break
    if section is None:
        raise CliError(f"{path} has no 'ros__parameters' section for {target}")
    values = _flatten(section)
    node = _node("param")
    failed = 0
    try:
        pc = _param_client(node, target, args.timeout)
        descs = {d.name: d for d in _call(lambda: pc.describe(list(values)), target)}
        current = dict(zip(values, _call(lambda: pc.get(list(values)), target)))
        to_set = {}
        for name, value in values.items():
            d = descs.get(name)
            if d is not None and d.read_only and current.get(name) == value:
                print(f"Parameter {name} is read-only and unchanged: skipped")
                continue
            to_set[name] = value
        results = _call(lambda: pc.set(to_set), target) if to_set else []
        for name, (ok, reason) in zip(to_set, results):
            print(f"Set parameter {name} successful" if ok else f"Set parameter {name} failed: {reason}")
            failed += not ok
    finally:
        node.destroy()
    return 1 if failed else 0


# ----- service ---------------------------------------------------------------------------------------

def services_in_graph(obs) -> dict[str, set[str]]:
    """Service name -> service types, from the rq/rr endpoints DDS discovery shows."""
    from .services import service_of_topic, srv_type_of_dds
    out: dict[str, set[str]] = {}
    for ep in obs.publishers() + obs.subscribers():
        hit = service_of_topic(ep.topic)
        if hit is None:
            continue
        dds_type = msgs.dds_type_name(ep.type) if "/" in ep.type else ep.type
        typ = srv_type_of_dds(dds_type)
        out.setdefault(hit[0], set()).update([typ] if typ else [])
    return out


def cmd_service_list(args) -> int:
    from .graph import GraphObserver
    with GraphObserver() as obs:
        obs.wait_for(lambda o: bool(services_in_graph(o)), args.timeout)
        found = services_in_graph(obs)
    for name in sorted(found):
        print(f"{name} [{', '.join(sorted(found[name]))}]" if args.show_types else name)
    return 0


def cmd_service_type(args) -> int:
    from .graph import GraphObserver
    service = _fq(args.service_name)
    with GraphObserver() as obs:
        if not obs.wait_for(lambda o: service in services_in_graph(o), args.timeout):
            raise CliError(f"service '{service}' not found")
        types = services_in_graph(obs)[service]
    for t in sorted(types):
        print(t)
    return 0


def _py_repr(msg) -> str:
    pkg, sub, _ = msgs.ros_type_of(msg).split("/")
    return f"{pkg}.{sub}.{msg!r}"


def cmd_service_call(args) -> int:
    from .convert import MessageValueError, from_dict
    from .services import ServiceTimeout
    service = _fq(args.service_name)
    try:
        req_cls, _ = msgs.get_srv(args.service_type)
    except msgs.UnknownTypeError as exc:
        raise CliError(str(exc)) from None
    data = _yaml_value(args.values) if args.values else {}
    if data is not None and not isinstance(data, dict):
        raise CliError(f"values must be a YAML mapping like \"{{field: value}}\", got {args.values!r}")
    try:
        request = from_dict(req_cls, data)
    except MessageValueError as exc:
        raise CliError(str(exc)) from None
    if args.rate is not None and not args.rate > 0:
        raise CliError(f"rate must be > 0 Hz, got {args.rate}")
    node = _node("service")
    try:
        cli = node.create_client(args.service_type, service)
        if not cli.wait_for_service(args.timeout):
            raise CliError(f"service '{service}' ({msgs.normalize_srv_name(args.service_type)}) not available "
                           f"after {args.timeout:.1f} s")
        while True:
            print(f"requester: making request: {_py_repr(request)}\n")
            try:
                response = cli.call(request, timeout=args.timeout)
            except ServiceTimeout as exc:
                raise CliError(str(exc)) from None
            print(f"response:\n{_py_repr(response)}\n", flush=True)
            if args.rate is None:
                break
            time.sleep(1.0 / args.rate)  # the call rate the user asked for (-r), not a race workaround
    finally:
        node.destroy()
    return 0


# ----- parser -----------------------------------------------------------------------------------------

def add_subparsers(sub) -> None:
    """Add ``param`` and ``service`` to ``fgraph``'s verb subparsers."""
    param = sub.add_parser("param", help="node parameters").add_subparsers(dest="sub", required=True)

    def p(name, func, help_):
        t = param.add_parser(name, help=help_)
        t.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the node [s]")
        t.set_defaults(func=func)
        return t
    t = p("list", cmd_param_list, "list a node's (or every node's) parameters")
    t.add_argument("node_name", nargs="?")
    t.add_argument("--filter", help="regular expression the names must match")
    t = p("get", cmd_param_get, "print a parameter's value")
    t.add_argument("node_name")
    t.add_argument("parameter_name")
    t = p("set", cmd_param_set, "set a parameter (value as YAML)")
    t.add_argument("node_name")
    t.add_argument("parameter_name")
    t.add_argument("value")
    t = p("describe", cmd_param_describe, "type, unit, range, read-only flag")
    t.add_argument("node_name")
    t.add_argument("parameter_names", nargs="+")
    t = p("dump", cmd_param_dump, "print (or save) a node's parameters as a params file")
    t.add_argument("node_name")
    t.add_argument("--output-dir")
    t = p("load", cmd_param_load, "set a node's parameters from a params file")
    t.add_argument("node_name")
    t.add_argument("parameter_file")

    service = sub.add_parser("service", help="services").add_subparsers(dest="sub", required=True)
    t = service.add_parser("list", help="list services")
    t.add_argument("-t", "--show-types", action="store_true")
    t.add_argument("--timeout", type=float, default=1.0, help="discovery wait [s]")
    t.set_defaults(func=cmd_service_list)
    t = service.add_parser("type", help="a service's type")
    t.add_argument("service_name")
    t.add_argument("--timeout", type=float, default=2.0, help="discovery wait [s]")
    t.set_defaults(func=cmd_service_type)
    t = service.add_parser("call", help="call a service (request as YAML)")
    t.add_argument("service_name")
    t.add_argument("service_type")
    t.add_argument("values", nargs="?", default="")
    t.add_argument("-r", "--rate", type=float, help="repeat the call at this rate [Hz]")
    t.add_argument("--timeout", type=float, default=5.0, help="wait for the service and its reply [s]")
    t.set_defaults(func=cmd_service_call)

    # prefix_chars="+": everything after "bridge" (--ros-args ..., --help) goes to the node unparsed
    t = sub.add_parser("bridge", help="Foxglove WebSocket server for the live graph (ws://localhost:8765)",
                       prefix_chars="+", add_help=False)
    t.add_argument("ros_args", nargs="*", help="--ros-args -p port:=8765 ...")
    t.set_defaults(func=cmd_bridge)


def cmd_bridge(args) -> int:
    from .bridge import main as bridge_main
    return bridge_main(list(args.ros_args))


def main(argv: list[str] | None = None) -> int:
    """Standalone entry (``python -m force_graph.cli_services param ...``) until ``fgraph`` hooks it in."""
    parser = argparse.ArgumentParser(prog="fgraph")
    add_subparsers(parser.add_subparsers(dest="verb", required=True))
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        print(f"fgraph: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    raise SystemExit(main())

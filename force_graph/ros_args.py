"""Command-line arguments with ROS 2's own syntax.

``NODE [user args] --ros-args -r from:=to -p name:=value --params-file f.yaml
[--log-level LEVEL] [--] [more user args]``. Parameter values are parsed as YAML
like rcl does; params files use the layout ``node_name: {ros__parameters: {...}}``
(also ``/**`` and fully qualified ``/ns/node`` keys).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml


class RosArgsError(ValueError):
    """Malformed --ros-args."""


@dataclass
class RosArgs:
    remaps: list[tuple[str, str, str | None]] = field(default_factory=list)  # (from, to, node or None)
    params: dict[str, object] = field(default_factory=dict)                 # from -p
    node_params: dict[str, dict[str, object]] = field(default_factory=dict)  # from -p node:name:=value
    params_files: list[Path] = field(default_factory=list)
    log_level: str | None = None
    user_args: list[str] = field(default_factory=list)

    def node_name_override(self, node: str) -> str | None:
        return self._special("__node", node) or self._special("__name", node)

    def namespace_override(self, node: str) -> str | None:
        return self._special("__ns", node)

    def _special(self, key: str, node: str) -> str | None:
        for src, dst, only in self.remaps:
            if src == key and (only is None or only == node):
                return dst
        return None

    def topic_remaps(self, node: str) -> list[tuple[str, str]]:
        return [(s, d) for s, d, only in self.remaps
                if not s.startswith("__") and (only is None or only == node)]


def parse_value(text: str):
    """A parameter value from its command-line text, with YAML typing as rcl does."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RosArgsError(f"cannot parse parameter value '{text}': {exc}") from None
    if value is None and not text.strip():
        return ""
    return value


def _split_assign(text: str, flag: str) -> tuple[str | None, str, str]:
    if ":=" not in text:
        raise RosArgsError(f"{flag} expects 'name:=value', got '{text}'")
    left, right = text.split(":=", 1)
    node = None
    if ":" in left:
        node, left = left.split(":", 1)
    if not left:
        raise RosArgsError(f"{flag} '{text}': empty name")
    return node, left, right


def parse(argv: list[str]) -> RosArgs:
    """Split argv into ROS arguments and user arguments."""
    out = RosArgs()
    i, inside = 0, False
    while i < len(argv):
        arg = argv[i]
        if arg == "--ros-args":
            inside = True
        elif inside and arg == "--":
            inside = False
        elif inside and arg in ("-r", "--remap", "-p", "--param", "--params-file", "--log-level"):
            if i + 1 >= len(argv):
                raise RosArgsError(f"{arg} needs a value")
            value = argv[i + 1]
            i += 1
            if arg in ("-r", "--remap"):
                node, src, dst = _split_assign(value, arg)
                out.remaps.append((src, dst, node))
            elif arg in ("-p", "--param"):
                node, name, text = _split_assign(value, arg)
                target = out.params if node is None else out.node_params.setdefault(node, {})
                target[name] = parse_value(text)
            elif arg == "--params-file":
                path = Path(value)
                if not path.is_file():
                    raise RosArgsError(f"--params-file '{value}': no such file")
                out.params_files.append(path)
            else:
                out.log_level = value.split(":")[-1].upper()
        elif inside and arg.startswith("-"):
            raise RosArgsError(f"unknown ROS argument '{arg}'")
        elif inside:
            raise RosArgsError(f"unexpected ROS argument '{arg}'")
        else:
            out.user_args.append(arg)
        i += 1
    return out


def _flatten(prefix: str, value, into: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, into)
    else:
        into[prefix] = value


def load_params_file(path: Path, node_name: str, namespace: str = "/") -> dict[str, object]:
    """Parameters for one node from a ROS 2 params file (``/**`` first, then exact matches)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise RosArgsError(f"params file '{path}' is not valid YAML: {exc}") from None
    except OSError as exc:
        raise RosArgsError(f"params file '{path}': {exc.strerror}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise RosArgsError(f"params file '{path}': top level must map node names to 'ros__parameters'")
    fq = (namespace.rstrip("/") + "/" + node_name)
    keys = ["/**", "**", node_name, fq, fq.lstrip("/")]
    result: dict[str, object] = {}
    for key in keys:
        entry = data.get(key)
        if entry is None:
            continue
        if not isinstance(entry, dict) or "ros__parameters" not in entry:
            raise RosArgsError(f"params file '{path}': entry '{key}' lacks 'ros__parameters'")
        params = entry["ros__parameters"] or {}
        if not isinstance(params, dict):
            raise RosArgsError(f"params file '{path}': '{key}.ros__parameters' must be a mapping")
        _flatten("", params, result)
    for key, entry in data.items():
        if not isinstance(entry, dict) or "ros__parameters" not in entry:
            raise RosArgsError(f"params file '{path}': entry '{key}' lacks 'ros__parameters'")
    return result

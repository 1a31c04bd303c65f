"""Command-line arguments with ROS 2's own syntax.

``NODE [user args] --ros-args -r from:=to -p name:=value --params-file f.yaml
[--log-level LEVEL] [--] [more user args]``. Parameter values are parsed as YAML
with rcl's typing of plain scalars (:func:`rcl_scalar`), not PyYAML's YAML 1.1 one;
params files use the layout ``node_name: {ros__parameters: {...}}`` (also ``/**``
and fully qualified ``/ns/node`` keys).
"""

from __future__ import annotations

import math
import re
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


# ----- rcl's typing of plain YAML scalars (rcl_yaml_param_parser get_value) -----------------------
# Facts from rcl: an unquoted scalar is a bool if it is one of the words below, else an int64 if
# C strtol(text, base 0) reads all of it in range (so 0x1F is hex and 017 octal), else a double
# if strtod reads all of it in range (1e308, 1e6, inf, nan, .inf, 0x1p3), else a string. Quoted
# scalars are strings. PyYAML's YAML 1.1 resolver instead reads 1e6 and 1e308 as strings.
_TRUE = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_YAML_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan}
for _sign, _mult in (("", 1.0), ("+", 1.0), ("-", -1.0)):
    for _word in (".inf", ".Inf", ".INF"):
        _YAML_SPECIAL[_sign + _word] = _mult * math.inf
_INT = re.compile(r"[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)\Z")
_DEC_FLOAT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?\Z")
_WORD_FLOAT = re.compile(r"[+-]?(inf|infinity|nan)\Z", re.IGNORECASE)
_HEX_FLOAT = re.compile(r"[+-]?0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)([pP][+-]?[0-9]+)?\Z")
_INT64 = (-(2**63), 2**63 - 1)


def rcl_scalar(text: str):
    """Value of an unquoted YAML scalar as rcl types it: bool, int (int64), float or str."""
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INT.match(text):
        sign = -1 if text[0] == "-" else 1
        digits = text.lstrip("+-")
        base = 16 if digits[:2] in ("0x", "0X") else 8 if len(digits) > 1 and digits[0] == "0" else 10
        value = sign * int(digits, base)
        if _INT64[0] <= value <= _INT64[1]:
            return value
        # out of int64 range: strtol fails (ERANGE) and strtod takes it as a double
    if text in _YAML_SPECIAL:
        return _YAML_SPECIAL[text]
    if _WORD_FLOAT.match(text):
        return float(text)
    if _DEC_FLOAT.match(text) or _HEX_FLOAT.match(text):
        value = float.fromhex(text) if _HEX_FLOAT.match(text) else float(text)
        mantissa_nonzero = any(c in "123456789abcdefABCDEF" for c in re.split(r"[eEpP]", text.lstrip("+-"))[0]
                               .removeprefix("0x").removeprefix("0X"))
        if math.isinf(value) or (value == 0.0 and mantissa_nonzero):
            return text  # strtod range error (1e400, 1e-400): rcl keeps the string
        return value
    return text


class RosYamlLoader(yaml.SafeLoader):
    """PyYAML safe loader whose plain scalars are typed as rcl types them (:func:`rcl_scalar`);
    mapping keys stay strings (parameter and node names: ``y: 0.5`` is the parameter ``y``)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
        mapping = {}
        for key_node, value_node in node.value:
            key = (self.construct_scalar(key_node) if isinstance(key_node, yaml.ScalarNode)
                   else self.construct_object(key_node, deep=deep))
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError("while constructing a mapping", node.start_mark,
                                                        f"unhashable key {key!r}", key_node.start_mark) from None
            mapping[key] = self.construct_object(value_node, deep=deep)
        return mapping


RosYamlLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag == "tag:yaml.org,2002:null"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


def _construct_str(loader: RosYamlLoader, node: yaml.ScalarNode):
    text = loader.construct_scalar(node)
    return rcl_scalar(text) if node.style is None else text


RosYamlLoader.add_constructor("tag:yaml.org,2002:str", _construct_str)


def yaml_load(text: str):
    """Parse YAML text with rcl's scalar typing (params files, ``-p`` values, ``topic pub`` values)."""
    return yaml.load(text, Loader=RosYamlLoader)  # noqa: S506 - a SafeLoader subclass


def yaml_error_line(exc: yaml.YAMLError) -> str:
    """One line for a YAML syntax error: the problem and where (line, column, 1-based)."""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"{problem}{where}"


def parse_value(text: str):
    """A parameter value from its command-line text, with YAML typing as rcl does."""
    try:
        value = yaml_load(text)
    except yaml.YAMLError as exc:
        raise RosArgsError(f"cannot parse parameter value '{text}': {yaml_error_line(exc)}") from None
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


def _keys_for(node_name: str, namespace: str) -> list[str]:
    fq = (namespace.rstrip("/") + "/" + node_name)
    return ["/**", "**", node_name, fq, fq.lstrip("/")]


def unmatched_params_file(path: Path, node_name: str, namespace: str = "/") -> str | None:
    """Why a (valid) params file gives node ``namespace/node_name`` nothing: none of its entries
    names the node (a typo such as ``opspace_control:``), with the close names; else None."""
    import difflib
    data = yaml_load(Path(path).read_text()) or {}
    keys = _keys_for(node_name, namespace)
    if not data or any(k in data for k in keys):
        return None
    typos = [str(k) for k in data if difflib.SequenceMatcher(None, str(k).strip("/"), node_name).ratio() >= 0.6]
    return (f"params file '{path}' has no entry for node '{keys[3]}' (entries: {', '.join(map(str, data))}"
            + "".join(f"; '{k}' looks like a typo of '{node_name}'" for k in typos)
            + "): none of its parameters apply here")


def load_params_file(path: Path, node_name: str, namespace: str = "/") -> dict[str, object]:
    """Parameters for one node from a ROS 2 params file (``/**`` first, then exact matches)."""
    try:
        data = yaml_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise RosArgsError(f"params file '{path}' is not valid YAML: {yaml_error_line(exc)}") from None
    except UnicodeDecodeError:
        raise RosArgsError(f"params file '{path}' is not text (not UTF-8), not a YAML params file") from None
    except OSError as exc:
        raise RosArgsError(f"params file '{path}': {exc.strerror}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise RosArgsError(f"params file '{path}': top level must map node names to 'ros__parameters'")
    keys = _keys_for(node_name, namespace)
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

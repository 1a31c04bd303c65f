"""Declared parameters: type, default, unit, range; refused at start when wrong.

Every node declares its parameters once, in a YAML file beside its node module
(``<package>/parameters.yaml``) that :func:`load_schema` reads into a :class:`ParameterSchema`
-- one :class:`ParameterDecl` each (name, default, unit, range or choices, description,
``dynamic``: may change at run time) plus named cross-checks given in Python -- and calls
``node.declare_parameters(SCHEMA)``.  ``--help``, ``docs/parameters.md`` and the parameter
descriptors are generated from it.  Overrides come from ``-p`` and ``--params-file``; a value
of the wrong type or out of range raises ``ParameterError`` naming the parameter, and an
override that no declaration claims is reported as unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable, Sequence

import yaml


class ParameterError(ValueError):
    """A parameter value that cannot be accepted."""


_TYPES = {bool: "bool", int: "int", float: "float", str: "str", list: "list"}


@dataclass
class ParameterDecl:
    name: str
    default: Any
    unit: str = ""
    description: str = ""
    range: tuple[float, float] | None = None
    choices: Sequence[Any] | None = None
    type: type | None = None
    length: int | None = None  # required list length, if any
    dynamic: bool = False      # may be set while the node runs (else read-only after start)
    items: type | None = None  # a list's element type (int: an integer array, even when empty)

    def __post_init__(self):
        if self.type is None:
            self.type = type(self.default)
        if self.type not in _TYPES:
            raise TypeError(f"parameter '{self.name}': unsupported type {self.type}")
        self.default = self.check(self.default)

    def check(self, value: Any) -> Any:
        """Validated (and int->float widened) value, or ParameterError."""
        name = self.name
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if self.type is list and isinstance(value, tuple):
            value = list(value)
        if not isinstance(value, self.type) or (self.type is int and isinstance(value, bool)):
            raise ParameterError(f"parameter '{name}': expected {_TYPES[self.type]}, got "
                                 f"{type(value).__name__} {value!r}")
        if self.type is float and not math.isfinite(value):
            raise ParameterError(f"parameter '{name}': {value} is not finite")
        if self.type is list:
            if self.items is float:
                value = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
            for item in value:
                if self.items is not None and (not isinstance(item, self.items) or
                                               (self.items is int and isinstance(item, bool))):
                    raise ParameterError(f"parameter '{name}': element {item!r} is not {_TYPES[self.items]}")
                if isinstance(item, float) and not math.isfinite(item):
                    raise ParameterError(f"parameter '{name}': element {item} is not finite")
            if self.length is not None and len(value) != self.length:
                raise ParameterError(f"parameter '{name}': expected {self.length} elements, got {len(value)}")
        if self.range is not None:
            lo, hi = self.range
            items = value if self.type is list else [value]
            for item in items:
                if not isinstance(item, (int, float)) or not lo <= item <= hi:
                    raise ParameterError(f"parameter '{name}': {item!r} outside [{lo}, {hi}]"
                                         + (f" {self.unit}" if self.unit else ""))
        if self.choices is not None and value not in self.choices:
            raise ParameterError(f"parameter '{name}': {value!r} not one of {list(self.choices)}")
        return value


@dataclass
class Parameters:
    """The parameters of one node: declarations plus the overrides given at start."""

    overrides: dict[str, Any] = field(default_factory=dict)
    decls: dict[str, ParameterDecl] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)

    def declare(self, name: str, default: Any, **kw) -> Any:
        if name in self.decls:
            raise ParameterError(f"parameter '{name}' declared twice")
        decl = ParameterDecl(name, default, **kw)
        self.decls[name] = decl
        value = decl.check(self.overrides[name]) if name in self.overrides else decl.default
        self.values[name] = value
        return value

    def get(self, name: str) -> Any:
        try:
            return self.values[name]
        except KeyError:
            raise ParameterError(f"parameter '{name}' is not declared") from None

    def set(self, name: str, value: Any) -> Any:
        decl = self.decls.get(name)
        if decl is None:
            raise ParameterError(f"parameter '{name}' is not declared")
        self.values[name] = decl.check(value)
        return self.values[name]

    def undeclared_overrides(self, builtin: Sequence[str] = ()) -> list[str]:
        return sorted(k for k in self.overrides if k not in self.decls and k not in builtin)

    def table(self) -> str:
        """Markdown table of the declarations (for docs)."""
        rows = ["| parameter | type | default | unit | range | run time | description |",
                "|---|---|---|---|---|---|---|"]
        for d in self.decls.values():
            rng = f"[{d.range[0]}, {d.range[1]}]" if d.range else (
                ", ".join(map(str, d.choices)) if d.choices else "")
            rows.append(f"| `{d.name}` | {_TYPES[d.type]} | `{d.default!r}` | {d.unit} | {rng} | "
                        f"{'yes' if d.dynamic else 'no'} | {d.description} |")
        return "\n".join(rows)


@dataclass(frozen=True)
class Check:
    """A named cross-parameter check: ``test(values)`` returns an error text or None."""

    name: str
    test: Callable[[SimpleNamespace], str | None]


class ParameterSchema:
    """One node's parameter declarations plus named cross-checks, declared once at module level."""

    def __init__(self, *decls: ParameterDecl, checks: Sequence[Check] = ()):
        names = [d.name for d in decls]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ParameterError(f"parameter(s) declared twice: {', '.join(dup)}")
        self.decls = tuple(decls)
        self.checks = tuple(checks)

    def declare(self, params: Parameters) -> SimpleNamespace:
        """Declare every parameter on ``params``; run the checks.  Returns the values with
        attribute access (``contact.height`` -> ``contact_height``)."""
        values = {}
        for d in self.decls:
            value = d.check(params.overrides[d.name]) if d.name in params.overrides else d.default
            if d.name in params.decls:
                raise ParameterError(f"parameter '{d.name}' declared twice")
            params.decls[d.name] = d
            params.values[d.name] = value
            values[d.name.replace(".", "_")] = value
        ns = SimpleNamespace(**values)
        for c in self.checks:
            err = c.test(ns)
            if err:
                raise ParameterError(f"parameters ({c.name}): {err}")
        return ns


_YAML_TYPES = {"bool": bool, "int": int, "float": float, "str": str, "list": list}


def _coerce(value: Any, typ: type) -> Any:
    """YAML 1.1 reads ``1e4`` as a string: take numbers as the declared type says (as ROS 2 does)."""
    if typ is float and isinstance(value, str):
        return float(value)
    if typ is list and isinstance(value, list):
        return [float(v) if isinstance(v, str) and _looks_numeric(v) else v for v in value]
    return value


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def load_schema(path, checks: Sequence[Check] = ()) -> ParameterSchema:
    """A node's :class:`ParameterSchema` from its YAML file (``<package>/parameters.yaml``)::

        rate: {type: float, default: 500.0, unit: Hz, range: [10.0, 10000.0], dynamic: false,
               description: control rate}

    Keys: type (bool|int|float|str|list), default, unit, range [lo, hi], choices, length,
    items (a list's element type), dynamic (may change at run time), description.  Cross-checks
    stay in Python (``checks``).
    """
    data = yaml.safe_load(Path(path).read_text())
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a mapping of parameter name -> declaration")
    decls = []
    for name, spec in data.items():
        if not isinstance(spec, dict) or "type" not in spec or "default" not in spec:
            raise ParameterError(f"{path}: parameter '{name}' needs at least type and default")
        unknown = set(spec) - {"type", "default", "unit", "range", "choices", "length", "dynamic", "description",
                               "items"}
        if unknown:
            raise ParameterError(f"{path}: parameter '{name}': unknown key(s) {sorted(unknown)}")
        typ = _YAML_TYPES.get(spec["type"])
        if typ is None:
            raise ParameterError(f"{path}: parameter '{name}': type {spec['type']!r} not one of {list(_YAML_TYPES)}")
        rng = spec.get("range")
        decls.append(ParameterDecl(
            str(name), _coerce(spec["default"], typ), unit=str(spec.get("unit", "")),
            description=str(spec.get("description", "")),
            range=None if rng is None else (float(rng[0]), float(rng[1])),
            choices=spec.get("choices"), type=typ, length=spec.get("length"),
            dynamic=bool(spec.get("dynamic", False)), items=_YAML_TYPES.get(spec.get("items", ""))))
    return ParameterSchema(*decls, checks=checks)

"""Key paths into a result JSON, as the claims files write them and docs/reproduction.md shows them.

A path is a key followed by steps, each step ``.key`` or ``[...]``:

    ``.key``        a key of an object (any characters but ``.``, ``[``, ``]``): ``check.l(2 tau_o)``
    ``["key"]``     a key of an object, quoted (it may hold ``.``, ``[`` or ``]``): ``tracking["impedance s.s."]``
    ``[n]``         item ``n`` of a list (negative from the end): ``d_max[0]``
    ``[*]``         every item of a list: ``rows[*].rel_residual``
    ``[f=v,...]``   every item of a list of objects whose fields match all of the conditions ``f=v``
                    (``v`` may be ``"quoted"``; a number, ``true``, ``false``, ``null`` compare as JSON
                    values) or ``f<v`` / ``f>v`` (numbers): ``rows[case=free,label=b1].ours``

``[*]`` and ``[f=v]`` may select several values; :func:`resolve` returns them all (the claim's
``agg`` reduces them).  Every failure is a :class:`PathError` naming the path.
"""
from __future__ import annotations

import math
import re

_TOKEN = re.compile(r"\[([^\]]*)\]|\.?([^.\[\]]+)")
_COND = re.compile(r'\s*([^=<>!,\s]+)\s*([=<>])\s*("([^"]*)"|[^,]*)\s*(?:,|$)')


class PathError(KeyError):
    """A key path that is malformed or does not resolve in its JSON."""

    def __str__(self) -> str:  # KeyError quotes its argument; a plain one-line message reads better
        return str(self.args[0])


def parse(path: str) -> list:
    """The steps of ``path``: a key (str), an index (int), ``("*",)`` or ``("where", conditions)``."""
    if not isinstance(path, str) or not path:
        raise PathError(f"bad key path {path!r}: not a non-empty string")
    steps, pos = [], 0
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if not m or m.end() == pos:
            raise PathError(f"bad key path {path!r} at {path[pos:]!r}")
        pos = m.end()
        if m.group(2) is not None:
            steps.append(m.group(2))
            continue
        inner = m.group(1).strip()
        if inner == "*":
            steps.append(("*",))
        elif len(inner) >= 2 and inner[0] == inner[-1] == '"':
            steps.append(inner[1:-1])
        elif re.fullmatch(r"-?\d+", inner):
            steps.append(int(inner))
        else:
            conds, cpos = [], 0
            while cpos < len(inner):
                c = _COND.match(inner, cpos)
                if not c or c.end() == cpos:
                    raise PathError(f"bad selector [{inner}] in {path!r}")
                wanted = c.group(4) if c.group(4) is not None else c.group(3).strip()
                if c.group(2) != "=" and not _is_number(wanted):
                    raise PathError(f"bad selector [{inner}] in {path!r}: {c.group(2)} needs a number")
                conds.append((c.group(1), c.group(2), wanted))
                cpos = c.end()
            steps.append(("where", tuple(conds)))
    return steps


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _matches(value, op: str, wanted: str) -> bool:
    if op in "<>":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        return value < float(wanted) if op == "<" else value > float(wanted)
    if isinstance(value, bool) or value is None:
        return {True: "true", False: "false", None: "null"}[value] == wanted.lower()
    if isinstance(value, (int, float)):
        return _is_number(wanted) and math.isclose(float(value), float(wanted), rel_tol=1e-12, abs_tol=1e-12)
    return str(value) == wanted


def resolve(data, path: str) -> list:
    """All values ``path`` selects in ``data`` (a list: ``[*]`` and ``[f=v]`` fan out)."""
    nodes = [data]
    for step in parse(path):
        nxt = []
        for node in nodes:
            if isinstance(step, str):
                if not isinstance(node, dict) or step not in node:
                    raise PathError(f"no key {step!r} (path {path!r})")
                nxt.append(node[step])
            elif isinstance(step, int):
                if not isinstance(node, list) or not -len(node) <= step < len(node):
                    raise PathError(f"no index [{step}] (path {path!r})")
                nxt.append(node[step])
            elif not isinstance(node, list):
                raise PathError(f"selector on a non-list (path {path!r})")
            elif step[0] == "*":
                nxt.extend(node)
            else:
                nxt.extend(item for item in node if isinstance(item, dict)
                           and all(k in item and _matches(item[k], op, v) for k, op, v in step[1]))
        nodes = nxt
        if not nodes:
            raise PathError(f"selector matched nothing (path {path!r})")
    return nodes

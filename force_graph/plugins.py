"""What stands above the runtime, found by entry-point group and never imported by name.

The groups are declared in setup.py:
``force_graph.nodes`` (node executables), ``force_graph.verbs`` (``fgraph`` verbs such as ``up``) and
``force_graph.bringup`` (the whole-graph bring-up of the test plugin). Another package can add to them.
"""
from __future__ import annotations

import ast
import functools
import importlib
import importlib.util
import re
from importlib.metadata import entry_points

NODES, VERBS, BRINGUP = "force_graph.nodes", "force_graph.verbs", "force_graph.bringup"


@functools.cache
def group(name: str) -> dict[str, str]:
    """``entry-point name -> "module:attr"`` of one group (empty when the package is not installed)."""
    return {ep.name: ep.value for ep in entry_points(group=name)}


def nodes() -> dict[str, str]:
    """Node executables: ``name -> "module:function"`` (the function takes argv)."""
    return group(NODES)


def load(group_name: str, name: str):
    """The object an entry point names (a module when it has no ``:attr``)."""
    target = group(group_name).get(name)
    if target is None:
        raise LookupError(f"no {group_name} entry point {name!r} (have {', '.join(sorted(group(group_name)))})")
    module, _, attr = target.partition(":")
    obj = importlib.import_module(module)
    return getattr(obj, attr) if attr else obj


def summary(group_name: str, name: str) -> str:
    """First line of the docstring of an entry point's module, read without importing it (``--help``)."""
    spec = importlib.util.find_spec(group(group_name)[name].partition(":")[0])
    try:
        with open(spec.origin, encoding="utf-8") as f:
            doc = ast.get_docstring(ast.parse(f.read())) or ""
    except (OSError, TypeError, SyntaxError):
        return ""
    first = doc.strip().splitlines()[0] if doc.strip() else ""
    return re.sub(r"^``[^`]+``:\s*", "", first)          # "``fgraph up``: bring ..." -> "bring ..."

"""ROS 2 name resolution and the ROS topic name <-> DDS topic name mapping.

Rules follow the ROS 2 design article "Topic and Service name mapping to DDS":
``/a/b`` is DDS topic ``rt/a/b``; relative names resolve against the node
namespace; ``~`` is the node's private namespace.
"""

from __future__ import annotations

import re

ROS_TOPIC_PREFIX = "rt"
_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class NameError_(ValueError):
    """An invalid ROS name."""


def validate_namespace(ns: str) -> str:
    """Normalise a namespace to ``/`` or ``/a/b``."""
    ns = (ns or "").strip()
    if not ns:
        return "/"
    if not ns.startswith("/"):
        ns = "/" + ns
    ns = ns.rstrip("/") or "/"
    if ns != "/":
        for tok in ns[1:].split("/"):
            if not _TOKEN.match(tok):
                raise NameError_(f"invalid namespace '{ns}': token '{tok}'")
    return ns


def validate_node_name(name: str) -> str:
    if not _TOKEN.match(name or ""):
        raise NameError_(f"invalid node name '{name}': use letters, digits and '_', not starting with a digit")
    return name


def resolve(name: str, namespace: str = "/", node_name: str | None = None) -> str:
    """Fully qualified ROS name of ``name`` as seen by a node in ``namespace``."""
    if not name:
        raise NameError_("empty topic name")
    namespace = validate_namespace(namespace)
    if name.startswith("~"):
        if node_name is None:
            raise NameError_(f"'{name}' needs a node name to expand '~'")
        base = namespace.rstrip("/") + "/" + node_name
        rest = name[1:].lstrip("/")
        name = base + ("/" + rest if rest else "")
    elif not name.startswith("/"):
        name = namespace.rstrip("/") + "/" + name
    name = name.rstrip("/")
    for tok in name[1:].split("/"):
        if not _TOKEN.match(tok):
            raise NameError_(f"invalid topic name '{name}': token '{tok}'")
    return name


def to_dds_topic(fq_name: str) -> str:
    """``/a/b`` -> ``rt/a/b``."""
    if not fq_name.startswith("/"):
        raise NameError_(f"'{fq_name}' is not fully qualified")
    return ROS_TOPIC_PREFIX + fq_name


def from_dds_topic(dds_name: str) -> str | None:
    """``rt/a/b`` -> ``/a/b``; None for non-ROS topics."""
    if dds_name.startswith(ROS_TOPIC_PREFIX + "/"):
        return dds_name[len(ROS_TOPIC_PREFIX):]
    return None


def did_you_mean(word: str, choices, n: int = 3) -> str:
    """`` (did you mean 'a' or 'b'?)`` for the names in ``choices`` closest to a mistyped ``word``
    (difflib's ratio >= 0.6), else ''."""
    import difflib
    close = difflib.get_close_matches(word, sorted(set(choices)), n=n, cutoff=0.6)
    return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""

"""QoS in a bag: lists of the runtime's :class:`force_graph.qos.QosProfile`.

There is one QoS class (``force_graph.qos.QosProfile``, durations in seconds)
and one renderer of rosbag2's ``offered_qos_profiles`` mapping
(``QosProfile.to_rosbag2`` / ``QosProfile.from_rosbag2``). This module only
wraps lists of them for the two places a bag stores them: the YAML *list*
in ``metadata.yaml`` and the YAML *string* in MCAP channel metadata. rosbags
yields zero messages, silently, when those two differ, so both come from
:func:`qos_to_dicts`.
"""

from __future__ import annotations

from typing import Any, Iterable

import yaml

from ..qos import DEFAULT, QosProfile

__all__ = ["QosProfile", "as_profiles", "qos_from_yaml", "qos_to_dicts", "qos_to_yaml"]


def qos_to_dicts(profiles: Iterable[QosProfile]) -> list[dict[str, Any]]:
    """Profiles as the list stored under ``offered_qos_profiles`` in metadata.yaml v9."""
    return [p.to_rosbag2() for p in profiles]


def qos_to_yaml(profiles: Iterable[QosProfile]) -> str:
    """Profiles as the YAML string stored in the MCAP channel metadata ``offered_qos_profiles``."""
    dicts = qos_to_dicts(profiles)
    if not dicts:
        return ""
    return yaml.safe_dump(dicts, sort_keys=False, default_flow_style=False).strip()


def qos_from_yaml(text: str | list | None) -> list[QosProfile]:
    """Parse ``offered_qos_profiles`` from channel metadata (string) or metadata.yaml (list/string)."""
    if not text:
        return []
    try:
        items = yaml.safe_load(text) if isinstance(text, str) else text
    except yaml.YAMLError as exc:
        raise ValueError(f"offered_qos_profiles is not YAML ({type(exc).__name__})") from None
    if not isinstance(items, list):
        raise ValueError(f"offered_qos_profiles is not a list: {items!r}")
    return [QosProfile.from_rosbag2(item) for item in items]


def as_profiles(qos: QosProfile | Iterable[QosProfile] | None) -> tuple[QosProfile, ...]:
    """Normalise ``None`` / one profile / many profiles to a tuple (None = ``qos.DEFAULT``)."""
    if qos is None:
        return (DEFAULT,)
    if isinstance(qos, QosProfile):
        return (qos,)
    out = tuple(qos)
    for item in out:
        if not isinstance(item, QosProfile):
            raise ValueError(f"expected force_graph.qos.QosProfile, got {type(item).__name__}")
    return out

"""QoS profile as rosbag2 stores it (one source for channel metadata and metadata.yaml).

rosbags yields zero messages, silently, when the ``offered_qos_profiles`` in
``metadata.yaml`` differ from the MCAP channel's; both are therefore rendered
from the same :class:`QosProfile` by :func:`qos_to_dicts`.

Durations are stored the rosbag2 v9 way (``{sec, nsec}``); "infinite" is
``RMW_DURATION_INFINITE`` = 2**63 - 1 ns = {sec: 9223372036, nsec: 854775807}.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import yaml

#: rmw "infinite" duration [ns] (RMW_DURATION_INFINITE, INT64_MAX).
DURATION_INFINITE_NS = 2**63 - 1

# Names in rmw enum order, so a v8 integer is an index (rmw/types.h).
_HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
_RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
_DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
_LIVELINESS = (
    "system_default",
    "automatic",
    "manual_by_node",
    "manual_by_topic",
    "unknown",
    "best_available",
)
_KEY_ORDER = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile of a publisher (rmw_qos_profile_t subset rosbag2 records)."""

    history: str = "keep_last"
    """History policy: keep_last | keep_all | system_default | unknown."""
    depth: int = 10
    """History depth [messages]; meaningful for keep_last."""
    reliability: str = "reliable"
    """Reliability: reliable | best_effort | system_default | best_available | unknown."""
    durability: str = "volatile"
    """Durability: volatile | transient_local | system_default | best_available | unknown."""
    deadline_ns: int = DURATION_INFINITE_NS
    """Deadline period [ns]; DURATION_INFINITE_NS means none."""
    lifespan_ns: int = DURATION_INFINITE_NS
    """Message lifespan [ns]; DURATION_INFINITE_NS means infinite."""
    liveliness: str = "automatic"
    """Liveliness: automatic | manual_by_topic | manual_by_node | system_default | best_available | unknown."""
    liveliness_lease_duration_ns: int = DURATION_INFINITE_NS
    """Liveliness lease duration [ns]; DURATION_INFINITE_NS means infinite."""
    avoid_ros_namespace_conventions: bool = False
    """rmw flag: topic name is used verbatim (no rt/ prefix)."""

    def __post_init__(self) -> None:
        for field, allowed in (
            ("history", _HISTORY),
            ("reliability", _RELIABILITY),
            ("durability", _DURABILITY),
            ("liveliness", _LIVELINESS),
        ):
            if getattr(self, field) not in allowed:
                raise ValueError(f"QosProfile.{field}={getattr(self, field)!r} not in {allowed}")
        if not isinstance(self.depth, int) or self.depth < 0:
            raise ValueError(f"QosProfile.depth must be an int >= 0, got {self.depth!r}")
        for field in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            value = getattr(self, field)
            if not isinstance(value, int) or not 0 <= value <= DURATION_INFINITE_NS:
                raise ValueError(f"QosProfile.{field} must be an int in [0, 2**63-1] ns, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        """rosbag2 v9 mapping (enum names lower-case, durations as {sec, nsec})."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _split_ns(self.deadline_ns),
            "lifespan": _split_ns(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _split_ns(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, dct: Mapping[str, Any]) -> "QosProfile":
        """Parse one rosbag2 v9 (names) or v8 (integer enums) mapping."""
        try:
            return cls(
                history=_enum(dct["history"], _HISTORY),
                depth=int(dct["depth"]),
                reliability=_enum(dct["reliability"], _RELIABILITY),
                durability=_enum(dct["durability"], _DURABILITY),
                deadline_ns=_join_ns(dct["deadline"]),
                lifespan_ns=_join_ns(dct["lifespan"]),
                liveliness=_enum(dct["liveliness"], _LIVELINESS),
                liveliness_lease_duration_ns=_join_ns(dct["liveliness_lease_duration"]),
                avoid_ros_namespace_conventions=bool(dct["avoid_ros_namespace_conventions"]),
            )
        except (KeyError, TypeError) as exc:
            raise ValueError(f"malformed QoS profile {dict(dct)!r}: {exc!r}") from None


#: Profile a rclpy publisher gets with ``qos_profile=10`` (KEEP_LAST 10, RELIABLE, VOLATILE).
DEFAULT_QOS = QosProfile()
#: rclpy ``qos_profile_sensor_data`` (KEEP_LAST 5, BEST_EFFORT, VOLATILE).
SENSOR_DATA_QOS = QosProfile(depth=5, reliability="best_effort")


def _split_ns(ns: int) -> dict[str, int]:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def _join_ns(dct: Mapping[str, Any]) -> int:
    return int(dct["sec"]) * 1_000_000_000 + int(dct["nsec"])


def _enum(value: Any, names: tuple[str, ...]) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        if not 0 <= value < len(names):
            raise ValueError(f"QoS enum value {value} out of range")
        return names[value]
    return str(value).lower()


def qos_to_dicts(profiles: Iterable[QosProfile]) -> list[dict[str, Any]]:
    """Profiles as the list stored under ``offered_qos_profiles`` in metadata.yaml v9."""
    return [p.to_dict() for p in profiles]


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
    items = yaml.safe_load(text) if isinstance(text, str) else text
    if not isinstance(items, list):
        raise ValueError(f"offered_qos_profiles is not a list: {items!r}")
    return [QosProfile.from_dict(item) for item in items]


def as_profiles(qos: QosProfile | Iterable[QosProfile] | None) -> tuple[QosProfile, ...]:
    """Normalise ``None`` / one profile / many profiles to a tuple."""
    if qos is None:
        return (DEFAULT_QOS,)
    if isinstance(qos, QosProfile):
        return (qos,)
    out = tuple(qos)
    for item in out:
        if not isinstance(item, QosProfile):
            raise ValueError(f"expected QosProfile, got {type(item).__name__}")
    return out

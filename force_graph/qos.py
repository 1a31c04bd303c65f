"""QoS profiles with ROS 2's names and values, and their mapping to Cyclone DDS.

Each profile mirrors an ``rmw_qos_profile_t`` of ROS 2 Jazzy. ``to_dds`` adds what
rmw_cyclonedds always adds: XCDR1 as the only data representation and the
``typehash=RIHS01_...;`` USER_DATA on endpoints.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.util import duration

RELIABLE, BEST_EFFORT = "reliable", "best_effort"
VOLATILE, TRANSIENT_LOCAL = "volatile", "transient_local"
KEEP_LAST, KEEP_ALL = "keep_last", "keep_all"
AUTOMATIC, MANUAL_BY_TOPIC = "automatic", "manual_by_topic"
INFINITE = math.inf


@dataclass(frozen=True)
class QosProfile:
    """A ROS 2 QoS profile. Durations in seconds; ``math.inf`` means unset (infinite)."""

    reliability: str = RELIABLE
    durability: str = VOLATILE
    history: str = KEEP_LAST
    depth: int = 10
    deadline: float = INFINITE          # [s] max period between samples before a deadline miss
    lifespan: float = INFINITE          # [s] age after which a sample is dropped
    liveliness: str = AUTOMATIC
    liveliness_lease_duration: float = INFINITE  # [s]

    def __post_init__(self):
        if self.reliability not in (RELIABLE, BEST_EFFORT):
            raise ValueError(f"reliability must be '{RELIABLE}' or '{BEST_EFFORT}', got '{self.reliability}'")
        if self.durability not in (VOLATILE, TRANSIENT_LOCAL):
            raise ValueError(f"durability must be '{VOLATILE}' or '{TRANSIENT_LOCAL}', got '{self.durability}'")
        if self.history not in (KEEP_LAST, KEEP_ALL):
            raise ValueError(f"history must be '{KEEP_LAST}' or '{KEEP_ALL}', got '{self.history}'")
        if self.history == KEEP_LAST and int(self.depth) < 1:
            raise ValueError(f"depth must be >= 1 with keep_last, got {self.depth}")
        if self.liveliness not in (AUTOMATIC, MANUAL_BY_TOPIC):
            raise ValueError(f"liveliness must be '{AUTOMATIC}' or '{MANUAL_BY_TOPIC}'")

    def replace(self, **changes) -> "QosProfile":
        return dataclasses.replace(self, **changes)

    def to_dds(self, type_hash: str | None = None) -> Qos:
        """Cyclone DDS Qos for an endpoint with this profile (rmw_cyclonedds semantics)."""
        policies = [
            Policy.Reliability.Reliable(duration(milliseconds=100)) if self.reliability == RELIABLE
            else Policy.Reliability.BestEffort,
            Policy.Durability.TransientLocal if self.durability == TRANSIENT_LOCAL else Policy.Durability.Volatile,
            Policy.History.KeepLast(int(self.depth)) if self.history == KEEP_LAST else Policy.History.KeepAll,
            Policy.DataRepresentation(use_cdrv0_representation=True),
        ]
        if self.history == KEEP_ALL:
            policies.append(Policy.ResourceLimits(max_samples=-1, max_instances=-1, max_samples_per_instance=-1))
        if math.isfinite(self.deadline):
            policies.append(Policy.Deadline(_ns(self.deadline)))
        if math.isfinite(self.lifespan):
            policies.append(Policy.Lifespan(_ns(self.lifespan)))
        lease = _ns(self.liveliness_lease_duration) if math.isfinite(self.liveliness_lease_duration) else None
        if self.liveliness == MANUAL_BY_TOPIC:
            policies.append(Policy.Liveliness.ManualByTopic(lease if lease is not None else duration(infinite=True)))
        elif lease is not None:
            policies.append(Policy.Liveliness.Automatic(lease))
        if type_hash:
            policies.append(Policy.Userdata(f"typehash={type_hash};".encode()))
        return Qos(*policies)

    def to_rosbag2(self) -> dict:
        """The profile as rosbag2 writes it in ``offered_qos_profiles`` (Jazzy, metadata version 9)."""
        def dur(value: float) -> dict:
            if not math.isfinite(value):
                return {"sec": 2147483647, "nsec": 4294967295}
            ns = _ns(value)
            return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
        return {
            "history": self.history,
            "depth": int(self.depth),
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": dur(self.deadline),
            "lifespan": dur(self.lifespan),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": dur(self.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": False,
        }


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


# rmw_qos_profile_sensor_data
SENSOR_DATA = QosProfile(reliability=BEST_EFFORT, depth=5)
# rmw_qos_profile_default
DEFAULT = QosProfile()
# rclcpp::ClockQoS: sensor data with depth 1
CLOCK = QosProfile(reliability=BEST_EFFORT, depth=1)
# rcl's /rosout publisher profile (Jazzy): reliable, transient local, depth 1000, lifespan 10 s
ROSOUT = QosProfile(durability=TRANSIENT_LOCAL, depth=1000, lifespan=10.0)
# rmw_qos_profile_parameters-like latched profile for configuration topics
LATCHED = QosProfile(durability=TRANSIENT_LOCAL, depth=1)
# rmw_dds_common's ros_discovery_info profile
DISCOVERY = QosProfile(durability=TRANSIENT_LOCAL, depth=1)

PROFILES = {"sensor_data": SENSOR_DATA, "default": DEFAULT, "clock": CLOCK,
            "rosout": ROSOUT, "latched": LATCHED, "system_default": DEFAULT}


def watchdog(profile: QosProfile, period_s: float, misses: int = 3) -> QosProfile:
    """``profile`` with a deadline of ``misses`` periods and a matching liveliness lease."""
    if period_s <= 0 or misses < 1:
        raise ValueError("watchdog needs period_s > 0 and misses >= 1")
    window = period_s * misses
    return profile.replace(deadline=window, liveliness_lease_duration=max(window, 0.01))


def by_name(name: str) -> QosProfile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown QoS profile '{name}' (known: {', '.join(PROFILES)})") from None

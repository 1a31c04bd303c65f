"""QoS profiles with ROS 2's names and values, and their mapping to Cyclone DDS.

Each profile mirrors an ``rmw_qos_profile_t`` of ROS 2 Jazzy. ``to_dds`` adds what
rmw_cyclonedds always adds: XCDR1 as the only data representation and the
``typehash=RIHS01_...;`` USER_DATA on endpoints; ``from_dds`` reads a discovered
endpoint's Cyclone ``Qos`` back. ``to_rosbag2``/``from_rosbag2`` are the one place
the rosbag2 ``offered_qos_profiles`` form is written and parsed (``force_graph.bag``
uses this class for every QoS it stores).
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
        """The profile as rosbag2 stores it in ``offered_qos_profiles`` (Jazzy, metadata version 9).

        The only renderer of that form: a bag's metadata.yaml and its MCAP channel
        metadata both come from here (rosbags yields no messages when they differ).
        Infinite durations are ``RMW_DURATION_INFINITE`` = {sec: 9223372036, nsec: 854775807}
        (what rosbag2 writes since Humble; Foxy wrote {2147483647, 4294967295}).
        """
        def dur(value: float) -> dict:
            ns = DURATION_INFINITE_NS if not math.isfinite(value) else min(_ns(value), DURATION_INFINITE_NS)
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

    @classmethod
    def from_rosbag2(cls, dct) -> "QosProfile":
        """Parse one ``offered_qos_profiles`` entry: v9 names or v8 integer enums (rmw/types.h order).

        ``system_default``/``best_available``/``unknown`` become this class's defaults,
        ``manual_by_node`` (deprecated) becomes ``manual_by_topic``, a keep-last depth 0
        (what rmw reports for remote endpoints) becomes 10; a duration of 0
        (unspecified) or >= the rmw/Foxy infinite markers becomes ``math.inf``.
        Raises ValueError on a malformed mapping.
        """
        try:
            history = _enum(dct["history"], _HISTORY_NAMES, KEEP_LAST)
            depth = int(dct["depth"])
            if history == KEEP_LAST and depth < 1:
                depth = DEFAULT_DEPTH
            return cls(
                reliability=_enum(dct["reliability"], _RELIABILITY_NAMES, RELIABLE),
                durability=_enum(dct["durability"], _DURABILITY_NAMES, VOLATILE),
                history=history,
                depth=depth,
                deadline=_seconds(dct["deadline"]),
                lifespan=_seconds(dct["lifespan"]),
                liveliness=_enum(dct["liveliness"], _LIVELINESS_NAMES, AUTOMATIC),
                liveliness_lease_duration=_seconds(dct["liveliness_lease_duration"]),
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"malformed rosbag2 QoS profile {dct!r}: {exc!r}") from None

    @classmethod
    def from_dds(cls, dds_qos: Qos) -> "QosProfile":
        """The ROS profile of a Cyclone ``Qos`` (e.g. a discovered endpoint's), as rmw_cyclonedds reads it.

        Policies a Qos leaves out take the DDS defaults a writer gets (reliable,
        volatile, keep-last 1, infinite durations).
        """
        fields: dict = {"depth": 1}
        for policy in dds_qos:
            name = type(policy).__name__.rpartition(".")[2]  # "History.KeepLast" -> "KeepLast"
            if name in ("Reliable", "BestEffort"):
                fields["reliability"] = BEST_EFFORT if name == "BestEffort" else RELIABLE
            elif name in ("Volatile", "TransientLocal", "Transient", "Persistent"):
                fields["durability"] = VOLATILE if name == "Volatile" else TRANSIENT_LOCAL
            elif name == "KeepLast":
                fields["history"], fields["depth"] = KEEP_LAST, int(policy.depth)
            elif name == "KeepAll":
                fields["history"], fields["depth"] = KEEP_ALL, DEFAULT_DEPTH  # depth unused by keep-all
            elif name == "Deadline":
                fields["deadline"] = _from_dds_ns(policy.deadline)
            elif name == "Lifespan":
                fields["lifespan"] = _from_dds_ns(policy.lifespan)
            elif name in ("Automatic", "ManualByParticipant", "ManualByTopic"):
                fields["liveliness"] = MANUAL_BY_TOPIC if name == "ManualByTopic" else AUTOMATIC
                fields["liveliness_lease_duration"] = _from_dds_ns(policy.lease_duration)
        return cls(**fields)


#: rmw's infinite duration (RMW_DURATION_INFINITE = INT64_MAX) [ns].
DURATION_INFINITE_NS = 2**63 - 1
#: rosbag2 Foxy's rendering of infinite, {sec: 2**31-1, nsec: 2**32-1}, in [ns].
_FOXY_INFINITE_NS = 2147483647 * 1_000_000_000 + 4294967295
#: rmw_qos_profile_default depth [messages].
DEFAULT_DEPTH = 10
# Names in rmw enum order, so a metadata-v8 integer is an index (rmw/types.h).
_HISTORY_NAMES = ("system_default", KEEP_LAST, KEEP_ALL, "unknown")
_RELIABILITY_NAMES = ("system_default", RELIABLE, BEST_EFFORT, "unknown", "best_available")
_DURABILITY_NAMES = ("system_default", TRANSIENT_LOCAL, VOLATILE, "unknown", "best_available")
_LIVELINESS_NAMES = ("system_default", AUTOMATIC, "manual_by_node", MANUAL_BY_TOPIC, "unknown", "best_available")


def _enum(value, names: tuple[str, ...], default: str) -> str:
    """A rosbag2 enum (name or v8 integer) -> a name this class accepts."""
    if isinstance(value, int) and not isinstance(value, bool):
        if not 0 <= value < len(names):
            raise ValueError(f"QoS enum value {value} out of range 0..{len(names) - 1}")
        value = names[value]
    value = str(value).lower()
    if value not in names:
        raise ValueError(f"unknown QoS policy value {value!r} (known: {', '.join(names)})")
    if value == "manual_by_node":
        return MANUAL_BY_TOPIC
    return default if value in ("system_default", "unknown", "best_available") else value


def _seconds(dct) -> float:
    """rosbag2 ``{sec, nsec}`` -> [s]; unspecified (0) or infinite markers -> ``math.inf``."""
    ns = int(dct["sec"]) * 1_000_000_000 + int(dct["nsec"])
    if ns < 0:
        raise ValueError(f"negative QoS duration {dct!r}")
    if ns == 0 or ns >= min(DURATION_INFINITE_NS, _FOXY_INFINITE_NS):
        return INFINITE
    return ns / 1e9


def _from_dds_ns(ns: int) -> float:
    """Cyclone duration [ns] -> [s]; DDS_INFINITY -> ``math.inf``."""
    return INFINITE if ns >= DURATION_INFINITE_NS else int(ns) / 1e9


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


# rmw_qos_profile_sensor_data
SENSOR_DATA = QosProfile(reliability=BEST_EFFORT, depth=5)
# rmw_qos_profile_default
DEFAULT = QosProfile()
# command writers (actuator_command, joint_torque_command): reliable with ~1 s of history at 1 kHz, so
# a reliable reader that lags (a recorder beside a flood, bench/recorder_flood.py) can still be
# resent what it missed; readers keep the default depth
COMMANDS = QosProfile(depth=1000)
# the readers of a lockstep node, which answers every sample once: reliable with room for a burst (a bag
# replayed faster than real time into a node on a loaded machine), where the default depth of 10 would
# let the reader overwrite samples the node had not taken yet
LOCKSTEP_INPUTS = QosProfile(depth=1000)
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


# ----- DDS partitions (opt-in command isolation, issue 17) ------------------------------------------
ENV_PARTITION = "FG_PARTITION"
"""Environment variable naming the DDS partition of every publisher and subscriber of a node."""
_PARTITION_WILDCARDS = "*?[]\\"


def partition_name(value: str | None = None) -> str:
    """The DDS partition a node's endpoints join: ``value``, else ``$FG_PARTITION``; '' (unset) is the
    default partition, the one ROS 2 (rmw_cyclonedds) uses.  Wildcards are refused: a pattern would
    match other graphs' partitions, which is what a partition is there to prevent."""
    import os
    name = os.environ.get(ENV_PARTITION, "") if value is None else value
    if not isinstance(name, str) or not name.isprintable() or any(c in name for c in _PARTITION_WILDCARDS):
        raise ValueError(f"{ENV_PARTITION}: a DDS partition name without wildcards ({_PARTITION_WILDCARDS}), "
                         f"got {name!r}")
    return name


def partition_parents(participant, name: str) -> tuple:
    """(writer parent, reader parent) for a node: a Cyclone Publisher and Subscriber whose PARTITION
    QoS is ``[name]``, or the participant itself twice for '' (the default partition).  A writer and
    a reader match only when their partitions do: nodes in different partitions on one domain
    exchange no data (services and parameters included); ros2 tools see none of a partitioned graph."""
    if not name:
        return participant, participant
    from cyclonedds.pub import Publisher
    from cyclonedds.sub import Subscriber
    q = Qos(Policy.Partition([name]))
    return Publisher(participant, qos=q), Subscriber(participant, qos=q)

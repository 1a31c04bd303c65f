"""rosbag2 folder layout: file names, ``metadata.yaml`` rendering and parsing.

A rosbag2 bag is a folder ``NAME/`` holding ``NAME_0.mcap``, ``NAME_1.mcap``, …
and ``metadata.yaml`` (rosbag2 ``BagMetadata``, version 9 for Jazzy). The
field set and nesting follow what ``rosbags.rosbag2.Writer`` (version 9,
MCAP) writes, a layout verified with ``ros2 bag info/play`` on Jazzy.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from .errors import BagError
from .qos import QosProfile, qos_from_yaml, qos_to_dicts

#: rosbag2 metadata version written (Jazzy).
ROSBAG2_VERSION = 9
#: Storage plugin identifier.
STORAGE_ID = "mcap"
#: Distribution stamped into metadata.yaml.
ROS_DISTRO = "jazzy"
#: custom_data key holding the recorder's total message loss.
LOST_KEY = "force_graph.lost_messages"
#: custom_data key prefix for per-topic loss ("force_graph.lost_messages./topic").
LOST_TOPIC_PREFIX = LOST_KEY + "."


def mcap_name(folder: Path, index: int) -> str:
    """Name of split file ``index`` of bag ``folder``: ``NAME_<index>.mcap``."""
    return f"{Path(folder).name}_{index}.mcap"


@dataclass
class TopicRecord:
    """One topic of a bag, as stored in metadata.yaml and the MCAP channel."""

    name: str
    """Fully qualified topic name ("/wrench")."""
    type_name: str
    """ROS 2 type name ("geometry_msgs/msg/WrenchStamped")."""
    qos_profiles: tuple[QosProfile, ...]
    """Offered QoS profiles of the publishers (the single source for both stores)."""
    type_description_hash: str
    """RIHS01 hash of the type description ("RIHS01_<64 hex>")."""
    message_count: int = 0
    """Messages stored for this topic [count]."""
    serialization_format: str = "cdr"
    """Message encoding; rosbag2 only records CDR."""


@dataclass
class FileRecord:
    """One MCAP file of a bag."""

    path: str
    """File name relative to the bag folder."""
    starting_time_ns: int = 0
    """Earliest log time in the file [ns since epoch]."""
    duration_ns: int = 0
    """Latest minus earliest log time in the file [ns]."""
    message_count: int = 0
    """Messages in the file [count]."""


@dataclass
class BagMetadata:
    """Content of ``metadata.yaml`` (rosbag2 ``rosbag2_bagfile_information``)."""

    topics: list[TopicRecord]
    """Topics in registration order."""
    files: list[FileRecord]
    """MCAP files in split order."""
    custom_data: dict[str, str] = field(default_factory=dict)
    """Free key/value strings (lost-message counts live here)."""
    ros_distro: str = ROS_DISTRO
    """ROS distribution name."""
    version: int = ROSBAG2_VERSION
    """rosbag2 metadata version."""
    storage_identifier: str = STORAGE_ID
    """Storage plugin id."""

    @property
    def message_count(self) -> int:
        """Total messages [count]."""
        return sum(f.message_count for f in self.files)

    @property
    def starting_time_ns(self) -> int:
        """Earliest log time over files with messages [ns]."""
        starts = [f.starting_time_ns for f in self.files if f.message_count]
        return min(starts) if starts else 0

    @property
    def end_time_ns(self) -> int:
        """Latest log time over files with messages [ns]."""
        ends = [f.starting_time_ns + f.duration_ns for f in self.files if f.message_count]
        return max(ends) if ends else 0

    @property
    def duration_ns(self) -> int:
        """End minus start [ns]."""
        return self.end_time_ns - self.starting_time_ns

    @property
    def lost_messages(self) -> int:
        """Messages the recorder reported lost [count]."""
        return int(self.custom_data.get(LOST_KEY, "0"))

    def to_dict(self) -> dict[str, Any]:
        """The YAML document (top key ``rosbag2_bagfile_information``)."""
        info = {
            "version": self.version,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": self.duration_ns},
            "starting_time": {"nanoseconds_since_epoch": self.starting_time_ns},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type_name,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": qos_to_dicts(t.qos_profiles),
                        "type_description_hash": t.type_description_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self.topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in self.files],
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": f.starting_time_ns},
                    "duration": {"nanoseconds": f.duration_ns},
                    "message_count": f.message_count,
                }
                for f in self.files
            ],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": self.ros_distro,
        }
        return {"rosbag2_bagfile_information": info}

    def to_yaml(self) -> str:
        """Rendered ``metadata.yaml`` text."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=False)

    def info_yaml(self) -> str:
        """The inner mapping alone, as stored in the MCAP ``rosbag2`` Metadata record."""
        inner = self.to_dict()["rosbag2_bagfile_information"]
        return yaml.safe_dump(inner, sort_keys=False, default_flow_style=False).strip()

    def write(self, folder: Path) -> Path:
        """Atomically (write temp, rename) store ``folder/metadata.yaml``; returns its path."""
        path = Path(folder) / "metadata.yaml"
        tmp = path.with_suffix(".yaml.tmp")
        tmp.write_text(self.to_yaml(), encoding="utf8")
        os.replace(tmp, path)
        return path


def load_metadata(folder: Path) -> BagMetadata:
    """Parse ``folder/metadata.yaml``; any defect raises :class:`BagError`."""
    path = Path(folder) / "metadata.yaml"
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf8"))
    except OSError as exc:
        raise BagError(f"{path}: cannot read metadata ({exc.strerror})") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise BagError(f"{path}: not valid YAML ({type(exc).__name__})") from None
    try:
        info = doc["rosbag2_bagfile_information"]
        topics = [
            TopicRecord(
                name=t["topic_metadata"]["name"],
                type_name=t["topic_metadata"]["type"],
                qos_profiles=tuple(qos_from_yaml(t["topic_metadata"].get("offered_qos_profiles"))),
                type_description_hash=t["topic_metadata"].get("type_description_hash", ""),
                message_count=int(t["message_count"]),
                serialization_format=t["topic_metadata"]["serialization_format"],
            )
            for t in info["topics_with_message_count"]
        ]
        files = _files_of(info)
        return BagMetadata(
            topics=topics,
            files=files,
            custom_data={str(k): str(v) for k, v in (info.get("custom_data") or {}).items()},
            ros_distro=str(info.get("ros_distro", "")),
            version=int(info["version"]),
            storage_identifier=str(info["storage_identifier"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise BagError(f"{path}: malformed rosbag2 metadata ({type(exc).__name__}: {exc})") from None


def _files_of(info: Mapping[str, Any]) -> list[FileRecord]:
    if info.get("files"):
        return [
            FileRecord(
                path=f["path"],
                starting_time_ns=int(f["starting_time"]["nanoseconds_since_epoch"]),
                duration_ns=int(f["duration"]["nanoseconds"]),
                message_count=int(f["message_count"]),
            )
            for f in info["files"]
        ]
    # Older layouts have only relative_file_paths: attribute the totals to the first file.
    paths: Sequence[str] = info["relative_file_paths"]
    files = [FileRecord(path=p) for p in paths]
    if files:
        files[0].starting_time_ns = int(info["starting_time"]["nanoseconds_since_epoch"])
        files[0].duration_ns = int(info["duration"]["nanoseconds"])
        files[0].message_count = int(info["message_count"])
    return files

"""MCAP bag storage, rosbag2 (Jazzy, version 9) compatible, without middleware.

- :class:`BagWriter` writes CDR bytes into ``NAME/NAME_<i>.mcap`` + ``metadata.yaml``;
- :func:`read`, :func:`read_raw`, :func:`to_arrays` read a folder or one file
  (indexed, or the non-indexed path for a file cut by SIGKILL);
- :class:`QueuedWriter` is the recorder's bounded, loss-counting hand-off to one writer thread;
- :class:`Player` times a replay (the caller publishes);
- :func:`reindex` recovers a killed recording; :func:`bag_info` is ``ros2 bag info``.
"""

from .errors import BagError, TruncatedBagError
from .info import BagInfo, bag_info, format_info
from .layout import BagMetadata, load_metadata
from .playback import PlayEvent, Player, PlayOptions, PlayStats, clock_cdr, parse_remaps
from .qos import DEFAULT_QOS, SENSOR_DATA_QOS, QosProfile
from .reader import RawMessage, TruncatedBagWarning, bag_files, read, read_raw, to_arrays
from .record_queue import QueuedWriter, QueueStats
from .reindex import ReindexReport, reindex
from .writer import BagWriter, default_typestore

__all__ = [
    "DEFAULT_QOS",
    "SENSOR_DATA_QOS",
    "BagError",
    "BagInfo",
    "BagMetadata",
    "BagWriter",
    "PlayEvent",
    "PlayOptions",
    "PlayStats",
    "Player",
    "QosProfile",
    "QueueStats",
    "QueuedWriter",
    "RawMessage",
    "ReindexReport",
    "TruncatedBagError",
    "TruncatedBagWarning",
    "bag_files",
    "clock_cdr",
    "bag_info",
    "default_typestore",
    "format_info",
    "load_metadata",
    "parse_remaps",
    "read",
    "read_raw",
    "reindex",
    "to_arrays",
]

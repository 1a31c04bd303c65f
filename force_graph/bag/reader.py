"""Analysis API: read a bag (rosbag2 folder or single ``.mcap``) without any middleware.

``read`` yields decoded messages, ``read_raw`` the CDR bytes with both time
stamps, ``to_arrays`` one numpy array per flattened field for plotting.
Finalised files are read through their index in log-time order; a file
without footer/summary (recorder killed) is read through the non-indexed
linear scan, up to its last complete chunk, with a :class:`TruncatedBagWarning`.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator, NamedTuple

import numpy as np
from mcap.reader import make_reader

from .errors import BagError, TruncatedBagError
from .layout import load_metadata
from .scan import _DAMAGE, ScanReport, _describe, open_binary, read_summary, scan_messages
from .writer import default_typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore


class TruncatedBagWarning(UserWarning):
    """A file was read through the non-indexed path (no footer); trailing data may be lost."""


class RawMessage(NamedTuple):
    """One stored message, undecoded."""

    topic: str
    """Topic name."""
    type_name: str
    """ROS 2 type name (MCAP schema name)."""
    log_time_ns: int
    """Receive time [ns since epoch]."""
    publish_time_ns: int
    """Publish time [ns since epoch]."""
    data: bytes
    """CDR bytes."""
    schema_encoding: str
    """"ros2msg" or "ros2idl"."""
    schema_text: str
    """Full message definition text stored with the type."""


def bag_files(path: str | Path) -> list[Path]:
    """MCAP files of a bag folder (metadata.yaml order, else split index) or ``[path]`` for a file."""
    path = Path(path)
    if path.is_dir():
        if (path / "metadata.yaml").exists():
            meta = load_metadata(path)
            files = [path / Path(f.path).name for f in meta.files]
            if missing := [str(f) for f in files if not f.exists()]:
                raise BagError(f"{path}: files listed in metadata.yaml are missing: {missing}")
            return files + unlisted_files(path, files)
        files = sorted(path.glob("*.mcap"), key=_split_index)
        if not files:
            raise BagError(f"{path}: no metadata.yaml and no .mcap files, not a bag")
        return files
    if path.is_file():
        return [path]
    raise BagError(f"{path}: no such bag (neither folder nor file)")


def unlisted_files(folder: Path, listed: list[Path]) -> list[Path]:
    """Split files ``NAME_<i>.mcap`` in ``folder`` that metadata.yaml does not list yet.

    A recorder writes metadata.yaml at each split, so these are the file still
    being written, or the one it was killed in.
    """
    names = {p.name for p in listed}
    pattern = re.compile(re.escape(folder.name) + r"_\d+\.mcap$")
    extra = [p for p in folder.glob("*.mcap") if p.name not in names and pattern.match(p.name)]
    return sorted(extra, key=_split_index)


def _split_index(p: Path) -> tuple[int, str]:
    m = re.search(r"_(\d+)\.mcap$", p.name)
    return (int(m.group(1)) if m else -1, p.name)


def read_raw(
    path: str | Path,
    topics: Iterable[str] | None = None,
    *,
    start_ns: int | None = None,
    stop_ns: int | None = None,
) -> Iterator[RawMessage]:
    """Yield stored messages of ``topics`` (all if None) with ``start_ns <= log_time < stop_ns``.

    Messages come in log-time order within each file; split files follow each other.
    """
    wanted = None if topics is None else set(topics)
    for file in bag_files(path):
        yield from _read_file(file, wanted, start_ns, stop_ns)


def _read_file(
    file: Path, wanted: set[str] | None, start_ns: int | None, stop_ns: int | None
) -> Iterator[RawMessage]:
    try:
        read_summary(file)
        indexed = True
    except TruncatedBagError as exc:
        warnings.warn(f"{exc}; reading up to the last complete chunk", TruncatedBagWarning, stacklevel=3)
        indexed = False
    lo = 0 if start_ns is None else start_ns
    hi = 2**64 if stop_ns is None else stop_ns
    if not indexed:
        report = ScanReport(file)
        schemas = report.schemas
        for channel, msg in scan_messages(file, report):
            if (wanted is None or channel.topic in wanted) and lo <= msg.log_time < hi:
                yield _raw(channel, schemas.get(channel.schema_id), msg)
        return
    with open_binary(file) as f:
        reader = make_reader(f, validate_crcs=True)
        try:
            it = reader.iter_messages(
                topics=None if wanted is None else sorted(wanted),
                starting_at=start_ns,
                ending_before=stop_ns,
                log_time_order=True,
            )
            for schema, channel, msg in it:
                yield _raw(channel, schema, msg)
        except _DAMAGE as exc:
            raise BagError(f"{file}: corrupt MCAP data ({_describe(exc)})") from None


def _raw(channel: Any, schema: Any, msg: Any) -> RawMessage:
    if schema is None:
        raise BagError(f"channel {channel.topic} has no schema; cannot tell its type")
    return RawMessage(
        topic=channel.topic,
        type_name=schema.name,
        log_time_ns=msg.log_time,
        publish_time_ns=msg.publish_time,
        data=bytes(msg.data),
        schema_encoding=schema.encoding,
        schema_text=schema.data.decode("utf8", errors="replace"),
    )


def ensure_type(typestore: "Typestore", type_name: str, encoding: str, text: str) -> None:
    """Register ``type_name`` (and its dependencies) from the bag's schema text if missing."""
    if type_name in typestore.types:
        return
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    try:
        if encoding == "ros2msg":
            types = get_types_from_msg(text, type_name)
        else:
            sep = "=" * 80 + "\n"
            types = {}
            for part in text.split(sep)[1:] if text.startswith(sep) else [text]:
                idl = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                types.update(get_types_from_idl(idl))
        typestore.register({k: v for k, v in types.items() if k not in typestore.types})
    except Exception as exc:  # rosbags raises its own parse errors
        raise BagError(f"cannot parse stored definition of {type_name}: {_describe(exc)}") from None


def read(
    path: str | Path,
    topics: Iterable[str] | None = None,
    *,
    typestore: "Typestore | None" = None,
    start_ns: int | None = None,
    stop_ns: int | None = None,
) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, message)`` decoded with the rosbags typestore.

    Types missing from ``typestore`` (default: Jazzy standard types) are
    registered from the definition text stored in the bag.
    """
    store = typestore if typestore is not None else default_typestore()
    for raw in read_raw(path, topics, start_ns=start_ns, stop_ns=stop_ns):
        ensure_type(store, raw.type_name, raw.schema_encoding, raw.schema_text)
        try:
            msg = store.deserialize_cdr(raw.data, raw.type_name)
        except Exception as exc:  # rosbags raises struct/index errors on bad CDR
            raise BagError(
                f"{raw.topic} @ {raw.log_time_ns} ns: cannot decode {raw.type_name} ({_describe(exc)})"
            ) from None
        yield raw.topic, raw.log_time_ns, msg


def flatten(msg: Any, typestore: "Typestore", prefix: str = "") -> dict[str, Any]:
    """Message as ``{"wrench.force.x": value, ...}``; constants skipped, sequences of messages whole."""
    out: dict[str, Any] = {}
    _, fields = typestore.fielddefs[msg.__msgtype__]  # (constants, fields)
    for name, _ in fields:
        value = getattr(msg, name)
        key = f"{prefix}{name}"
        if hasattr(value, "__msgtype__"):
            out.update(flatten(value, typestore, key + "."))
        else:
            out[key] = value
    return out


def to_arrays(
    path: str | Path,
    topic: str,
    *,
    typestore: "Typestore | None" = None,
) -> dict[str, np.ndarray]:
    """One array per flattened field of ``topic``, first axis = message index.

    Extra keys: ``log_time_ns`` (int64 [ns]) and ``time_s`` (float64 [s since epoch]).
    Fixed-size or constant-length sequences stack to 2-D arrays; varying lengths
    give an object array of 1-D arrays. Raises BagError if the topic has no messages.
    """
    store = typestore if typestore is not None else default_typestore()
    times: list[int] = []
    columns: dict[str, list[Any]] = {}
    for _, t, msg in read(path, [topic], typestore=store):
        flat = flatten(msg, store)
        if not columns:
            columns = {k: [] for k in flat}
        for key, value in flat.items():
            columns[key].append(value)
        times.append(t)
    if not times:
        raise BagError(f"{path}: topic {topic} has no messages")
    out = {"log_time_ns": np.asarray(times, dtype=np.int64)}
    out["time_s"] = out["log_time_ns"] * 1e-9
    for key, values in columns.items():
        out[key] = _column(values)
    return out


def _column(values: list[Any]) -> np.ndarray:
    first = values[0]
    if isinstance(first, (np.ndarray, list, tuple)):
        lengths = {len(v) for v in values}
        if len(lengths) == 1 and all(not hasattr(x, "__msgtype__") for x in first):
            return np.asarray([np.asarray(v) for v in values])
        col = np.empty(len(values), dtype=object)
        for i, v in enumerate(values):
            col[i] = v
        return col
    return np.asarray(values)

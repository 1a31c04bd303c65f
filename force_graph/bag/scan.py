"""MCAP file inspection: finalised-file check and a tolerant linear scan.

The tolerant scan is the non-indexed read path: it walks the data section
record by record, expands each chunk (CRC checked), and stops cleanly at the
first truncated record, so a file cut by SIGKILL or power loss yields every
message of every complete chunk. A chunk whose CRC or compression is broken
is skipped and counted, and the scan goes on with the next record.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Iterator

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.summary import Summary

try:
    from zstandard import ZstdError
except ImportError:  # zstd chunks then fail as unsupported compression (an McapError)
    ZstdError = McapError  # type: ignore[misc,assignment]

from .errors import BagError, TruncatedBagError

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_LEN = 1 + 8 + 20  # opcode + length + (summary_start, summary_offset_start, crc)
# Errors the mcap library and the decompressors raise on damaged input.
_DAMAGE = (
    McapError,
    ZstdError,
    EOFError,
    struct.error,
    ValueError,
    KeyError,
    IndexError,
    RuntimeError,
    OverflowError,
    UnicodeDecodeError,
)


@dataclass
class ScanReport:
    """What a tolerant scan found, filled in while it runs."""

    path: Path
    """Scanned file."""
    schemas: dict[int, Schema] = field(default_factory=dict)
    """Schema records by id."""
    channels: dict[int, Channel] = field(default_factory=dict)
    """Channel records by id."""
    metadata: list[Metadata] = field(default_factory=list)
    """Metadata records seen."""
    compression: str | None = None
    """Compression of the first chunk ("zstd", "lz4", "")."""
    chunks: int = 0
    """Complete chunks read [count]."""
    bad_chunks: int = 0
    """Chunks skipped for a CRC or decompression failure [count]."""
    messages: int = 0
    """Messages yielded [count]."""
    complete: bool = False
    """The footer was reached (the file was finalised)."""
    stopped_at: int | None = None
    """Byte offset of the record where a damaged/truncated file stopped the scan."""
    error: str | None = None
    """Why the scan stopped before the footer, if it did."""


def check_magic(path: Path) -> None:
    """Raise BagError unless ``path`` is a readable file starting with the MCAP magic."""
    try:
        with open(path, "rb") as f:
            head = f.read(len(MAGIC))
    except OSError as exc:
        raise BagError(f"{path}: cannot open ({exc.strerror})") from None
    if not head:
        raise BagError(f"{path}: empty file, not an MCAP bag")
    if head != MAGIC:
        raise BagError(f"{path}: not an MCAP file (bad magic)")


def read_summary(path: Path) -> Summary:
    """Summary section of a finalised MCAP file.

    Raises TruncatedBagError if the file has no valid footer or summary (killed
    recorder), BagError if it is not MCAP at all.
    """
    check_magic(path)
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        if size < 2 * len(MAGIC) + _FOOTER_LEN:
            raise TruncatedBagError(f"{path}: truncated MCAP file ({size} bytes, no footer)")
        f.seek(-len(MAGIC), 2)
        if f.read() != MAGIC:
            raise TruncatedBagError(
                f"{path}: truncated MCAP file (no footer; recorder killed?) - run `fgraph bag reindex`"
            )
        f.seek(0)
        try:
            summary = make_reader(f).get_summary()
        except _DAMAGE as exc:
            raise TruncatedBagError(f"{path}: damaged MCAP summary ({_describe(exc)})") from None
    if summary is None or summary.statistics is None:
        raise TruncatedBagError(f"{path}: MCAP file has no summary/statistics - run `fgraph bag reindex`")
    return summary


def is_finalised(path: Path) -> bool:
    """True if ``path`` has a footer and a readable summary with statistics."""
    try:
        read_summary(path)
    except TruncatedBagError:
        return False
    return True


def scan_messages(path: Path, report: ScanReport | None = None) -> Iterator[tuple[Channel, Message]]:
    """Yield ``(channel, message)`` in file order, tolerating truncation and bad chunks.

    Fills ``report`` (if given) as it goes. Raises BagError only if the file is
    not MCAP at all.
    """
    path = Path(path)
    report = report if report is not None else ScanReport(path)
    check_magic(path)
    with open(path, "rb") as f:
        records = StreamReader(f, emit_chunks=True).records
        while True:
            offset = f.tell()
            try:
                record = next(records)
            except StopIteration:
                break
            except _DAMAGE as exc:
                report.stopped_at = offset
                report.error = _describe(exc)
                return
            if isinstance(record, Chunk):
                if report.compression is None:
                    report.compression = record.compression
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except _DAMAGE:
                    report.bad_chunks += 1
                    continue
                report.chunks += 1
                for item in inner:
                    yield from _take(item, report)
            elif isinstance(record, Footer):
                report.complete = True
            else:
                yield from _take(record, report)


def _take(record: object, report: ScanReport) -> Iterator[tuple[Channel, Message]]:
    if isinstance(record, Schema):
        report.schemas[record.id] = record
    elif isinstance(record, Channel):
        report.channels[record.id] = record
    elif isinstance(record, Metadata):
        report.metadata.append(record)
    elif isinstance(record, Message):
        channel = report.channels.get(record.channel_id)
        if channel is not None:
            report.messages += 1
            yield channel, record


def _describe(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def open_binary(path: Path) -> IO[bytes]:
    """Open ``path`` for reading, mapping OS errors to BagError."""
    try:
        return open(path, "rb")
    except OSError as exc:
        raise BagError(f"{path}: cannot open ({exc.strerror})") from None

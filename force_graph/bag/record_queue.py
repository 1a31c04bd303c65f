"""Bounded hand-off between subscription callbacks and the single bag-writing thread.

Callbacks ``put`` CDR bytes; one thread drains the queue into a
:class:`~force_graph.bag.writer.BagWriter`. A full queue blocks the caller
(back-pressure) for up to ``put_timeout_s`` before the message is counted as
lost; counts of blocked puts, blocked time, peak depth and per-topic loss are
kept, and the loss goes into ``metadata.yaml`` on :meth:`QueuedWriter.close`.
No middleware here: the recorder node owns the subscriptions.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from .errors import BagError
from .layout import BagMetadata
from .writer import BagWriter

_STOP = object()


@dataclass
class QueueStats:
    """Back-pressure and loss statistics of a :class:`QueuedWriter`."""

    received: int = 0
    """Messages handed to ``put`` [count]."""
    written: int = 0
    """Messages the writer thread stored [count]."""
    lost: Counter = field(default_factory=Counter)
    """Messages not stored, per topic [count]: queue full past the timeout, or rejected."""
    blocked_puts: int = 0
    """Puts that found the queue full and waited [count]."""
    blocked_s: float = 0.0
    """Total time callers waited on a full queue [s]."""
    max_depth: int = 0
    """Peak queue depth seen [messages]."""

    @property
    def lost_total(self) -> int:
        """All lost messages [count]."""
        return sum(self.lost.values())


class QueuedWriter:
    """Thread-safe front of a BagWriter: ``add_topic``/``put`` from any thread, one writer thread."""

    def __init__(self, writer: BagWriter, maxsize: int = 65536, put_timeout_s: float = 1.0,
                 flush_period_s: float | None = None) -> None:
        """Args:
        writer: The bag to fill (used only from the writer thread from now on).
        maxsize: Queue capacity [messages].
        put_timeout_s: Longest a full queue blocks a ``put`` before the message is lost [s].
        flush_period_s: Close the open chunk once its oldest message has waited this long
            in wall time [s] (also when no more messages come), so a SIGKILL loses at most
            about this much; None = the writer's own chunking only.
        """
        if flush_period_s is not None and not (0 < flush_period_s < float("inf")):
            raise ValueError(f"flush_period_s must be a finite number > 0 [s] or None, got {flush_period_s!r}")
        self.flush_period_s = flush_period_s
        if maxsize <= 0:
            raise ValueError(f"maxsize must be > 0 [messages], got {maxsize!r}")
        if not put_timeout_s >= 0:
            raise ValueError(f"put_timeout_s must be >= 0 [s], got {put_timeout_s!r}")
        self.writer = writer
        self.put_timeout_s = put_timeout_s
        self.stats = QueueStats()
        self.error: BaseException | None = None
        """First exception that stopped the writer thread (e.g. disk full), if any."""
        self._queue: queue.Queue[Any] = queue.Queue(maxsize)
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._drain, name="bag-writer", daemon=True)

    def start(self) -> "QueuedWriter":
        """Start the writer thread."""
        self._thread.start()
        return self

    def add_topic(self, name: str, type_name: str, qos_profiles: Any = None) -> None:
        """Queue a topic registration (ordered before that topic's messages); blocks if full."""
        self._queue.put(("topic", name, type_name, qos_profiles))

    def put(self, topic: str, cdr: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> bool:
        """Queue one message; False if it was lost (queue full past ``put_timeout_s``, or writer dead)."""
        item = ("msg", topic, cdr, log_time_ns, publish_time_ns)
        with self._lock:
            self.stats.received += 1
        if self.error is not None:
            self._lose(topic)
            return False
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            t0 = time.monotonic()
            ok = False
            if self.put_timeout_s > 0:
                try:
                    self._queue.put(item, timeout=self.put_timeout_s)
                    ok = True
                except queue.Full:
                    pass
            with self._lock:
                self.stats.blocked_puts += 1
                self.stats.blocked_s += time.monotonic() - t0
            if not ok:
                self._lose(topic)
                return False
        depth = self._queue.qsize()
        with self._lock:
            self.stats.max_depth = max(self.stats.max_depth, depth)
        return True

    def close(self) -> BagMetadata:
        """Drain, stop the thread, finalise the bag with the loss counts; returns its metadata."""
        if not self._thread.is_alive() and self.error is None:
            self._thread = threading.Thread(target=self._drain, name="bag-writer", daemon=True)
            self._thread.start()
        if self._thread.is_alive():
            self._queue.put(_STOP)
            self._thread.join()
        try:
            meta = self.writer.close(lost_messages=dict(self.stats.lost) or 0)
        except OSError as exc:
            raise BagError(f"{self.writer.folder}: cannot finalise bag ({exc.strerror})") from exc
        if self.error is not None:
            raise BagError(f"bag writer thread failed: {self.error!r}") from self.error
        return meta

    def _lose(self, topic: str) -> None:
        with self._lock:
            self.stats.lost[topic] += 1

    def _drain(self) -> None:
        pending_since: float | None = None  # wall time of the oldest message not yet flushed [s]
        while True:
            if pending_since is not None and self.flush_period_s is not None:
                wait = pending_since + self.flush_period_s - time.monotonic()
                if wait <= 0:
                    item = None
                else:
                    try:
                        item = self._queue.get(timeout=wait)
                    except queue.Empty:
                        item = None
                if item is None:
                    try:
                        self.writer.flush()
                    except BaseException as exc:  # disk full on flush: same as on write
                        self.error = exc
                        self._lose_rest()
                        return
                    pending_since = None
                    continue
            else:
                item = self._queue.get()
            if item is _STOP:
                return
            try:
                if item[0] == "topic":
                    self.writer.add_topic(*item[1:])
                    continue
                self.writer.write(*item[1:])
                if pending_since is None:
                    pending_since = time.monotonic()
                with self._lock:
                    self.stats.written += 1
            except ValueError:
                if item[0] == "msg":
                    self._lose(item[1])
            except BaseException as exc:  # disk full, I/O error: stop, count the rest as lost
                self.error = exc
                if item[0] == "msg":
                    self._lose(item[1])
                self._lose_rest()
                return

    def _lose_rest(self) -> None:
        """After a writer failure: count every queued message as lost."""
        while True:
            try:
                rest = self._queue.get_nowait()
            except queue.Empty:
                return
            if rest is not _STOP and rest[0] == "msg":
                self._lose(rest[1])

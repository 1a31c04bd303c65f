"""``fgraph bag record``: DDS discovery -> raw subscriptions -> :class:`QueuedWriter` -> MCAP.

Topics, their types and the publishers' offered QoS come from DDS discovery
(:class:`force_graph.graph.GraphObserver`); each topic is subscribed raw
(CDR bytes and the DDS sample info, on Cyclone's listener thread) with the
QoS rosbag2 asks for (rosbag2 PR #355, "adaptive" request): best effort if
any publisher is best effort, transient local only if every publisher is,
keep-all history; deadline and liveliness are left at their loosest so every
publisher matches. The bag stores the publishers' own QoS (one profile per
publisher, as ``ros2 bag record`` does), the receive time as log time and
the DDS source timestamp as publish time. Each topic has its own DDS reader
(keep-all, bounded by ``reader_max_samples``), its own thread and its own
hand-off queue (:class:`force_graph.bag.topic_reader.TopicReader`), so a
flood on one topic cannot starve another; the single writer thread of
:class:`QueuedWriter` takes the topics in turn, compresses and writes, and
closes a chunk every ``flush_period_s`` of wall time so a SIGKILL loses at
most that much. With ``all_topics`` discovery keeps running, so topics that
appear later are recorded too.

What the recording did not get is counted per topic (:mod:`force_graph.bag.loss`):
hand-off loss, the readers' DDS SAMPLE_LOST / SAMPLE_REJECTED statuses and gaps
in the ``sequence`` field of the project's messages; it is printed at the end,
stored in ``metadata.yaml`` (custom_data) and shown by ``fgraph bag info``.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

from .. import msgs, names, progress
from ..qos import BEST_EFFORT, KEEP_ALL, RELIABLE, TRANSIENT_LOCAL, VOLATILE, QosProfile
from .layout import BagMetadata
from .loss import LossReport
from .record_queue import QueuedWriter
from .topic_reader import TopicReader
from .writer import BagWriter

if TYPE_CHECKING:
    from ..graph import GraphObserver
    from ..node import Node

#: Python thread switch interval while recording [s] (interpreter default 0.005).
RECORD_SWITCH_INTERVAL_S = 2e-4
#: How often a recording checks for new loss and warns about it [s].
LOSS_WARNING_PERIOD_S = 1.0


def subscription_qos(offered: Sequence[QosProfile]) -> QosProfile:
    """The QoS a recorder requests to match every publisher in ``offered`` (rosbag2's adaptive rule).

    Reliability and durability are the only policies that decide delivery: the
    stricter value only when all publishers offer it. History is keep-all so the
    reader never overwrites a sample before the listener took it.
    """
    best_effort = any(p.reliability == BEST_EFFORT for p in offered)
    latched = bool(offered) and all(p.durability == TRANSIENT_LOCAL for p in offered)
    return QosProfile(
        reliability=BEST_EFFORT if best_effort else RELIABLE,
        durability=TRANSIENT_LOCAL if latched else VOLATILE,
        history=KEEP_ALL,
    )


def is_hidden(topic: str) -> bool:
    """A ROS hidden topic: some name component starts with ``_`` (ros2 ``--include-hidden-topics``)."""
    return any(part.startswith("_") for part in topic.split("/"))


@dataclass
class RecordOptions:
    """Options of ``fgraph bag record`` (names follow ``ros2 bag record``)."""

    output: Path
    """Bag folder to create; its last component is the bag NAME."""
    topics: tuple[str, ...] = ()
    """Topics to record (fully qualified); empty with ``all_topics``."""
    all_topics: bool = False
    """Record every topic that has a publisher, including ones that appear later."""
    include_hidden: bool = False
    """With ``all_topics``, also record hidden topics (a name component starting with ``_``)."""
    compression: str = "zstd"
    """Chunk compression: zstd | lz4 | none."""
    max_bag_size: int | None = None
    """Split to a new file at this size [bytes]; None = never."""
    max_bag_duration_s: float | None = None
    """Split to a new file at this log-time span [s]; None = never."""
    flush_period_s: float = 0.01
    """Close the open chunk after this wall time [s]: bounds what a SIGKILL loses."""
    discovery_period_s: float = 0.1
    """How often discovery is polled for new topics [s] (rosbag2's default); polling
    stops once every named topic is subscribed, and goes on with ``all_topics``."""
    queue_size: int = 1 << 16
    """Capacity of each topic's hand-off queue [messages]."""
    reader_max_samples: int = 1 << 18
    """History limit of each topic's DDS reader [samples]: what may wait in the middleware
    while the writer is behind (262144 = 2.6 s of a 100 kHz flood, 4.4 min of 1 kHz)."""
    close_drain_s: float = 5.0
    """On close, how long each reader may still take what DDS holds [s]; the rest is counted lost."""
    exclude_participants: frozenset = field(default_factory=frozenset)
    """DDS participant GUIDs whose publishers are not recorded (the recorder's own)."""

    def __post_init__(self) -> None:
        self.output = Path(self.output)
        if not self.all_topics and not self.topics:
            raise ValueError("give topics to record, or -a/--all")
        try:  # relative names resolve against "/" as in `ros2 bag record`; bad names are refused
            self.topics = tuple(dict.fromkeys(names.resolve(t) for t in self.topics))
        except names.NameError_ as exc:
            raise ValueError(str(exc)) from None
        for name in ("queue_size", "reader_max_samples"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        for name in ("flush_period_s", "discovery_period_s"):
            value = getattr(self, name)
            if not (0 < value < float("inf")):
                raise ValueError(f"{name} must be a finite number > 0 [s], got {value!r}")


@dataclass
class RecordSummary:
    """What a recording did, printed at the end."""

    metadata: BagMetadata
    """The finalised bag's metadata."""
    received: int
    """Messages handed over by DDS [count]."""
    lost: dict[str, int]
    """Messages received but not stored, per topic [count] (hand-off loss)."""
    blocked_puts: int
    """Hand-offs that found the queue full and waited [count]."""
    max_depth: int
    """Peak depth of any topic's queue [messages]."""
    loss: LossReport = field(default_factory=LossReport)
    """What the recording did not get, per topic (DDS statuses, sequence gaps, hand-off)."""

    def lines(self) -> list[str]:
        """Human summary (stdout at the end of ``fgraph bag record``)."""
        meta = self.metadata
        out = [
            f"recorded {meta.message_count} messages on {len(meta.topics)} topics "
            f"({len(meta.files)} file{'s' * (len(meta.files) != 1)}, {meta.duration_ns / 1e9:.3f} s)",
        ]
        out += [f"  {t.name} [{t.type_name}]: {t.message_count}" for t in meta.topics]
        out.append(f"lost messages: {self.loss.known} known (received {self.received}, "
                   f"queue peak {self.max_depth}, blocked hand-offs {self.blocked_puts})")
        out += [f"  {topic}: lost {t.describe()}" for topic, t in sorted(self.loss.topics.items())]
        return out


class Recorder:
    """Records the topics of ``options`` seen on ``node``'s domain; call :meth:`close` to finalise.

    Discovery is polled by a timer on ``node`` (run ``node.spin()``); the raw
    subscriptions run inline on Cyclone's listener thread and only queue bytes.
    The recorder owns ``node`` from here on: :meth:`close` destroys it.
    """

    def __init__(self, node: "Node", options: RecordOptions, observer: "GraphObserver | None" = None,
                 log: Callable[[str], None] | None = None) -> None:
        from ..graph import GraphObserver

        self.node = node
        self.options = options
        self.log = log or progress.echo
        self.writer = BagWriter(
            options.output,
            compression=options.compression,
            split_size_bytes=options.max_bag_size,
            split_duration_s=options.max_bag_duration_s,
            flush_interval_s=None,
            typestore=msgs.typestore(),
        )
        self.queue = QueuedWriter(self.writer, maxsize=options.queue_size,
                                  flush_period_s=options.flush_period_s).start()
        self.observer = observer if observer is not None else GraphObserver(node.domain_id)
        self._own = {node.participant.guid, self.observer.participant.guid} | set(options.exclude_participants)
        self.subscribed: dict[str, TopicReader] = {}
        """Topic -> its reader, in the order topics were found."""
        self._refused: set[tuple[str, str]] = set()
        self._closed = False
        self._timer = node.create_timer(options.discovery_period_s, self.discover)
        self._reported: dict[str, int] = {}
        self._loss_timer = node.create_timer(LOSS_WARNING_PERIOD_S, self._warn_new_loss)
        self.discover()

    def wanted(self, topic: str) -> bool:
        """Whether ``topic`` is to be recorded under the options."""
        if self.options.topics and topic in self.options.topics:
            return True
        if not self.options.all_topics or not topic.startswith("/"):
            return False
        return self.options.include_hidden or not is_hidden(topic)

    def discover(self) -> list[str]:
        """Subscribe to every wanted topic that now has a publisher; returns the new ones."""
        if self._closed:
            return []
        by_topic: dict[str, list] = {}
        for ep in self.observer.publishers():
            if ep.participant in self._own or ep.topic in self.subscribed or not self.wanted(ep.topic):
                continue
            by_topic.setdefault(ep.topic, []).append(ep)
        new = []
        for topic, eps in by_topic.items():
            types = sorted({e.type for e in eps})
            if len(types) != 1:
                self._refuse(topic, "/".join(types), f"has several types ({', '.join(types)}), not recorded")
                continue
            type_name = types[0]
            try:
                msgs.get(type_name)
            except msgs.UnknownTypeError:
                self._refuse(topic, type_name, f"type {type_name} is unknown here, not recorded")
                continue
            offered = tuple(QosProfile.from_dds(e.qos) for e in eps)
            self.queue.add_topic(topic, type_name, offered)
            reader = TopicReader(self.node, topic, type_name, subscription_qos(offered), self._sink(topic),
                                 max_samples=self.options.reader_max_samples)
            self.subscribed[topic] = reader
            self.node.subscriptions.append(reader)  # announced in ros_discovery_info like any reader
            self.node._announce()
            self.log(f"subscribed to topic '{topic}' [{type_name}] "
                     f"({len(offered)} publisher{'s' * (len(offered) != 1)}, {offered[0].reliability})")
            new.append(topic)
        if not self.options.all_topics and all(t in self.subscribed for t in self.options.topics):
            # every named topic found: stop polling (each poll holds the GIL while it reads
            # discovery data, delaying the listener's receive time stamps)
            self._timer.cancel()
        return new

    def _refuse(self, topic: str, type_name: str, why: str) -> None:
        if (topic, type_name) not in self._refused:
            self._refused.add((topic, type_name))
            self.log(f"warning: topic '{topic}' {why}")

    def _sink(self, topic: str) -> Callable[[bytes, int, int], bool]:
        put = self.queue.put

        def sink(data: bytes, log_ns: int, publish_ns: int) -> bool:  # the topic's reader thread
            return put(topic, data, log_ns, publish_ns)
        return sink

    def _warn_new_loss(self) -> None:
        """While recording: one line per topic whose known loss grew since the last check."""
        for topic, t in sorted(self.loss().topics.items()):
            if t.known > self._reported.get(topic, 0):
                self._reported[topic] = t.known
                self.log(f"warning: '{topic}' lost so far: {t.describe()}")

    def loss(self) -> LossReport:
        """What the recording did not get so far, per subscribed topic."""
        report = LossReport()
        lost = self.queue.stats.lost
        for topic, reader in self.subscribed.items():
            t = report.topic(topic)
            t.dds_sample_lost = reader.loss.dds_sample_lost
            t.dds_sample_rejected = reader.loss.dds_sample_rejected
            t.sequence_gaps = reader.loss.sequence_gaps
            t.sequence_backwards = reader.loss.sequence_backwards
            t.queue = lost.get(topic, 0) + reader.dropped_at_close
        for topic, n in lost.items():  # messages of topics never subscribed (should not happen)
            if topic not in self.subscribed:
                report.topic(topic).queue += n
        return report

    def close(self) -> RecordSummary:
        """End discovery, drain every reader, destroy ``node``, drain the queue, finalise the bag."""
        self._closed = True
        try:
            self.observer.close()
        finally:
            try:
                for reader in self.subscribed.values():
                    reader.stop(self.options.close_drain_s)  # everything DDS delivered is queued or counted
            finally:
                self.node.destroy()
        loss = self.loss()
        meta = self.queue.close(loss=loss.per_topic_known(), custom_data=loss.custom_data())
        stats = self.queue.stats
        loss = self.loss()  # the writer may have refused messages while draining
        return RecordSummary(meta, stats.received, dict(stats.lost), stats.blocked_puts, stats.max_depth, loss)


#: How often the recording's status line is offered a new text [s] (it draws at most this often).
STATUS_PERIOD_S = 0.5


def bag_bytes(folder: Path) -> int:
    """Bytes of the bag's MCAP files on disk so far [bytes]."""
    try:
        return sum(e.stat().st_size for e in os.scandir(folder) if e.name.endswith(".mcap"))
    except OSError:
        return 0


def status_text(recorder: Recorder, clock: Callable[[], float] = time.monotonic) -> Callable[[], str]:
    """The status line of a recording: messages, topics, MB on disk, receive rate, known loss."""
    last = [clock(), 0]

    def text() -> str:
        now, received = clock(), recorder.queue.stats.received
        rate = (received - last[1]) / (now - last[0]) if now > last[0] else 0.0
        last[:] = [now, received]
        return (f"{received} messages on {len(recorder.subscribed)} topics, "
                f"{bag_bytes(recorder.options.output) / 1e6:.1f} MB, {rate:.0f} msg/s, "
                f"lost {recorder.loss().known}")
    return text


def record(options: RecordOptions, *, domain_id: int | None = None, until: Callable[[], bool] | None = None,
           log: Callable[[str], None] | None = None, show_progress: bool = True) -> RecordSummary:
    """Run a recorder node until SIGINT/SIGTERM (or ``until()``); returns the summary.

    With ``show_progress`` a status line on stderr (:mod:`force_graph.progress`: redrawn on a
    terminal, a plain line every few seconds otherwise, off with ``FG_PROGRESS=0``).
    """
    from ..node import Node

    node = Node("bag_recorder", domain_id=domain_id)
    try:
        recorder = Recorder(node, options, log=log)
    except BaseException:
        node.destroy()
        raise
    out = log or progress.echo
    out(f"recording to {options.output}")
    line = None
    if show_progress and progress.enabled():
        line, text = progress.Status("recording"), status_text(recorder)
        node.create_timer(STATUS_PERIOD_S, lambda: line.update(text))
    # the listener thread gets the GIL back within 0.2 ms (default 5 ms) while the writer
    # thread compresses, so receive (log) times stay sub-millisecond
    switch = sys.getswitchinterval()
    sys.setswitchinterval(min(switch, RECORD_SWITCH_INTERVAL_S))
    gc.freeze()  # start-up objects (type stores) out of the collector's reach: shorter pauses
    try:
        node.spin(until=until)
    finally:
        sys.setswitchinterval(switch)
        if line is not None:
            line.update(text)  # the final state, also when stopped before the first status period
            line.close()
        summary = recorder.close()
    return summary


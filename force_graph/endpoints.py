"""A node's endpoints: ``Publisher`` (a DDS writer) and ``Subscription`` (a DDS reader).

A subscription's samples are taken by Cyclone's listener thread (the listener executor, ``inline``),
by the spinning thread of a wait-set executor, or by the owner's polls (``polled``): all through
``Subscription._take``.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Callable

from . import cdr, dds_config, msgs, qos as qos_mod

dds_config.ensure_config()

from cyclonedds._clayer import ddspy_take, ddspy_write  # noqa: E402  (after the config is applied)
from cyclonedds.core import InstanceState, Listener, SampleState, ViewState  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402

if TYPE_CHECKING:
    from .node import Node

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
TAKE_BATCH = 64          # samples taken per reader per wake-up (timers are checked between batches)
LISTENER_BATCH = 256     # samples taken per listener call


def _msg_class(msg_type) -> type:
    return msgs.get(msg_type) if isinstance(msg_type, str) else msg_type


class Publisher:
    """A DDS writer on a ROS topic. ``publish(msg)`` or ``publish_raw(cdr_bytes)``."""

    def __init__(self, node: "Node", msg_type, topic: str, profile: qos_mod.QosProfile):
        self.node = node
        self.msg_type = _msg_class(msg_type)
        self.ros_type = msgs.ros_type_of(self.msg_type)
        self.topic_name = node.resolve_topic(topic)
        self.qos = profile
        self._topic = node._dds_topic(self.msg_type, self.topic_name)
        self.writer = DataWriter(node._writers_parent, self._topic, qos=profile.to_dds(msgs.type_hash(self.ros_type)))
        self.published = 0

    def publish(self, msg) -> None:
        if not isinstance(msg, self.msg_type):
            raise TypeError(f"{self.topic_name} carries {self.ros_type}, not {type(msg).__name__}")
        self.publish_raw(cdr.serialize(msg))  # generated codec: ~10x faster than cyclonedds' own

    def publish_raw(self, cdr: bytes, timestamp_ns: int | None = None) -> None:
        """Write already-serialised CDR (with its 4-byte encapsulation header), e.g. from a bag."""
        if len(cdr) % 4:
            cdr = cdr + b"\0" * (4 - len(cdr) % 4)
        ret = ddspy_write(self.writer._ref, cdr)
        if ret < 0:
            raise RuntimeError(f"write on {self.topic_name} failed ({ret})")
        self.published += 1

    @property
    def matched_count(self) -> int:
        return len(self.writer.get_matched_subscriptions())

    def wait_for_acks(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` until every reliable reader acknowledged what was written (before
        the writer goes: a reader may still be taking the last samples); True when they all did."""
        if not self.matched_count:
            return True
        try:
            return bool(self.writer.wait_for_acks(int(timeout_s * 1e9)))
        except Exception:  # cyclonedds 11 raises AttributeError on its own timeout path
            return False


class Subscription:
    """A DDS reader on a ROS topic; the callback gets the message (or ``(bytes, info)`` if raw)."""

    def __init__(self, node: "Node", msg_type, topic: str, callback: Callable | None, profile: qos_mod.QosProfile,
                 raw: bool = False, inline: bool = False, on_deadline_missed: Callable[[int], None] | None = None,
                 polled: bool = False):
        self.node = node
        self.msg_type = _msg_class(msg_type)
        self.ros_type = msgs.ros_type_of(self.msg_type)
        self.topic_name = node.resolve_topic(topic)
        self.callback = callback
        self.qos = profile
        self.raw = raw
        self.inline = inline
        self.polled = polled  # no callback: the owner calls take_latest() when it wants a value
        self._on_poll: Callable | None = None      # create_input(polled=True): poll() hands samples to it
        self._poll_all = False
        self.received = 0
        self.malformed = 0
        self._queued, self._queued_lock = 0, threading.Lock()    # handed to the executor, callback not run
        self.deadline_missed = 0
        self.on_deadline_missed = on_deadline_missed
        self._topic = node._dds_topic(self.msg_type, self.topic_name)
        executor = node._executor
        self.waitset = executor.waitset and not inline and not polled  # taken by the spinning thread
        # Until the node first spins, the listener takes and queues samples (nothing is lost to a
        # KEEP_LAST history during start-up); then the wait-set takes over (WaitsetExecutor.start).
        live = (self.waitset and executor.live) or polled
        self._listener = Listener(on_requested_deadline_missed=self._on_deadline) if live else \
            Listener(on_data_available=self._on_data, on_requested_deadline_missed=self._on_deadline)
        self.reader = DataReader(node._readers_parent, self._topic, qos=profile.to_dds(msgs.type_hash(self.ros_type)),
                                 listener=self._listener)
        self._ref = self.reader._ref
        if self.waitset:
            executor.attach(self, pending=not live)

    def _listener_off(self) -> None:
        """Wait-set executor from now on: the listener keeps only the deadline callback."""
        self.reader.set_listener(None)
        self._listener = Listener(on_requested_deadline_missed=self._on_deadline)
        self.reader.set_listener(self._listener)

    @staticmethod
    def _take(ref: int, batch: int) -> tuple[int, list]:
        """Take up to ``batch`` samples from reader ``ref``: how many were taken (valid or not) and
        the valid ones as ``(data, info)``, oldest first; ``(0, [])`` if the reader is gone."""
        try:
            samples = ddspy_take(ref, _ANY, batch)
        except Exception:  # entity deleted during shutdown
            return 0, []
        if isinstance(samples, int):
            return 0, []
        return len(samples), [s for s in samples if s[1].valid_data]

    def _on_data(self, reader) -> None:  # Cyclone's listener thread
        if reader is None:  # gone from cyclonedds' registry: deleted during shutdown
            return
        for data, info in self._take(reader._ref, LISTENER_BATCH)[1]:
            self.deliver(data, info)

    def _on_deadline(self, reader, status) -> None:  # Cyclone's listener thread
        """QoS deadline watchdog: no sample within the profile's ``deadline`` (see ``qos.watchdog``)."""
        self.deadline_missed = int(status.total_count)
        self.node.diagnostics.count(f"deadline_missed{self.topic_name}")
        if self.on_deadline_missed is not None:
            self.node._enqueue(self.on_deadline_missed, self.deadline_missed)

    def _decode(self, data: bytes, info):
        """The callback's argument for one sample, or None (malformed CDR counted and dropped)."""
        self.received += 1
        if self.raw:
            return (data, info)
        try:
            item = cdr.deserialize(self.msg_type, data)
        except Exception as exc:  # malformed CDR never takes the node down
            self.malformed += 1
            self.node.diagnostics.count(f"malformed_cdr{self.topic_name}")
            self.node.get_logger().warn(f"dropped malformed {self.ros_type} on {self.topic_name}: {exc}",
                                        throttle_s=1.0)
            return None
        item.sample_info = info
        return item

    def deliver(self, data: bytes, info) -> None:
        """Hand one serialised sample to the callback (malformed CDR is counted and dropped);
        from any thread: it runs on the node's executor (at once if ``inline``)."""
        item = self._decode(data, info)
        if item is None:
            return
        if self.inline:
            self.node._run_callback(self.callback, item)
        else:
            with self._queued_lock:
                self._queued += 1
            self.node._enqueue(self._dispatch, item)

    def _dispatch(self, item) -> None:
        with self._queued_lock:
            self._queued -= 1
        self.node._run_callback(self.callback, item)    # a failing callback reported by its own name

    @property
    def sources(self) -> int:
        """Matched writers plus samples received and not yet handed to the callback: while > 0, a
        sample may still come (a writer that just left may have left samples in the node's queue)."""
        return self.publisher_count + self._queued

    def take_latest(self):
        """Polled subscription: the newest valid sample that arrived since the last call (decoded,
        as the callback would get it), or None.  No wake-up per sample: a status display's view
        of a fast topic (use a KEEP_LAST(1) profile)."""
        valid = self._take(self._ref, TAKE_BATCH)[1]
        self.received += max(len(valid) - 1, 0)  # _decode counts the one it decodes
        return self._decode(*valid[-1]) if valid else None

    def take_new(self) -> list:
        """Polled subscription: every valid sample that arrived since the last call (decoded, oldest
        first; malformed ones counted and dropped) -- what the reader's history kept of them."""
        items = (self._decode(data, info) for data, info in self._take(self._ref, TAKE_BATCH)[1])
        return [m for m in items if m is not None]

    def poll(self) -> int:
        """An input of ``Node.create_input``: polled, hand the newest sample since the last call (or,
        with ``history``, each one, oldest first) to its callback now, and return how many; a
        callback input has had its samples delivered already and returns 0."""
        if self._on_poll is None:
            return 0
        items = self.take_new() if self._poll_all else [m for m in (self.take_latest(),) if m is not None]
        for item in items:
            self._on_poll(item)
        return len(items)

    def _take_and_run(self) -> int:
        """Wait-set executor, spinning thread: take up to TAKE_BATCH samples and run the callback
        on each; returns the number of samples taken (valid or not)."""
        taken, valid = self._take(self._ref, TAKE_BATCH)
        run = self.node._run_callback
        for data, info in valid:
            item = self._decode(data, info)
            if item is not None:
                run(self.callback, item)
        return taken

    @property
    def publisher_count(self) -> int:
        return len(self.reader.get_matched_publications())

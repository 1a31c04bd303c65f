"""The control loop of a controller node: its execution mode, written once (issue 28).

A node builds one :class:`ControlLoop` with its mode and one ``step(stamp_ns, t, item)`` into its pure
law, hands each triggering sample to ``sample(stamp_ns, item)`` and its other inputs to ``input`` and
:class:`Side`.  The loop decides when ``step`` runs and on which clock ``t`` [s] is:

- ``realtime``, ``trigger="sample"``: at once (the sample is the clock, as an ADC's conversion
  interrupt is), polled inputs taken first, t = the node's clock; a timer every ``idle_period``
  calls ``idle(t)`` (a watchdog's look while no sample comes);
- ``realtime``, ``trigger="timer"``: a timer at ``rate`` steps the newest sample (only a new one,
  unless ``repeat``), polled inputs taken first;
- ``lockstep``: every sample once, oldest first, when the inputs it ``need``\\ s are in or it waited
  ``wait_s`` of wall time (:class:`force_graph.lockstep.LockstepAnswers`); t = the sample's stamp.
  A timer loop at ``rate`` steps the samples that cross its 1/rate grid
  (:class:`force_graph.lockstep.Grid`, the two-level contract) and hands the others to ``hold``.

Lockstep inputs keep ``qos.LOCKSTEP_INPUTS`` history (a replay burst loses no sample); a realtime
loop on the wall clock runs the ``paced`` executor (timer) or the wait-set (sample), lockstep the
listener.  ``report`` publishes the loop's rate, timer jitter and input -> output latency.
"""
from __future__ import annotations

from typing import Any, Callable

from force_graph import qos
from force_graph.diagnostics import LoopReport
from force_graph.lockstep import ByStamp, Grid, LockstepAnswers

LOCKSTEP_POLL_S = 0.005
"""Lockstep: how often the loop looks for samples whose wait ran out [s, wall clock]."""


class ControlLoop:
    def __init__(self, node, mode: str, step: Callable[[int, float, Any], None], *, trigger: str = "timer",
                 rate: float = 0.0, wait_s: float = 0.0, hold: Callable[[int, Any], None] | None = None,
                 idle: Callable[[float], None] | None = None, idle_period: float = 0.0, repeat: bool = False,
                 compute_times: bool = False):
        if mode not in ("realtime", "lockstep"):
            raise ValueError(f"mode must be realtime or lockstep, got {mode!r}")
        if trigger not in ("sample", "timer") or (trigger == "timer" and rate <= 0):
            raise ValueError(f"trigger must be 'sample' or 'timer' with a rate > 0, got {trigger!r} at {rate!r}")
        self.node, self.mode, self.trigger, self.rate = node, mode, trigger, rate
        self.lockstep = mode == "lockstep"
        self.step, self.hold, self.idle, self.idle_period, self.repeat = step, hold, idle, idle_period, repeat
        self.qos = qos.LOCKSTEP_INPUTS if self.lockstep else qos.DEFAULT
        self.loop_report, self.timer, self.newest = LoopReport(compute=compute_times), None, -1
        self._polled: list = []
        self._latest: tuple[int, Any] | None = None
        self._stepped: int | None = None
        self.grid = Grid(int(round(1e9 / rate))) if self.lockstep and trigger == "timer" else None
        self.answers = LockstepAnswers(self._answer, wait_s, node.diagnostics, node.get_logger().warn,
                                       newest_only=trigger == "sample" and wait_s == 0) if self.lockstep else None
        for key in ("duplicate_samples", "missed_samples", "lockstep_wait_timeouts"):
            node.diagnostics.count(key, 0)         # listed in either mode
        node.prefer_executor("listener" if self.lockstep or (trigger == "timer" and node.clock.sim) else
                             "waitset" if trigger == "sample" else "paced")

    # ------------------------------------------------------------------ inputs

    def input(self, msg_type, topic: str, callback: Callable, profile=None, *, latest: bool = False):
        """A subscription in the loop's QoS; ``latest``: realtime takes only the newest sample, when
        the loop steps (no wake-up per sample), lockstep every sample."""
        sub = self.node.create_input(msg_type, topic, callback, profile or self.qos,
                                     polled=latest and not self.lockstep)
        if latest and not self.lockstep:
            self._polled.append(sub)
        return sub

    def take_polled(self) -> None:
        for sub in self._polled:
            sub.poll()

    def need(self, name: str, have: Callable[[int, Any], bool], degrade: bool = False, hint: str = "") -> None:
        """Lockstep: a stepped sample waits for ``have(stamp, item)`` (see LockstepAnswers.need)."""
        if self.answers is not None:
            self.answers.need(name, lambda s, x: not x[0] or have(s, x[1]), degrade, hint)

    def arrived(self, name: str | None = None, stamp: int = -1) -> None:
        """An input came in: a lockstep sample waiting for it may be answered now."""
        self.newest = max(self.newest, stamp)
        if self.answers is not None:
            if name is not None:
                self.answers.arrived(name)
            self.answers.poll()

    def time(self, stamp: int) -> float:
        """The loop's time of an input stamped ``stamp`` [ns]: the stamp in lockstep, now otherwise [s]."""
        return stamp * 1e-9 if self.lockstep else self.node.now()

    def plausible(self, stamp: int, ahead_ns: int) -> bool:
        """Lockstep: does ``stamp`` answer a sample we know (at most ``ahead_ns`` past the newest)?"""
        return not self.lockstep or stamp <= self.newest + ahead_ns

    # ------------------------------------------------------------------ the trigger

    def sample(self, stamp: int, item: Any) -> None:
        """A triggering sample stamped ``stamp`` [ns]."""
        self.newest = max(self.newest, stamp)
        if self.lockstep:
            self.answers.add(stamp, (self.grid is None or self.grid.due(stamp), item))
            self.answers.poll()
        elif self.trigger == "sample":
            self.take_polled()
            self.step(stamp, self.node.now(), item)
        else:
            self._latest = (stamp, item)

    def _answer(self, s: int, due_item) -> None:
        due, item = due_item
        if due:
            self.step(s, s * 1e-9, item)
        elif self.hold is not None:
            self.hold(s, item)

    def start(self):
        """The loop's timer (create it after the diagnostics timer): realtime the period or idle look,
        lockstep the look for waits that ran out (only when a sample waits for something)."""
        if not self.lockstep:
            period = 1.0 / self.rate if self.trigger == "timer" else self.idle_period
            self.timer = self.node.create_timer(period, self.tick) if period > 0 else None
        elif self.answers.waits:
            self.timer = self.node.create_timer(LOCKSTEP_POLL_S, lambda: self.answers.poll(timeouts=True))
        return self.timer

    def idle_after(self, delay_s: float) -> None:
        """Realtime sample loop: the next idle look comes ``delay_s`` from now (none while samples flow)."""
        if not self.lockstep and self.timer is not None:
            self.timer.next_in(delay_s)

    def tick(self) -> None:
        """The realtime timer: one period now (also for a test driving the node by hand)."""
        self.take_polled()
        if self.trigger == "sample":
            if self.idle is not None:
                self.idle(self.node.now())
        elif self._latest is not None and (self.repeat or self._latest[0] != self._stepped):
            s, item = self._latest
            self._stepped = s
            self.step(s, self.node.now(), item)

    # ------------------------------------------------------------------ reporting

    def latency(self, source_timestamp_ns: int | None) -> None:
        self.loop_report.latency(source_timestamp_ns)

    def compute_time(self, seconds: float) -> None:
        self.loop_report.compute_time(seconds)

    def report(self, outputs: int) -> None:
        self.loop_report.report(self.node.diagnostics, outputs, None if self.lockstep else self.timer)
        self.node.diagnostics.set("mode", self.mode)


class Side:
    """A side input of the loop's samples (e.g. the joint state of t_k): lockstep, the value stamped
    like each sample, which that sample waits for while anyone publishes it; realtime, the newest
    value.  ``at(stamp)`` returns (value or None, when it came [s]: the stamp in lockstep)."""

    def __init__(self, loop: ControlLoop, name: str, publishers: Callable[[], int]):
        self.loop, self.name = loop, name
        self._values, self._latest = ByStamp(), (None, -float("inf"))
        loop.need(name, lambda s, _: s in self._values or not (publishers() or self._values))

    def put(self, stamp: int, value: Any) -> None:
        """The value stamped ``stamp`` [ns]; None (a refused message) is not kept."""
        if value is None:
            return
        if self.loop.lockstep:
            self._values.put(stamp, value)
        else:
            self._latest = (value, self.loop.node.now())
        self.loop.arrived(None, stamp)

    def at(self, stamp: int) -> tuple[Any, float]:
        return (self._values.pop(stamp), stamp * 1e-9) if self.loop.lockstep else self._latest

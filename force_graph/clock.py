"""Clocks (system and simulated from ``/clock``) and drift-free timers.

A timer keeps absolute deadlines ``t0 + k * period``: lateness never accumulates.
When a callback runs so late that whole periods were missed, those ticks are
skipped and counted as overruns (as rclcpp does). Jitter (actual start minus
deadline) is kept in a ring buffer for p50/p99/max.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

NS = 1_000_000_000


def stamp_to_ns(stamp) -> int:
    """``builtin_interfaces/Time`` -> integer nanoseconds."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp) -> None:
    """Write integer nanoseconds into a ``builtin_interfaces/Time`` in place."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS)


class Clock:
    """Wall-clock time (``system``); timers are scheduled on the monotonic clock."""

    sim = False

    def now_ns(self) -> int:
        return time.time_ns()

    def now(self) -> float:
        return self.now_ns() / NS


class SimClock(Clock):
    """Time from ``rosgraph_msgs/Clock`` messages (``use_sim_time``). Zero until the first one."""

    sim = True

    def __init__(self):
        self._ns = 0
        self._cond = threading.Condition()
        self.received = 0

    def now_ns(self) -> int:
        return self._ns

    def set_ns(self, ns: int) -> None:
        with self._cond:
            self._ns = int(ns)
            self.received += 1
            self._cond.notify_all()

    def wait_until(self, ns: int, timeout: float) -> bool:
        """Block until sim time reaches ``ns`` (wall-clock ``timeout`` in s)."""
        with self._cond:
            return self._cond.wait_for(lambda: self._ns >= ns, timeout)


class TimerStats:
    """Jitter and overrun statistics of one timer."""

    def __init__(self, window: int = 4096):
        self._jitter = np.zeros(window)
        self._n = 0
        self.fired = 0
        self.overruns = 0       # ticks skipped because a callback (or the host) was late
        self.max_callback_s = 0.0

    def record(self, jitter_s: float, callback_s: float) -> None:
        self._jitter[self._n % self._jitter.size] = jitter_s
        self._n += 1
        self.fired += 1
        self.max_callback_s = max(self.max_callback_s, callback_s)

    def jitter(self) -> np.ndarray:
        return self._jitter[: min(self._n, self._jitter.size)].copy()

    def summary(self) -> dict:
        j = self.jitter()
        p50, p99, mx = (np.percentile(j, 50), np.percentile(j, 99), j.max()) if j.size else (0.0, 0.0, 0.0)
        return {"fired": self.fired, "overruns": self.overruns, "jitter_p50_s": float(p50),
                "jitter_p99_s": float(p99), "jitter_max_s": float(mx),
                "max_callback_s": self.max_callback_s}


class Timer:
    """A periodic callback on a node's clock (``steady``: on the monotonic clock whatever the node's
    clock, like rclcpp's steady-clock timers). Created with ``Node.create_timer``."""

    def __init__(self, period_s: float, callback: Callable[[], None], clock: Clock, steady: bool = False):
        if not period_s > 0:
            raise ValueError(f"timer period must be > 0 s, got {period_s}")
        self.period_ns = int(round(period_s * NS))
        self.callback = callback
        self.clock = clock
        self.sim = clock.sim and not steady   # steady: on the monotonic clock even under use_sim_time
        self.stats = TimerStats()
        self.cancelled = False
        self._next = None  # deadline, ns on the scheduling time base
        self._override = None  # next_in(): the next deadline, set by the callback
        self._firing = False
        self.reset()

    def _base_ns(self) -> int:
        return self.clock.now_ns() if self.sim else time.monotonic_ns()

    def reset(self) -> None:
        now = self._base_ns()
        self._next = now + self.period_ns if (not self.sim or now > 0) else None

    def cancel(self) -> None:
        self.cancelled = True

    def next_in(self, delay_s: float) -> None:
        """The next deadline ``delay_s`` [s] from now instead of one period after the current one:
        an event-timed loop (called from the callback) or a watchdog pushed back by each event
        (called from elsewhere).  Later deadlines follow on the period from there."""
        at = self._base_ns() + max(0, int(delay_s * NS))
        if self._firing:
            self._override = at
        else:
            self._next = at

    def restart(self) -> None:
        """Run again, first one period from now (a cancelled timer as a re-armable one-shot)."""
        self.cancelled = False
        self.reset()

    @property
    def period(self) -> float:
        return self.period_ns / NS

    def time_until_due(self) -> float | None:
        """Seconds until the next deadline on the monotonic clock; None for sim-time timers."""
        if self.cancelled or self.sim:
            return None
        return (self._next - time.monotonic_ns()) / NS

    def due(self) -> bool:
        if self.cancelled:
            return False
        now = self._base_ns()
        if self._next is None:  # sim clock had not started when the timer was made
            if now > 0:
                self._next = now + self.period_ns
            return False
        return now >= self._next

    def fire(self) -> None:
        """Run the callback for the current deadline and advance to the next one."""
        start = self._base_ns()
        jitter = (start - self._next) / NS
        t0 = time.perf_counter()
        self._firing = True
        try:
            self.callback()
        finally:
            self._firing = False
            self.stats.record(jitter, time.perf_counter() - t0)
            if self._override is not None:            # next_in(): the callback set the next deadline
                self._next, self._override = self._override, None
            else:
                self._advance()

    def _advance(self) -> None:
        self._next += self.period_ns
        now = self._base_ns()
        if now >= self._next:  # whole periods missed: skip them, count them
            missed = (now - self._next) // self.period_ns + 1
            self.stats.overruns += int(missed)
            self._next += int(missed) * self.period_ns

"""sim_plant's stepping: plant time t_k = epoch + k T and the rule that steps it, one object per mode.

- :class:`LockstepStepping`: the graph's clock master.  Once a controller is matched it publishes the
  state at t_k (sim time from 0) and steps when the command stamped t_k arrives, or with 0 V after
  ``lockstep_timeout`` of wall time (counted); any other stamp is refused (counted).
- :class:`RealtimeStepping`: a timer tick per control period catches plant time up to wall time with
  the latest command, waiting up to ``answer_wait`` periods for the controller's answer to the newest
  state; periods stepped without it are deadline misses.  The node runs the ``paced`` executor (one
  wake-up per period, samples taken right before a timer): a waiting tick looks for the answer
  ``WAIT_LOOKS`` times over the wait, so only a wait costs wake-ups.

Both get the plant's ``advance(u)`` (one control period with volts u) and ``publish(t_ns)`` (the
state at t_ns on every topic) from the node; ``command(stamp_ns, volts)`` hands them a command
(``volts()`` converts it, counting a refusal, only when it is used).
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from force_graph import scheduling
from sim_plant.build import answers, catch_up, command_fresh, deadline_misses

MAX_CATCHUP = 25  # most control periods stepped in one timer tick to catch up with wall time
WAIT_LOOKS = 4    # a waiting tick looks for its answer this many times over answer_wait


class Stepping:
    """Plant time and the two node callbacks; ``timer``: the period timer (realtime) or None."""

    def __init__(self, period: float, advance: Callable[[np.ndarray], None], publish: Callable[[int], None],
                 diagnostics):
        self.period, self.period_ns = period, int(round(period * 1e9))
        self.k, self.epoch_ns, self.t_wall0, self.anchor, self.timer = 0, 0, None, None, None
        self._advance, self._publish, self.diag = advance, publish, diagnostics
        self.since: float | None = None      # when the latest state went out [s, monotonic]

    @property
    def t_ns(self) -> int:
        """t_k, the newest state published [ns]."""
        return self.epoch_ns + self.k * self.period_ns

    def begin(self) -> None:
        self.t_wall0 = self.anchor = time.monotonic()
        self.publish()

    def publish(self) -> None:
        self._publish(self.t_ns)
        self.since = time.monotonic()

    def step(self, u: np.ndarray) -> None:
        self._advance(u)
        self.k += 1
        self.diag.count("steps")
        self.publish()


class LockstepStepping(Stepping):
    mode, lockstep, executor = "lockstep", True, "listener"

    def __init__(self, node, period, advance, publish, timeout_s: float, started: Callable[[], bool], zero):
        super().__init__(period, advance, publish, node.diagnostics)
        self.timeout_s, self.started, self.zero = timeout_s, started, zero
        node.create_timer(min(0.01, timeout_s / 4), self._poll)

    def command(self, stamp: int, volts: Callable[[], np.ndarray]) -> None:
        if self.since is None or stamp != self.t_ns:
            self.diag.count("rejected_stamp")            # late (after a timeout), duplicate or foreign
        else:
            self.step(volts())

    def _poll(self) -> None:
        """Start once a controller is matched; apply zero volts after a timeout."""
        if self.since is None:
            if self.started():
                self.begin()
        elif time.monotonic() - self.since > self.timeout_s:
            self.diag.count("lockstep_timeouts")
            self.step(self.zero)
        else:                                              # the answer to t_k steps the plant
            self.diag.waiting("actuator_command", self.t_ns)


class RealtimeStepping(Stepping):
    mode, lockstep, executor = "realtime", False, "paced"

    def __init__(self, node, period, advance, publish, answer_wait: float, cmd_timeout_ns: int, zero):
        """Start plant time now, then the period timer (its first deadline one period later) and, with
        ``answer_wait`` > 0 [periods], the one-shot wait timer.  A real-time process freezes its
        start-up heap first (as the node's first spin would, after plant time had begun)."""
        super().__init__(period, advance, publish, node.diagnostics)
        self.cmd_timeout_ns, self.zero, self.latest = cmd_timeout_ns, zero, None
        if node.scheduling != scheduling.NORMAL:
            scheduling.freeze_heap()               # once per process: the first spin then skips it
        self.epoch_ns = time.time_ns()
        self.begin()
        self.timer = node.create_timer(period, self._tick)
        self._wait_s, self._wait_until, self._wait_timer = answer_wait * period, None, None
        if answer_wait > 0:
            self._wait_timer = node.create_timer(self._wait_s / WAIT_LOOKS, self._look_again)
            self._wait_timer.cancel()

    def command(self, stamp: int, volts: Callable[[], np.ndarray]) -> None:
        """A new latest command: the answer a waiting tick waits for steps it now."""
        self.latest = (stamp, volts())
        if self._wait_until is not None and answers((stamp, None), self.t_ns):
            self._step_now()

    def _tick(self) -> None:
        """Period tick: step now, or -- when a controller's answer to the newest state is not in yet --
        wait up to ``answer_wait`` for it (``command`` or ``_look_again`` steps)."""
        if self._wait_until is not None:                  # a wait that ran into this tick
            self._step_now()
        if self._wait_timer is not None and self._answer_pending():
            self._wait_until = time.monotonic() + self._wait_s
            self._wait_timer.restart()
        else:
            self._step_now()

    def _answer_pending(self) -> bool:
        """A period is due and the latest command is fresh but does not answer the newest state."""
        t_ref = self.t_ns
        due = catch_up(time.monotonic() - self.anchor, self.period, self.k, MAX_CATCHUP)[0] > 0
        return due and not answers(self.latest, t_ref) and command_fresh(self.latest, t_ref, self.cmd_timeout_ns)

    def _look_again(self) -> None:
        """While waiting (the commands taken just before this ran step it if the answer came): step
        with the latest once the wait is over."""
        if self._wait_until is None:
            self._wait_timer.cancel()
        elif time.monotonic() >= self._wait_until:
            self._step_now()

    def _step_now(self) -> None:
        """Catch plant time up to wall time, stepping with the latest fresh command (``command_fresh``:
        judged against the newest state published before this tick)."""
        self._wait_until = None
        if self._wait_timer is not None:
            self._wait_timer.cancel()
        t_ref = self.t_ns
        fresh = command_fresh(self.latest, t_ref, self.cmd_timeout_ns)
        lag, late, dropped = catch_up(time.monotonic() - self.anchor, self.period, self.k, MAX_CATCHUP)
        self.diag.count("overruns", late)                          # periods stepped late
        if dropped:                                                # too far behind: plant time slips
            self.diag.count("dropped_periods", dropped)
            self.anchor += dropped * self.period
            self.epoch_ns += dropped * self.period_ns
        self.diag.count("stale_command_periods", 0 if fresh else lag)
        self.diag.count("late_command_periods", deadline_misses(self.latest, t_ref, lag))
        u = self.latest[1] if fresh else self.zero
        for _ in range(lag):
            self.step(u)
        self.timer.next_in(self.anchor + (self.k + 1) * self.period - time.monotonic())


STEPPINGS = {"lockstep": LockstepStepping, "realtime": RealtimeStepping}


def make_stepping(node, p, advance, publish, zero, started: Callable[[], bool]) -> Stepping:
    """The stepping of ``p.mode`` with the node's parameters ``p`` (``started()``: lockstep, is a
    controller matched?)."""
    if p.mode == "lockstep":
        return LockstepStepping(node, p.control_period, advance, publish, p.lockstep_timeout, started, zero)
    cmd_timeout_ns = int(round((p.command_timeout or 3 * p.control_period) * 1e9))
    return RealtimeStepping(node, p.control_period, advance, publish, p.answer_wait, cmd_timeout_ns, zero)

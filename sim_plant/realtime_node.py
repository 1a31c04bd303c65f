"""sim_plant's realtime stepping (a mixin of SimPlantNode): a timer tick per control period catches
plant time up to wall time with the latest command, waiting up to ``answer_wait`` periods for the
controller's answer to the newest state; periods stepped without it are deadline misses.  The node
runs the ``paced`` executor (one wake-up per period, samples taken right before a timer): a waiting
tick looks for the answer ``WAIT_LOOKS`` times over the wait, so only a wait costs wake-ups."""
from __future__ import annotations

import time

from force_graph import scheduling
from sim_plant.build import answers, catch_up, command_fresh, deadline_misses

MAX_CATCHUP = 25  # most control periods stepped in one timer tick to catch up with wall time
WAIT_LOOKS = 4    # a waiting tick looks for its answer this many times over answer_wait


class RealtimeStepping:
    """Needs from the node: period, period_ns, k, epoch_ns, _anchor, _latest, cmd_timeout_ns,
    _zero, scheduling, diagnostics, create_timer, _start() and _advance(u)."""

    def start_realtime(self, answer_wait: float) -> None:
        """Start plant time now, then the period timer (its first deadline one period later) and,
        with ``answer_wait`` > 0 [periods], the one-shot wait timer.  A real-time process freezes
        its start-up heap first (as the node's first spin would, after plant time had begun)."""
        if self.scheduling != scheduling.NORMAL:
            scheduling.freeze_heap()               # once per process: the first spin then skips it
        self._start()
        self.period_timer = self.create_timer(self.period, self._tick)
        self._wait_s, self._wait_until, self._wait_timer = answer_wait * self.period, None, None
        if answer_wait > 0:
            self._wait_timer = self.create_timer(self._wait_s / WAIT_LOOKS, self._look_again)
            self._wait_timer.cancel()

    def command_arrived(self, stamp: int) -> None:
        """A new latest command: the answer a waiting tick waits for steps it now."""
        if self._wait_until is not None and answers((stamp, None), self._t_newest_ns):
            self._step_now()

    def _tick(self) -> None:
        """Realtime period tick: step now, or -- when a controller's answer to the newest state is
        not in yet -- wait up to ``answer_wait`` for it (``command_arrived`` or ``_look_again`` steps)."""
        if self._wait_until is not None:                  # a wait that ran into this tick
            self._step_now()
        if self._wait_timer is not None and self._answer_pending():
            self._wait_until = time.monotonic() + self._wait_s
            self._wait_timer.restart()
        else:
            self._step_now()

    @property
    def _t_newest_ns(self) -> int:
        """Stamp of the newest state published, t_k [ns]."""
        return self.epoch_ns + self.k * self.period_ns

    def _answer_pending(self) -> bool:
        """A period is due and the latest command is fresh but does not answer the newest state."""
        t_ref = self._t_newest_ns
        due = catch_up(time.monotonic() - self._anchor, self.period, self.k, MAX_CATCHUP)[0] > 0
        return due and not answers(self._latest, t_ref) and command_fresh(self._latest, t_ref, self.cmd_timeout_ns)

    def _look_again(self) -> None:
        """While waiting (the commands taken just before this ran step it if the answer came):
        step with the latest once the wait is over."""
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
        t_ref = self._t_newest_ns
        fresh = command_fresh(self._latest, t_ref, self.cmd_timeout_ns)
        lag, late, dropped = catch_up(time.monotonic() - self._anchor, self.period, self.k, MAX_CATCHUP)
        self.diagnostics.count("overruns", late)                   # periods stepped late
        if dropped:                                                # too far behind: plant time slips
            self.diagnostics.count("dropped_periods", dropped)
            self._anchor += dropped * self.period
            self.epoch_ns += dropped * self.period_ns
        self.diagnostics.count("stale_command_periods", 0 if fresh else lag)
        self.diagnostics.count("late_command_periods", deadline_misses(self._latest, t_ref, lag))
        u = self._latest[1] if fresh else self._zero
        for _ in range(lag):
            self._advance(u)
        # the next tick when the next period falls due -- at once if stepping ran past it: a timer
        # that skipped the passed deadline would make the next tick step two periods, which runs
        # past the next deadline again (a cascade of double steps, each one a deadline miss)
        self.period_timer.next_in(self._anchor + (self.k + 1) * self.period - time.monotonic())


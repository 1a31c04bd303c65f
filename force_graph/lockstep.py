"""Lockstep answering: one answer per stamped state sample, exactly once, oldest first.

In lockstep (``sim_plant mode:=lockstep``) the plant waits for the answer to its sample t_k before
it steps, so a controller must answer every sample once, in order, and only when the inputs that
sample needs are in -- otherwise the run depends on process timing.  :class:`LockstepAnswers`
holds the pending samples; each input a sample needs is declared with ``need(name, have)``
(``have(stamp, item)``: is that input in for this sample?).  A sample that waited ``wait_s`` of
wall time is answered anyway, counted once as ``lockstep_wait_timeouts`` and logged (at most once
a second per input); an input declared ``degrade=True`` that caused such a timeout is then not
waited for until it ``arrived`` again.  A sample stamped at or before the last one answered is a
duplicate: dropped, counted.  With ``newest_only`` (default: ``wait_s == 0``; sample-triggered
against a realtime producer) only the newest pending sample is answered; older ones are stale and
counted as ``missed_samples``.
"""
from __future__ import annotations

import time
from typing import Any, Callable


class LockstepAnswers:
    def __init__(self, answer: Callable[[int, Any], None], wait_s: float, diagnostics=None,
                 log: Callable[[str, float], None] | None = None, newest_only: bool | None = None):
        self.answer, self.wait_s, self._log = answer, wait_s, log
        self.newest_only = wait_s == 0 if newest_only is None else newest_only
        self._needs: dict[str, tuple[Callable[[int, Any], bool], bool, str]] = {}
        self._degraded: set[str] = set()
        self._pending: dict[int, tuple[Any, float]] = {}
        self.last_answered: int | None = None
        self._diag = diagnostics
        if diagnostics is not None:
            for key in ("duplicate_samples", "missed_samples", "lockstep_wait_timeouts"):
                diagnostics.count(key, 0)

    def need(self, name: str, have: Callable[[int, Any], bool], degrade: bool = False, hint: str = "") -> None:
        """Declare an input each sample waits for; ``have(stamp, item)`` tells whether it is in
        (``hint``: what the timeout's log line adds, e.g. which setting to check)."""
        self._needs[name] = (have, degrade, hint)

    @property
    def waits(self) -> bool:
        """Does any sample wait for an input (else every sample is answered when it comes)?"""
        return bool(self._needs)

    def arrived(self, name: str) -> None:
        """Input ``name`` arrived: wait for it again if a timeout had stopped that."""
        self._degraded.discard(name)

    def missing(self, stamp_ns: int, item: Any = None) -> set[str]:
        """The inputs sample ``stamp_ns`` (``item``) still waits for."""
        return {n for n, (have, _, _) in self._needs.items() if n not in self._degraded and not have(stamp_ns, item)}

    def _count(self, key: str) -> None:
        if self._diag is not None:
            self._diag.count(key)

    def add(self, stamp_ns: int, item: Any) -> None:
        """A new state sample (answered by a later ``poll``)."""
        if (self.last_answered is not None and stamp_ns <= self.last_answered) or stamp_ns in self._pending:
            self._count("duplicate_samples")
            return
        self._pending[stamp_ns] = (item, time.monotonic())

    @property
    def pending(self) -> int:
        return len(self._pending)

    def poll(self, timeouts: bool = False) -> int:
        """Answer every ready sample, oldest first; with ``timeouts`` also the ones that waited
        ``wait_s``.  Returns how many were answered."""
        if self.newest_only and len(self._pending) > 1:
            for s in sorted(self._pending)[:-1]:
                del self._pending[s]
                self._count("missed_samples")
        done = 0
        while self._pending:
            s = min(self._pending)
            item, t_added = self._pending[s]
            missing = self.missing(s, item)
            late = timeouts and time.monotonic() - t_added > self.wait_s
            if missing and not late:
                if self._diag is not None:
                    self._diag.waiting(", ".join(sorted(missing)), s)
                break
            if missing:
                self._count("lockstep_wait_timeouts")
            for name in sorted(missing):
                _, degrade, hint = self._needs[name]
                if degrade:
                    self._degraded.add(name)
                if self._log is not None:
                    self._log(f"t={s * 1e-9:.4f} s: no {name} after {self.wait_s:g} s, " +
                              ("answering without waiting until it returns" if degrade else "using the latest")
                              + (f" ({hint})" if hint else ""), 0.0 if degrade else 1.0)
            del self._pending[s]
            self.last_answered = s
            self.answer(s, item)
            done += 1
        if not self._pending and self._diag is not None:
            self._diag.waiting(None)
        return done


class ByStamp:
    """Side inputs of lockstep samples by stamp (e.g. the joint state of t_k): ``pop(s)`` returns
    the value of s (or None) and forgets everything up to s -- samples only move forward."""

    def __init__(self):
        self._values: dict[int, Any] = {}
        self.newest = -1

    def put(self, stamp_ns: int, value: Any) -> None:
        self._values[stamp_ns] = value
        self.newest = max(self.newest, stamp_ns)

    def __contains__(self, stamp_ns: int) -> bool:
        return stamp_ns in self._values

    def __len__(self) -> int:
        return len(self._values)

    def __bool__(self) -> bool:
        return bool(self._values)

    def pop(self, stamp_ns: int) -> Any:
        value = self._values.pop(stamp_ns, None)
        self._values = {k: v for k, v in self._values.items() if k > stamp_ns}
        return value


class Grid:
    """Which samples a level at ``period_ns`` acts on: the first, and t_k with
    floor(t_k / period) > floor(t_(k-1) / period) (the two-level contract, opspace_controller.lockstep)."""

    def __init__(self, period_ns: int):
        if period_ns <= 0:
            raise ValueError("period_ns must be > 0")
        self.period_ns = int(period_ns)
        self._last: int | None = None
        self.latest_due: int | None = None
        """Stamp of the latest sample that crossed the grid [ns]."""

    def due(self, stamp: int) -> bool:
        """Feed the next sample stamp; True when the level acts on it."""
        d = self._last is None or stamp // self.period_ns > self._last // self.period_ns
        self._last = stamp
        if d:
            self.latest_due = stamp
        return d

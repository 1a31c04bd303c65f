"""The lockstep contract of the two-level graph (pure bookkeeping, times in integer ns).

Every node sees the same /joint_states stamps t_0, t_1, ... (sim_plant lockstep).  A level running
at rate r acts on the samples that cross its grid: the first sample, and t_k with
floor(t_k r) > floor(t_{k-1} r) (:class:`force_graph.lockstep.Grid`).  dynamics_coefficients publishes coefficients
stamped with such a sample; opspace_controller, applying the same rule with the coefficient rate,
knows the stamp it must use at t_k and waits for it.  Wrenches arrive in acquisition order, so
the latest wrench acquired <= t_k - D is final as soon as one acquired after t_k - D has arrived
(:class:`WrenchBuffer`).  With these rules every input of the servo at t_k is a function of the
plant's samples only: the graph is deterministic.
"""
from __future__ import annotations

import bisect


class WrenchBuffer:
    """Wrenches by acquisition stamp [ns], with the deterministic pick of the lockstep contract."""

    def __init__(self, keep: int = 512):
        """``keep``: at most this many wrenches kept (the oldest go first)."""
        self.stamps: list[int] = []
        self.items: list = []
        self.keep = keep

    def add(self, stamp: int, item) -> bool:
        """Append (False, not stored, when out of order)."""
        if self.stamps and stamp <= self.stamps[-1]:
            return False
        self.stamps.append(stamp)
        self.items.append(item)
        if len(self.stamps) > self.keep:
            del self.stamps[:-self.keep], self.items[:-self.keep]
        return True

    def ready(self, t: int, delay: int) -> bool:
        """A wrench acquired after t - delay has arrived: nothing acquired at or before it is still due."""
        return bool(self.stamps) and self.stamps[-1] > t - delay

    def pick(self, t: int, delay: int):
        """(stamp, item) of the latest wrench acquired <= t - delay, or None."""
        i = bisect.bisect_right(self.stamps, t - delay)
        return None if i == 0 else (self.stamps[i - 1], self.items[i - 1])

    def forget_before(self, t: int) -> None:
        """Drop the wrenches no pick at or after ``t`` [ns] can return (the latest <= t stays)."""
        i = bisect.bisect_right(self.stamps, t) - 1
        if i > 0:
            del self.stamps[:i], self.items[:i]

    def latest(self):
        return (self.stamps[-1], self.items[-1]) if self.stamps else None

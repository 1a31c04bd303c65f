"""Whole-period delays: what a node or a law repeats when a value must act n periods late."""
from __future__ import annotations

from collections import deque
from typing import Any


class PeriodDelay:
    """n whole periods of delay (transport, computation): ``delay(x)`` returns the value passed n
    calls earlier, ``initial`` for the first n calls; n = 0 passes ``x`` through.  Values are kept,
    not copied."""

    def __init__(self, n: int, initial: Any):
        if int(n) != n or n < 0:
            raise ValueError(f"a period delay is a whole number of periods >= 0, got {n!r}")
        self.n, self._initial = int(n), initial
        self.reset()

    def reset(self) -> None:
        """Forget what was passed: the next n calls return ``initial`` again."""
        self._fifo = deque([self._initial] * self.n)

    def __call__(self, x):
        if not self.n:
            return x
        self._fifo.append(x)
        return self._fifo.popleft()

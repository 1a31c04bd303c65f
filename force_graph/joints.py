"""Vectors by joint name: what every node does with JointState-like messages, once.

A message carries ``name`` (possibly empty: the receiver's own joint order) and one or more
value arrays.  :class:`JointOrder` puts the values into the node's joint order and says why a
message cannot be used -- wrong length, unknown or duplicate names, a non-finite value, or a value
outside the physical range the receiver declares (e.g. a sensor's output range) -- and counts each
refusal in the node's diagnostics as ``rejected_<reason>`` (``<prefix>_<reason>`` if a prefix is
given).  A refused message changes no state of the caller: it gets ``None``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

REASONS = ("length", "names", "nonfinite", "range")


class JointOrder:
    """Reorder joint-indexed values into ``names`` (the node's order), refusing unusable ones."""

    def __init__(self, names: Sequence[str], diagnostics=None, prefix: str = "rejected"):
        names = list(names)
        if not names or len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
            raise ValueError(f"joint names must be unique non-empty strings, got {names!r}")
        self.names = names
        self.n = len(names)
        self._index = {n: i for i, n in enumerate(names)}
        self._diag = diagnostics
        self._prefix = prefix
        self._names_seen, self._perm = None, None   # the last message's names and their permutation
        if diagnostics is not None:
            for r in REASONS:
                diagnostics.count(f"{prefix}_{r}", 0)

    def check(self, names: Sequence[str], values, limit: float | None = None) -> tuple[str | None, np.ndarray | None]:
        """(None, values in our order) or (reason, None); ``limit``: refuse |value| > limit.
        The common case -- the same names as the last message, every value finite and in range --
        costs one reduction and one cached permutation (a 500 Hz loop calls this per message)."""
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.size != self.n or (len(names) and len(names) != self.n):
            return "length", None
        peak = np.abs(v).max()                  # NaN propagates: it fails both comparisons below
        if not (peak <= limit if limit is not None else peak < np.inf):
            return ("range" if limit is not None and np.isfinite(v).all() else "nonfinite"), None
        if len(names):
            if names != self._names_seen:
                self._names_seen, self._perm = list(names), self._permutation(names)
            if self._perm is False:
                return "names", None
            if self._perm is not None:
                v = v[self._perm]
        return None, v

    def _permutation(self, names: Sequence[str]):
        """Index array taking a message in ``names`` order into ours; None for our own order, False
        for unknown or duplicate names."""
        idx = [self._index.get(x, -1) for x in names]
        if -1 in idx or len(set(idx)) != self.n:
            return False
        if idx == list(range(self.n)):
            return None
        perm = np.empty(self.n, dtype=np.intp)
        perm[idx] = np.arange(self.n)
        return perm

    def select(self, names: Sequence[str], values) -> tuple[str | None, np.ndarray | None]:
        """(None, our joints' values) picked by name from a message that may carry more joints (a
        gripper's, another arm's), or (reason, None): a joint of ours missing ("names"), no names and
        not exactly our joints ("length"), a non-finite value of ours ("nonfinite").  Not counted."""
        if not len(names):
            return self.check(names, values)
        if len(names) != len(values):
            return "length", None
        where = {n: i for i, n in enumerate(names)}
        if len(where) != len(names) or any(n not in where for n in self.names):
            return "names", None
        v = np.asarray([values[where[n]] for n in self.names], dtype=float)
        return (None, v) if np.isfinite(v).all() else ("nonfinite", None)

    def take(self, names: Sequence[str], values, limit: float | None = None, clip=None) -> np.ndarray | None:
        """Values in our order, or None with the refusal counted; ``clip`` (per joint or scalar):
        saturate |value| there, counted as ``saturated_commands``."""
        reason, v = self.check(names, values, limit)
        if reason is not None and self._diag is not None:
            self._diag.count(f"{self._prefix}_{reason}")
        if v is not None and clip is not None and (np.abs(v) > clip).any():
            if self._diag is not None:
                self._diag.count("saturated_commands")
            v = np.clip(v, -np.asarray(clip), np.asarray(clip))
        return v

    def rejected(self) -> int:
        """Messages refused so far (all reasons)."""
        if self._diag is None:
            return 0
        return sum(self._diag.counters[f"{self._prefix}_{r}"] for r in REASONS)

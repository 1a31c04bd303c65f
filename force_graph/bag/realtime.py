"""Opt-in real-time scheduling for ``fgraph bag record|play --realtime``.

On a loaded machine the kernel's fair scheduler can wake a sleeping player or
a recorder's receive thread several milliseconds late, which shows up directly
in replay timing and in recorded receive times. ``SCHED_RR`` at a low
real-time priority removes that; threads started afterwards (Cyclone's receive
threads, the bag writer and prefetch threads) inherit it, so call this before
the DDS participant is created. Needs root or CAP_SYS_NICE; without them the
process stays on the normal scheduler and says so.
"""

from __future__ import annotations

import os

#: SCHED_RR priority used (1..99; low, so kernel threads and real control loops stay above).
RT_PRIORITY = 10


def enable_realtime(priority: int = RT_PRIORITY) -> str:
    """Put the calling thread (and threads it starts later) on SCHED_RR; returns a one-line status."""
    if not 1 <= priority <= 99:
        raise ValueError(f"real-time priority must be in 1..99, got {priority}")
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(priority))
    except (PermissionError, OSError, AttributeError) as exc:
        reason = getattr(exc, "strerror", None) or type(exc).__name__
        return f"warning: real-time scheduling not available ({reason}); using the normal scheduler"
    return f"real-time scheduling: SCHED_RR priority {priority}"

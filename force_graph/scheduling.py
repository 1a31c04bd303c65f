"""Real-time scheduling of a node's process: Linux ``SCHED_FIFO`` at a given priority.

A digital servo on a shared computer holds its period only if the loop runs the moment its sample
arrives, ahead of logging and other best-effort work; on Linux that is the ``SCHED_FIFO`` class
(ros2_control's controller manager does the same with its ``thread_priority``).  Every node has the
builtin parameter ``realtime_priority`` (1-99; 0, the default, leaves the normal scheduler).
It is applied to every thread the process has when the node is built (Cyclone's receive threads
included); threads started later inherit it from their creator.  Without the privilege
(``CAP_SYS_NICE`` or an rtprio limit) the node warns once and runs on the normal scheduler:
``apply`` returns what it got, the node reports it as the diagnostics value ``scheduling``.
The kernel's RT throttling (``/proc/sys/kernel/sched_rt_runtime_us``, 95 % by default) keeps a
runaway FIFO thread from locking the machine.
"""
from __future__ import annotations

import gc
import os

MAX_PRIORITY = 99
NORMAL = "SCHED_OTHER"


def _threads() -> list[int]:
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:                      # no procfs: the calling thread only
        return [0]


def apply(priority: int) -> tuple[bool, str]:
    """Put this process's threads in ``SCHED_FIFO`` at ``priority`` (0: leave them as they are).
    Returns (granted, what the process runs with, e.g. ``'SCHED_FIFO 60'`` or the refusal)."""
    if not 0 <= priority <= MAX_PRIORITY:
        raise ValueError(f"realtime_priority must be 0 (normal scheduler) or 1..{MAX_PRIORITY}, got {priority}")
    if priority == 0:
        return True, NORMAL
    if not hasattr(os, "sched_setscheduler"):
        return False, f"{NORMAL} (SCHED_FIFO {priority} refused: not on this platform)"
    param = os.sched_param(priority)
    for tid in _threads():
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, param)
        except ProcessLookupError:       # a thread that ended meanwhile
            continue
        except PermissionError as exc:
            for done in _threads():      # all or nothing: no half-real-time process
                try:
                    os.sched_setscheduler(done, os.SCHED_OTHER, os.sched_param(0))
                except OSError:
                    pass
            return False, (f"{NORMAL} (SCHED_FIFO {priority} refused: {exc.strerror}; "
                           "needs CAP_SYS_NICE or an rtprio limit)")
    return True, f"SCHED_FIFO {priority}"


def freeze_heap() -> None:
    """Once per process: collect, then move every object alive to the collector's permanent
    generation (``gc.freeze``): a real-time loop built at start-up no longer pays for scanning its
    models, types and buffers in each full collection (milliseconds for a node with Pinocchio and
    Cyclone loaded); objects made later are collected as usual."""
    global _frozen
    if not _frozen:
        gc.collect()
        gc.freeze()
        _frozen = True


_frozen = False

"""Child processes of a ``launch.Graph`` end with their parent, even when it is SIGKILLed.

``Graph`` starts every node in its own session (so a Ctrl-C in the terminal reaches the parent only
and the parent stops its children in order); a parent killed outright (SIGKILL, an OOM kill, a CI
timeout) would leave them running on the DDS domain, where they feed the next test that picks the
same domain id.  Graph puts its pid in ``FG_PARENT_PID``; a child calls :func:`die_with_parent`
first thing, which asks Linux to send it SIGTERM when the parent dies (prctl PR_SET_PDEATHSIG),
and ends at once if the parent is already gone.  Elsewhere, and without the variable, it does nothing.
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys

ENV = "FG_PARENT_PID"
PR_SET_PDEATHSIG = 1


def die_with_parent() -> bool:
    """Arrange SIGTERM on the parent's death; True if armed."""
    pid = os.environ.get(ENV, "")
    if not pid.isdigit() or not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != int(pid):                     # the parent died before we armed
        os.kill(os.getpid(), signal.SIGTERM)
    return True

"""CPU time of a process from Linux ``/proc`` (the benches' one reader)."""
from __future__ import annotations

import os

_TCK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int, default: float | None = None) -> float:
    """User + system CPU time of process ``pid`` [s] (``/proc/PID/stat`` fields 14 and 15); ``default``
    if the process is gone (None: the OSError propagates)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()     # the command name may hold spaces and ')'
    except OSError:
        if default is None:
            raise
        return default
    return (int(fields[11]) + int(fields[12])) / _TCK


def children_cpu_seconds(parent: int) -> list[tuple[str, float]]:
    """(command line, user + system CPU time [s]) of each live child process of ``parent``."""
    out = []
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            with open(f"{entry.path}/stat") as f:
                stat = f.read().rsplit(")", 1)[1].split()
            if int(stat[1]) != parent:                         # field 4: the parent's pid
                continue
            with open(f"{entry.path}/cmdline", "rb") as f:
                cmd = f.read().decode(errors="replace")
        except (OSError, ValueError, IndexError):                # gone meanwhile
            continue
        out.append((cmd, (int(stat[11]) + int(stat[12])) / _TCK))
    return out

"""A command whose stdout reader went away (``fgraph topic echo ... | head``, ``NODE --help | head``)
stops quietly: no BrokenPipeError traceback, and the exit-time flush writes to /dev/null."""
from __future__ import annotations

import os
import sys


def silence_stdout() -> None:
    """After EPIPE on stdout: point it at /dev/null so the exit-time flush raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass

"""How late this machine wakes a real-time thread, with nothing of the graph running: the floor under
the realtime graph's deadline misses (a cyclictest in Python).

    .venv/bin/python bench/host_stalls.py [--seconds 20] [--period 0.002] [--priority 70]

One thread in SCHED_FIFO ``--priority`` (``force_graph.scheduling``; the normal scheduler if refused,
said in the table) sleeps to a ``--period`` grid for ``--seconds`` and records how late each wake-up
is.  Prints p50, p99 and max lateness and the wake-ups later than 1 ms and than one period: a
realtime graph run on this machine cannot do better than these (a wake-up one period late is a
torque-loop period stepped late, i.e. a deadline miss).  Run it on an idle machine; asserts nothing.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from force_graph import progress, scheduling


def wake_lateness(seconds: float, period: float) -> np.ndarray:
    """Lateness [s] of each wake-up of a loop sleeping to a ``period`` grid for ``seconds``."""
    period_ns, n = int(round(period * 1e9)), int(seconds / period)
    late = np.empty(n)
    bar = progress.bar(n, "host stalls", "wake-up")
    t = time.monotonic_ns()
    for i in range(n):
        t += period_ns
        wait = t - time.monotonic_ns()
        if wait > 0:
            time.sleep(wait * 1e-9)
        late[i] = (time.monotonic_ns() - t) * 1e-9
        if i % 500 == 0:
            bar.update(min(500, n - i))
    bar.close()
    return late


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="measurement length [s]")
    ap.add_argument("--period", type=float, default=0.002, help="wake-up period [s] (the torque loop's: 2 ms)")
    ap.add_argument("--priority", type=int, default=70, help="SCHED_FIFO priority (above the graph's 60)")
    a = ap.parse_args(argv)
    _, sched = scheduling.apply(a.priority)
    late = wake_lateness(a.seconds, a.period) * 1e3
    print(f"command: python bench/host_stalls.py --seconds {a.seconds:g} --period {a.period:g} "
          f"--priority {a.priority}; {sched}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print("| wake-ups | p50 [ms] | p99 [ms] | max [ms] | > 1 ms | > 1 period |")
    print("|---|---|---|---|---|---|")
    print(f"| {late.size} | {np.percentile(late, 50):.3f} | {np.percentile(late, 99):.3f} | {late.max():.2f} | "
          f"{int(np.sum(late > 1.0))} | {int(np.sum(late > a.period * 1e3))} |")
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

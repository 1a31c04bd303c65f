"""Per-node counters and status published as ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``.

Every rejected input (NaN, wrong length, unknown frame, malformed CDR, ...) is
counted here under a short key; timers add their jitter/overrun statistics.
"""

from __future__ import annotations

import ctypes
import sys
import threading
import time
from collections import Counter, deque

import numpy as np

from . import msgs, qos
from .clock import ns_to_stamp

OK, WARN, ERROR, STALE = 0, 1, 2, 3
WAIT_REPORT_S = 0.5
"""A lockstep wait is reported (``waiting_for``) once it has lasted this long [s, wall clock]: a
pipeline that answers at all waits a few milliseconds per sample, a stalled one for seconds."""


class _MallInfo2(ctypes.Structure):
    _fields_ = [(k, ctypes.c_size_t) for k in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                               "fsmblks", "uordblks", "fordblks", "keepcost")]


def _mallinfo2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        f = ctypes.CDLL(None).mallinfo2
    except (OSError, AttributeError):       # not glibc >= 2.33
        return None
    f.restype, f.argtypes = _MallInfo2, []
    return f


_MALLINFO2 = _mallinfo2()


def heap_in_use_bytes() -> int | None:
    """Bytes the C allocator has handed out and not freed, all threads' arenas (glibc ``mallinfo2``:
    ``uordblks + hblkhd``) [B]; None without glibc >= 2.33.  Unlike RSS it does not hide a leak in
    pages already resident nor show allocator pools: native code that keeps 80 B per call shows
    exactly 80 B per call.  Python's small objects (pymalloc arenas) are not in it: use tracemalloc."""
    if _MALLINFO2 is None:
        return None
    m = _MALLINFO2()
    return int(m.uordblks + m.hblkhd)


class Diagnostics:
    def __init__(self, node):
        self.node = node
        self.counters: Counter = Counter()
        self.values: dict[str, str] = {}
        self.level = OK
        self.message = "ok"
        self._lock = threading.Lock()
        self._pub = None
        self._timer = None
        self._wait: tuple | None = None   # (input, stamp [ns], since [s, monotonic]) or None; () never waited

    def count(self, key: str, n: int = 1) -> None:
        with self._lock:
            self.counters[key] += n

    def set(self, key: str, value) -> None:
        with self._lock:
            self.values[key] = str(value)

    def waiting(self, what: str | None, stamp_ns: int = 0) -> None:
        """Lockstep: the node waits for input ``what`` of the sample stamped ``stamp_ns`` (None: for
        nothing).  Published as ``waiting_for`` (``"coefficients t=0.5040 s (3.2 s)"``) once the
        same wait has lasted WAIT_REPORT_S, so a stalled graph says where it stands."""
        if what is None:
            self._wait = ()
        elif not self._wait or self._wait[:2] != (what, stamp_ns):
            self._wait = (what, stamp_ns, time.monotonic())

    def status(self, level: int, message: str) -> None:
        self.level, self.message = level, message

    def start(self, period_s: float = 1.0) -> None:
        """Publish the node's status every ``period_s`` seconds of wall time (also while a lockstep
        node's sim time stands still: it still says what it waits for)."""
        if self._pub is None:
            self._pub = self.node.create_publisher("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics",
                                                   qos.DEFAULT)
            self._timer = self.node.create_timer(period_s, self.publish, steady=True)

    def snapshot(self) -> dict[str, str]:
        with self._lock:
            out = {k: str(v) for k, v in sorted(self.counters.items())}
            out.update(self.values)
        if self._wait is not None:
            age = time.monotonic() - self._wait[2] if self._wait else 0.0
            out["waiting_for"] = (f"{self._wait[0]} t={self._wait[1] * 1e-9:.4f} s ({age:.1f} s)"
                                  if age >= WAIT_REPORT_S else "")
        for i, tm in enumerate(self.node.timers):
            if tm is self._timer:
                continue
            for k, v in tm.stats.summary().items():
                out[f"timer{i}.{k}"] = f"{v:.6g}" if isinstance(v, float) else str(v)
        return out

    def publish(self) -> None:
        arr_cls = msgs.get("diagnostic_msgs/msg/DiagnosticArray")
        st_cls = msgs.get("diagnostic_msgs/msg/DiagnosticStatus")
        kv_cls = msgs.get("diagnostic_msgs/msg/KeyValue")
        status = st_cls(level=self.level, name=self.node.fully_qualified_name, message=self.message,
                        hardware_id="force_graph",
                        values=[kv_cls(key=k, value=v) for k, v in self.snapshot().items()])
        arr = arr_cls(status=[status])
        ns_to_stamp(self.node.now_ns(), arr.header.stamp)
        self._pub.publish(arr)


class LoopReport:
    """What every control node reports about its loop: achieved rate, timer jitter/overruns,
    and input -> output latency percentiles (source timestamp of the sample answered -> now)."""

    def __init__(self, window: int = 4096, compute: bool = False):
        self._lat: deque = deque(maxlen=window)
        self._compute: deque = deque(maxlen=window)
        self.reports_compute = compute          # compute_time_p*_s listed ("nan" until the first run)
        self._ref = (time.monotonic(), 0)

    def compute_time(self, seconds: float) -> None:
        """One run of the law took ``seconds`` [s] (reported as compute_time_p50_s / _p99_s)."""
        self._compute.append(seconds)

    def latency(self, source_timestamp_ns: int | None) -> None:
        if source_timestamp_ns:
            self._lat.append((time.time_ns() - source_timestamp_ns) * 1e-9)

    def report(self, d: Diagnostics, outputs: int, timer=None) -> None:
        now = time.monotonic()
        t0, n0 = self._ref
        d.set("rate_achieved_hz", f"{(outputs - n0) / max(now - t0, 1e-9):.2f}")
        self._ref = (now, outputs)
        if timer is not None:
            s = timer.stats.summary()
            for key in ("jitter_p50_s", "jitter_p99_s", "overruns", "max_callback_s"):
                d.set(key, s[key] if key == "overruns" else f"{s[key]:.3e}")
        lat = np.array(self._lat)
        for q in (50, 99):
            d.set(f"latency_p{q}_s", f"{np.percentile(lat, q):.3e}" if lat.size else "nan")
        if self.reports_compute:
            ts = np.array(self._compute)
            for q in (50, 99):
                d.set(f"compute_time_p{q}_s", f"{np.percentile(ts, q):.3e}" if ts.size else "nan")

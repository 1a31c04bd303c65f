"""The emulated sensor's acquisition side: which true wrench each strain-gauge set samples, and when
the set's 8th transfer has arrived (Volpe & Khosla 1993 sec. 5.5: 416 Hz sets, clumped transfers).

Pure logic behind the force_sensor_driver node.  The sensor clock is the node's clock since the
first poll (realtime) or since the first true wrench's stamp (sim time).  A set samples the true
wrench valid at its START (sample-and-hold): the latest one, from a short history, with time <=
START -- its DDS source time in realtime (when the plant wrote it: the wire's view, whatever its
header stamp says), its header stamp under sim time; older than ``timeout_ns`` -> ``stale_input``.
Sim time: a set whose wrench has not arrived yet is deferred while the wrench stream is alive (a
wrench arrived within ``defer_ns`` of wall time), else held from what there is.  Realtime: sets
are acquired when the node wakes for a delivery (``next_delivery_ns``), never deferred; the source
time is the writer's clock, which must agree with the driver's within ``timeout_ns`` (as the realtime
graph's stamps assume everywhere: plant time is the system clock).
Counted: ``deferred_sets``, ``deferral_expired``, ``wrench_out_of_order``.
Sim time pre-roll: the sensor was on before the run; its first ``preroll_sets`` sets are acquired
before the first true wrench's stamp, from that first wrench (the arm at rest), so the start-up tare
is done by plant time 0 and the wrench stream starts at the same plant time in every run.
"""
from __future__ import annotations

import collections
import time

import numpy as np

HISTORY = 256
"""True wrenches kept by time (0.5 s of 500 Hz plant periods, far more than a set period)."""


class Acquisition:
    def __init__(self, stream, faults, sim: bool, timeout_ns: int, defer_ns: int, diagnostics,
                 preroll_sets: int = 0):
        self.stream, self.faults, self.sim = stream, faults, sim
        self.preroll_ns = int(round(preroll_sets * stream.cfg.period_s * 1e9)) if sim else 0
        self.first_ns: int | None = None                  # sim: stamp of the first true wrench
        self.timeout_ns, self.defer_ns, self.d = timeout_ns, defer_ns, diagnostics
        self.wrench, self.bad = None, "no_input"         # latest true wrench (6,) [N, N m] or why not
        self.rx_ns, self.wall_ns = 0, time.monotonic_ns()
        self.history: collections.deque = collections.deque(maxlen=HISTORY)  # (time_ns, w, bad)
        self.t0_ns: int | None = None
        self.pending: collections.deque = collections.deque()
        self._deferred_seq = -1

    def true_wrench(self, key_ns: int, now_ns: int, w, bad: str | None) -> bool:
        """A true-wrench sample (``bad``: why it is unusable) keyed by its time: the header stamp
        under sim time, the DDS source time (when it was written) in realtime.  False if out of order."""
        self.rx_ns, self.wall_ns = now_ns, time.monotonic_ns()
        self.wrench, self.bad = (None, bad) if bad else (w, None)
        if self.history and key_ns <= self.history[-1][0]:
            self.d.count("wrench_out_of_order")           # duplicate or late: the time order rules
            return False
        self.history.append((key_ns, self.wrench, bad))
        if self.sim and self.t0_ns is None:               # sensor clock: the first true wrench, less the pre-roll
            self.first_ns, self.t0_ns = key_ns, key_ns - self.preroll_ns
        return True

    def _wrench_at(self, set_ns: int):
        """(wrench, bad) valid at set_ns (the latest with time <= set_ns), or None to defer (sim time)."""
        h = self.history
        if self.first_ns is not None and set_ns < self.first_ns and h and h[0][0] == self.first_ns:
            return h[0][1], h[0][2]                       # pre-roll: the arm at rest before the run
        if self.sim and (not h or h[-1][0] < set_ns):     # the wrench for set_ns may still be on its way,
            if time.monotonic_ns() - self.wall_ns <= self.defer_ns:   # unless the stream stalled (wall
                return None                                           # time: sim time may race ahead)
            self.d.count("deferral_expired")              # give up waiting: hold what there is
        while len(h) > 1 and h[1][0] <= set_ns:
            h.popleft()                                   # sets only move forward
        if not h or h[0][0] > set_ns:
            return None, "no_input"
        stamp, w, bad = h[0]
        if w is not None and self.timeout_ns and set_ns - stamp > self.timeout_ns:
            return None, "stale_input"
        return w, bad

    def next_delivery_ns(self) -> int | None:
        """Node time [ns] when the next set's 8th transfer arrives (None before the sensor clock runs)."""
        if self.t0_ns is None:
            return None
        t = self.pending[0][0].transfer_times_s[-1] if self.pending else self.stream.next_delivery()
        return self.t0_ns + int(round(t * 1e9))

    def poll(self, now_ns: int) -> list:
        """Acquire every set whose START has come; return [(gauge set, bad, stamp_ns)] of the sets
        whose 8th transfer has arrived, oldest first."""
        if self.t0_ns is None:
            if now_ns == 0 or self.sim:
                return []                                 # under sim time the first true wrench starts it
            self.t0_ns = now_ns
        t = (now_ns - self.t0_ns) * 1e-9
        while self.stream.next_stamp() <= t:              # acquire: the sensor clock does not wait
            set_ns = self.t0_ns + int(round(self.stream.next_stamp() * 1e9))
            held = self._wrench_at(set_ns)
            if held is None:                              # sim time: deferred
                if self._deferred_seq != self.stream.seq:
                    self._deferred_seq = self.stream.seq
                    self.d.count("deferred_sets")
                    self.d.waiting("true wrench (/sim/wrench)", set_ns)
                break
            if self.sim:
                self.d.waiting(None)
            w, bad = held
            if not self.sim:
                self.bad = bad                            # realtime: what the newest set sampled
            gset = self.stream.acquire(np.zeros(6) if bad else w)
            self.pending.extend((s, bad) for s in self.faults.apply(gset))
        out = []
        while self.pending and self.pending[0][0].transfer_times_s[-1] <= t:   # 8th transfer arrived
            gset, bad = self.pending.popleft()
            out.append((gset, bad, self.t0_ns + int(round(gset.stamp_s * 1e9))))
        return out


class PoseHistory:
    """Sim time: sensor poses by joint-state stamp, so the tool-weight compensation of a set uses the
    pose valid at the set's START (the latest stamp <= START), whatever the arrival order."""

    def __init__(self, maxlen: int = HISTORY):
        self._h: collections.deque = collections.deque(maxlen=maxlen)

    def add(self, stamp_ns: int, pose) -> None:
        if not self._h or stamp_ns > self._h[-1][0]:
            self._h.append((stamp_ns, pose))

    def covers(self, stamp_ns: int) -> bool:
        """A pose at or after ``stamp_ns`` has arrived: the one valid at ``stamp_ns`` is known."""
        return bool(self._h) and self._h[-1][0] >= stamp_ns

    def at(self, stamp_ns: int):
        """The pose valid at ``stamp_ns`` (latest stamp <= it); before the first, the first (pre-roll)."""
        h = self._h
        while len(h) > 1 and h[1][0] <= stamp_ns:
            h.popleft()                                   # sets only move forward
        return h[0][1] if h else None


class PoseGate:
    """Sim time: delivered sets wait until the pose of their stamp is known, then carry it; the
    first set with a pose is flagged (the start-up tare runs there, as the tool weight needs the
    orientation).  ``need_pose`` False: sets pass at once, without a pose."""

    def __init__(self, need_pose: bool):
        self.need_pose, self.poses = need_pose, PoseHistory()
        self._waiting: collections.deque = collections.deque()
        self._had_pose = False

    def sets(self, delivered: list) -> list:
        """[(gset, bad, stamp_ns, pose, first)] of the sets whose pose is known, in order."""
        self._waiting.extend(delivered)
        out = []
        while self._waiting and (not self.need_pose or self.poses.covers(self._waiting[0][2])):
            gset, bad, stamp = self._waiting.popleft()
            pose = self.poses.at(stamp) if self.need_pose else None
            first = pose is not None and not self._had_pose
            self._had_pose = self._had_pose or pose is not None
            out.append((gset, bad, stamp, pose, first))
        return out


def worst_wrench_lag_s(stream, decimator, plant_period_s: float, seconds: float = 2.0,
                       t0_s: float = 0.0) -> float:
    """Sim time: the oldest the newest delivered wrench can be at a plant sample [s].

    At plant sample t_k the driver has published the kept sets whose 8th transfer arrived by t_k
    (it sees plant time only in whole periods); the newest of them was acquired at a_k, and this is
    max over k of t_k - a_k.  A lockstep consumer that waits at t_k for a wrench acquired after
    t_k - D (opspace_controller ``lockstep_wrench_delay``) needs D above it, or it waits for a set
    that only a later plant sample can deliver: the graph stalls on each such sample for the
    consumer's whole wall-clock wait.  ``stream``: a fresh LordStream (its seeded timing is the
    node's); ``t0_s``: where sensor time 0 falls in plant time (sim time pre-roll: -tare_sets sets).
    """
    T = int(round(plant_period_s * 1e9))
    kept = []                                             # (delivery on the plant grid, stamp) [ns]
    while stream.next_stamp() + t0_s <= seconds:
        seq, stamp = stream.seq, stream.next_stamp() + t0_s
        arrive = stream.next_delivery() + t0_s
        stream.acquire(np.zeros(6))
        if decimator.keeps(seq):
            kept.append((-(-int(round(arrive * 1e9)) // T) * T, int(round(stamp * 1e9))))
    worst, i, newest = 0, 0, None
    for t in range(max(kept[0][0], 0), int(seconds * 1e9) - T, T):
        while i < len(kept) and kept[i][0] <= t:
            newest = kept[i][1]
            i += 1
        if newest is not None:
            worst = max(worst, t - newest)
    return worst * 1e-9

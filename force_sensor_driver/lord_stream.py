"""Emulated Lord 15-50 interrupt stream (Volpe & Khosla 1993, sec. 5.5, Figs 5-6).

Inputs:  the true wrench at the sensor origin, sensor frame, SI (N, N*m),
         sampled by the caller whenever :meth:`LordStream.next_stamp` is due.
Outputs: one :class:`GaugeSet` per set: sequence number, acquisition time,
         8 ADC counts, overload flag and the arrival time of each transfer.

What the paper fixes: the sensor controller has its own clock and sends a
set of eight strain-gauge values every 2.4 ms (416 Hz, Fig 6); each value is
one handshaked transfer, A (interrupt latency 25-150 us) + B (5 us) + C
(15 us) + D (75 us) in Fig 5, so the eight arrive clumped at the start of the
cycle and the stream is 8 x 416 = 3328 transfers/s. (The text prints
"8 x 414 = 3328"; 3328 / 8 = 416, so 414 is a typo and 416 Hz is used.)

What is modelled here (each a parameter):
* set clock: period ``1 / set_rate_hz`` with optional crystal skew (ppm)
  and start-of-set jitter;
* clumping: first transfer ``first_transfer_delay_s`` after START, then seven
  nominal gaps plus a uniform extra interrupt latency per transfer;
* gauges: ``G`` (8x6, :mod:`lord_calibration`) times the English wrench,
  plus per-gauge bias with linear drift and random walk, Gaussian noise sized
  to ``noise_force_n`` of equivalent force noise, rounding to ADC counts and
  saturation (overload flagged). All eight gauges are sampled at START
  (sample-and-hold), so the set's stamp is its acquisition time.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .lord_calibration import (ENGLISH_TO_SI, N_GAUGES, LordCalibration,
                               LordCalibrationConfig, build_calibration)

#: Fig 5 handshake without the interrupt latency: B + C + D, s.
FIG5_HANDSHAKE_S = (5.0 + 15.0 + 75.0) * 1e-6
#: Fig 5 segment A (interrupt triggered), min and max, s.
FIG5_LATENCY_MIN_S = 25.0e-6
FIG5_LATENCY_MAX_S = 150.0e-6


@dataclass(frozen=True)
class LordStreamConfig:
    """Timing, noise and bias of the emulated Lord 15-50 (defaults: the paper's)."""

    set_rate_hz: float = 416.0
    """Rate of complete 8-gauge sets, Hz. Fig 6: 416 Hz (2.4 ms)."""

    first_transfer_delay_s: float = FIG5_LATENCY_MIN_S
    """Delay from the set START to the first transfer, s (Fig 5 segment A, min)."""

    transfer_gaps_s: tuple[float, ...] = (FIG5_LATENCY_MIN_S + FIG5_HANDSHAKE_S,) * 7
    """Nominal gaps between the 8 transfers of a set, s; 7 values (or 1, used
    for all). Default A_min + B + C + D = 120 us (Fig 5)."""

    interrupt_latency_spread_s: float = FIG5_LATENCY_MAX_S - FIG5_LATENCY_MIN_S
    """Extra latency per transfer, uniform in [0, spread], s. Fig 5: A varies
    25-150 us, so 125 us."""

    set_jitter_s: float = 0.0
    """Std of the START time about the ideal clock tick, s (0: crystal-exact)."""

    clock_skew_ppm: float = 0.0
    """Sensor clock error, parts per million (> 0: slower sets)."""

    noise_force_n: float = 0.1
    """Equivalent force noise per axis, N rms. Sec. 6.2: "a noise amplitude of
    ~0.1 Newtons". Set as Gaussian gauge noise (quantisation included)."""

    bias_max_counts: float = 500.0
    """Initial gauge offsets are uniform in +/- this, counts."""

    bias_drift_counts_per_s: float = 0.01
    """Std of each gauge's linear offset drift rate, counts/s (thermal drift;
    0.01 counts/s is ~1e-3 N/s per force axis, a few N per hour: a re-tare
    every few minutes keeps it below the noise)."""

    bias_random_walk_counts: float = 0.05
    """Random-walk intensity of each gauge offset, counts / sqrt(s)."""

    seed: int = 0
    """Seed of noise, bias, drift and timing draws."""

    calibration: LordCalibrationConfig = field(default_factory=LordCalibrationConfig)
    """Flexure geometry, ADC and cross-coupling (see :mod:`lord_calibration`)."""

    def __post_init__(self) -> None:
        if not np.isfinite(self.set_rate_hz) or self.set_rate_hz <= 0.0:
            raise ValueError(f"set_rate_hz must be finite and > 0, got {self.set_rate_hz}")
        gaps = tuple(float(g) for g in self.transfer_gaps_s)
        if len(gaps) == 1:
            gaps = gaps * (N_GAUGES - 1)
        if len(gaps) != N_GAUGES - 1:
            raise ValueError(f"transfer_gaps_s needs 1 or {N_GAUGES - 1} values, got {len(gaps)}")
        object.__setattr__(self, "transfer_gaps_s", gaps)
        nonneg = dict(first_transfer_delay_s=self.first_transfer_delay_s,
                      interrupt_latency_spread_s=self.interrupt_latency_spread_s,
                      set_jitter_s=self.set_jitter_s, noise_force_n=self.noise_force_n,
                      bias_max_counts=self.bias_max_counts,
                      bias_drift_counts_per_s=self.bias_drift_counts_per_s,
                      bias_random_walk_counts=self.bias_random_walk_counts,
                      min_gap=min(gaps))
        for name, val in nonneg.items():
            if not np.isfinite(val) or val < 0.0:
                raise ValueError(f"{name} must be finite and >= 0, got {val}")
        if self.max_clump_s >= self.period_s:
            raise ValueError(f"transfers of one set span up to {self.max_clump_s * 1e6:.0f} us, "
                             f"not less than the {self.period_s * 1e6:.0f} us set period")

    @property
    def period_s(self) -> float:
        """Nominal set period, s."""
        return 1.0 / self.set_rate_hz

    @property
    def max_clump_s(self) -> float:
        """Longest possible time from START to the 8th transfer, s."""
        return (self.first_transfer_delay_s + sum(self.transfer_gaps_s)
                + N_GAUGES * self.interrupt_latency_spread_s)

    @property
    def mean_gap_s(self) -> float:
        """Expected gap between successive transfers within a set, s."""
        return float(np.mean(self.transfer_gaps_s)) + 0.5 * self.interrupt_latency_spread_s

    @property
    def transfers_per_s(self) -> float:
        """Nominal transfer rate, 1/s (3328 for the paper)."""
        return N_GAUGES * self.set_rate_hz

    @classmethod
    def modern(cls, set_rate_hz: float = 1000.0, **overrides) -> "LordStreamConfig":
        """A present-day F/T sensor: 1-7 kHz sets, one tight burst, 16-bit ADC.

        Transfers are 2 us apart with 1 us latency spread (a DMA-fed bus
        rather than one interrupt per value); noise stays a parameter.
        """
        if not 1000.0 <= set_rate_hz <= 7000.0:
            raise ValueError(f"modern preset runs at 1-7 kHz, got {set_rate_hz} Hz")
        kw = dict(set_rate_hz=set_rate_hz, first_transfer_delay_s=2.0e-6,
                  transfer_gaps_s=(2.0e-6,), interrupt_latency_spread_s=1.0e-6)
        kw.update(overrides)
        return cls(**kw)


@dataclass(frozen=True)
class GaugeSet:
    """One set of eight strain-gauge values, as the hardware delivers it."""

    seq: int
    """Set sequence number (the sensor's own counter), -."""
    stamp_s: float
    """Acquisition time (set START, sensor clock), s."""
    counts: np.ndarray
    """(8,) int ADC counts, gauge order of :mod:`lord_calibration`."""
    overload: bool
    """True if any gauge hit the ADC limits (value clipped)."""
    transfer_times_s: np.ndarray
    """(8,) arrival time of each transfer, s (Figs 5-6 clumping)."""


def transfer_schedule(cfg: LordStreamConfig, first_seq: int, n_sets: int,
                      rng: np.random.Generator, t0_s: float = 0.0
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Set START times (n,) and transfer arrival times (n, 8), s (Figs 5-6).

    START_k = t0 + k T (1 + skew) + jitter_k;
    transfer_j = START_k + delay + sum_{i<=j} gap_i + latency_j, latency ~ U(0, spread),
    with transfer 0 at START_k + delay + latency_0.
    """
    k = np.arange(first_seq, first_seq + n_sets, dtype=float)
    period = cfg.period_s * (1.0 + cfg.clock_skew_ppm * 1e-6)
    starts = t0_s + k * period
    if cfg.set_jitter_s > 0.0:
        starts = starts + cfg.set_jitter_s * rng.standard_normal(n_sets)
    nominal = np.concatenate(([cfg.first_transfer_delay_s], cfg.transfer_gaps_s))
    extra = cfg.interrupt_latency_spread_s * rng.random((n_sets, N_GAUGES))
    arrivals = starts[:, None] + np.cumsum(nominal[None, :] + extra, axis=1)
    return starts, arrivals


@dataclass(frozen=True)
class ScheduleStats:
    """Rate and clumping statistics of a set/transfer schedule."""

    set_rate_hz: float
    """Achieved set rate: (n - 1) / (last START - first START), Hz."""
    transfers_per_s: float
    """Transfers per second over the same span, 1/s."""
    jitter_p50_s: float
    """Median |inter-set interval - nominal period|, s."""
    jitter_p99_s: float
    """99th percentile of the same, s."""
    mean_gap_s: float
    """Mean gap between successive transfers within a set, s."""
    mean_clump_s: float
    """Mean time from the first to the 8th transfer of a set, s."""
    duty: float
    """mean_clump / mean set period: the fraction of the cycle the clump fills, -."""


def schedule_stats(stamps_s: np.ndarray, transfer_times_s: np.ndarray,
                   nominal_period_s: float) -> ScheduleStats:
    """Statistics of set STARTs (n,) and transfer arrivals (n, 8), s."""
    stamps = np.asarray(stamps_s, dtype=float)
    tt = np.asarray(transfer_times_s, dtype=float)
    if stamps.ndim != 1 or stamps.size < 2:
        raise ValueError("need at least two set stamps")
    if tt.shape != (stamps.size, N_GAUGES):
        raise ValueError(f"transfer_times_s must be ({stamps.size}, {N_GAUGES}), got {tt.shape}")
    span = stamps[-1] - stamps[0]
    if span <= 0.0:
        raise ValueError("set stamps must increase")
    dev = np.abs(np.diff(stamps) - nominal_period_s)
    period = span / (stamps.size - 1)
    clump = tt[:, -1] - tt[:, 0]
    return ScheduleStats(
        set_rate_hz=(stamps.size - 1) / span,
        transfers_per_s=N_GAUGES * (stamps.size - 1) / span,
        jitter_p50_s=float(np.percentile(dev, 50)),
        jitter_p99_s=float(np.percentile(dev, 99)),
        mean_gap_s=float(np.mean(np.diff(tt, axis=1))),
        mean_clump_s=float(np.mean(clump)),
        duty=float(np.mean(clump) / period),
    )


class LordStream:
    """Emulated Lord 15-50 sensor controller (pure; owns its sensor clock).

    Usage by a node: ``while stream.next_stamp() <= now: publish(
    stream.acquire(latest_true_wrench))``. Time is the sensor clock, starting
    at ``t0_s`` (pass the node's clock at start-up).
    """

    def __init__(self, cfg: LordStreamConfig | None = None, t0_s: float = 0.0) -> None:
        self.cfg = cfg or LordStreamConfig()
        self.calibration: LordCalibration = build_calibration(self.cfg.calibration)
        self._t0 = float(t0_s)
        self._rng = np.random.default_rng(self.cfg.seed)
        cal = self.cfg.calibration
        self._bias0 = self.cfg.bias_max_counts * (2.0 * self._rng.random(N_GAUGES) - 1.0)
        self._drift = self.cfg.bias_drift_counts_per_s * self._rng.standard_normal(N_GAUGES)
        self._walk = np.zeros(N_GAUGES)
        # gauge noise such that force noise (incl. quantisation 1/12 count^2) = noise_force_n
        per_count = self.calibration.force_per_count_n()
        var = (self.cfg.noise_force_n / per_count) ** 2 - 1.0 / 12.0
        self.gauge_noise_counts = float(np.sqrt(max(var, 0.0)))
        self._lo, self._hi = cal.adc_min, cal.adc_max
        self._seq = 0
        self._next = transfer_schedule(self.cfg, 0, 1, self._rng, self._t0)
        self._last_stamp: float | None = None

    @property
    def seq(self) -> int:
        """Sequence number the next set will carry, -."""
        return self._seq

    def next_stamp(self) -> float:
        """Acquisition time of the next set, s (sensor clock)."""
        return float(self._next[0][0])

    def next_delivery(self) -> float:
        """Arrival of the next set's 8th transfer, s (sensor clock): when the driver can have it."""
        return float(self._next[1][0][-1])

    def bias_counts(self, t_s: float) -> np.ndarray:
        """Current gauge offsets (8,), counts, at time ``t_s`` (no random walk step)."""
        return self._bias0 + self._drift * (t_s - self._t0) + self._walk

    def acquire(self, wrench_sensor_si) -> GaugeSet:
        """Sample the next set from the true sensor-frame wrench (6,), N and N*m.

        The wrench is taken as held over the set (sample-and-hold at START).
        Raises ValueError on a wrong shape or non-finite values; the set slot
        is consumed anyway (the sensor clock does not wait), so the driver
        sees the loss as a sequence gap.
        """
        starts, arrivals = self._next
        seq, stamp = self._seq, float(starts[0])
        self._seq += 1
        self._next = transfer_schedule(self.cfg, self._seq, 1, self._rng, self._t0)
        if self.cfg.bias_random_walk_counts > 0.0:
            dt = self.cfg.period_s if self._last_stamp is None else stamp - self._last_stamp
            self._walk += (self.cfg.bias_random_walk_counts * np.sqrt(max(dt, 0.0))
                           * self._rng.standard_normal(N_GAUGES))
        self._last_stamp = stamp
        w = np.asarray(wrench_sensor_si, dtype=float)
        if w.shape != (6,):
            raise ValueError(f"wrench must have shape (6,), got {w.shape} (set {seq} lost)")
        if not np.all(np.isfinite(w)):
            raise ValueError(f"wrench contains NaN/inf: {w} (set {seq} lost)")
        analog = (self.calibration.gauge_matrix @ (w / ENGLISH_TO_SI)
                  + self.bias_counts(stamp)
                  + self.gauge_noise_counts * self._rng.standard_normal(N_GAUGES))
        codes = np.rint(analog)
        overload = bool(np.any(codes < self._lo) or np.any(codes > self._hi))
        counts = np.clip(codes, self._lo, self._hi).astype(np.int32)
        return GaugeSet(seq=seq, stamp_s=stamp, counts=counts, overload=overload,
                        transfer_times_s=arrivals[0].copy())


class TransportFaults:
    """Lost and repeated sets between sensor and driver (issue item 4; not in the paper).

    ``apply(gauge_set)`` returns the sets the driver receives: ``[]`` (lost),
    ``[s]`` or ``[s, s]`` (duplicated). Deterministic for a given seed.
    """

    def __init__(self, p_drop: float = 0.0, p_duplicate: float = 0.0, seed: int = 0) -> None:
        for name, p in (("p_drop", p_drop), ("p_duplicate", p_duplicate)):
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {p}")
        self.p_drop, self.p_duplicate = p_drop, p_duplicate
        self._rng = np.random.default_rng(seed)

    def apply(self, gauge_set: GaugeSet) -> list[GaugeSet]:
        """The sets delivered for one emitted set."""
        u = self._rng.random(2)
        if u[0] < self.p_drop:
            return []
        if u[1] < self.p_duplicate:
            return [gauge_set, replace(gauge_set)]
        return [gauge_set]

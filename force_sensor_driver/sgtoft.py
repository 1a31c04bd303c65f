"""The sgtoft() driver: 8 strain gauges -> 6 forces/torques (Volpe & Khosla 1993, sec. 5.3, Fig 3).

Inputs (per set):  8 ADC counts, the sensor's sequence number, acquisition
                   stamp, overload bit; optionally the sensor orientation in
                   the world R_ws (for tool weight) and the output frame
                   pose (R_os, p_os) from forward kinematics.
Outputs:           :class:`DriverResult` - SI wrench in the output frame,
                   ``valid`` and the set of ``flags`` naming what went wrong.

The five sgtoft() steps, in the paper's order:
  1. subtract the bias vector (here: the mean of N tare sets, :meth:`SgtoftDriver.tare`);
  2. multiply by the 6x8 calibration matrix;
  3. convert English units (lbf, in*lbf) to SI - folded into step 2 as the
     paper did ("calibration matrix multiply and units conversion were combined");
  4. subtract the end-effector weight for the current approach vector
     (eqs 28-33, :mod:`tool_weight`), relative to the orientation at tare;
  5. transform to the end-effector / task frame.
Then an optional low-pass (:mod:`force_filter`), applied in the sensor frame
between steps 4 and 5 so that its state does not depend on the output frame.

Bias and tool weight: a tare at orientation R_0 captures the gauge offsets
*and* the tool weight at R_0, so step 4 subtracts W(R) - W(R_0). A tare with
no orientation given assumes the tool's weight was not on the sensor
(W(R_0) = 0), as for a bias "obtained by calibration".

Bad input: wrong shapes raise ValueError. NaN counts or pose, ADC overload,
duplicated or out-of-order sequence numbers give ``valid = False`` and a NaN
wrench, never a usable one. A sequence gap (lost sets) is flagged on the
next set, which is itself valid unless ``gap_invalidates`` is set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .force_filter import LowPass, LowPassConfig
from .lord_calibration import ENGLISH_TO_SI, N_GAUGES, LordCalibration
from .tool_weight import GRAVITY_WORLD, ToolWeightConfig, cross3, tool_weight_wrench

OVERLOAD = "overload"
"""A gauge at the ADC limits or the hardware overload bit set."""
NAN = "nan"
"""Non-finite gauge counts or pose."""
DUPLICATE = "duplicate"
"""Same sequence number as the previous set."""
OUT_OF_ORDER = "out_of_order"
"""Sequence number lower than one already seen."""
SEQUENCE_GAP = "sequence_gap"
"""One or more sets were lost before this one (``missed_sets`` says how many)."""
TARING = "taring"
"""The set went into the bias average; no wrench yet."""
UNTARED = "untared"
"""No bias captured yet."""
NO_ORIENTATION = "no_orientation"
"""Tool-weight compensation is on but no sensor orientation was given."""

ALL_FLAGS = (OVERLOAD, NAN, DUPLICATE, OUT_OF_ORDER, SEQUENCE_GAP, TARING,
             UNTARED, NO_ORIENTATION)


@dataclass(frozen=True, eq=False)
class SgtoftConfig:
    """Driver parameters (build with :meth:`from_calibration` from the datasheet)."""

    calibration_english: np.ndarray
    """6x8 calibration matrix, ADC counts -> (lbf x3, in*lbf x3) (step 2)."""
    adc_min: int
    """Lowest ADC code, counts; a gauge at it is taken as overloaded."""
    adc_max: int
    """Highest ADC code, counts; a gauge at it is taken as overloaded."""
    tare_sets: int = 32
    """N sets averaged for the bias vector, - (32 sets = 77 ms at 416 Hz)."""
    auto_tare: bool = True
    """Start taring on construction (assumes no contact at start-up)."""
    compensate_tool: bool = True
    """Apply step 4 (end-effector weight, eqs 28-33)."""
    tool: ToolWeightConfig = field(default_factory=ToolWeightConfig)
    """End-effector mass and lever (sec. 6.2: 0.57 kg, 4.1 cm)."""
    gravity_world: tuple[float, float, float] = tuple(GRAVITY_WORLD)
    """Gravity in the world frame, m/s^2 (REP-103: -z)."""
    lowpass: LowPassConfig = field(default_factory=LowPassConfig)
    """Optional force low-pass (order 0 = off)."""
    gap_invalidates: bool = False
    """Also mark the first set after a sequence gap invalid."""

    def __post_init__(self) -> None:
        c = np.array(self.calibration_english, dtype=float)
        if c.shape != (6, N_GAUGES):
            raise ValueError(f"calibration_english must be 6x{N_GAUGES}, got {c.shape}")
        if not np.all(np.isfinite(c)) or np.linalg.matrix_rank(c) != 6:
            raise ValueError("calibration_english must be finite and of rank 6")
        c.setflags(write=False)
        object.__setattr__(self, "calibration_english", c)
        if not self.adc_min < self.adc_max:
            raise ValueError(f"need adc_min < adc_max, got {self.adc_min}, {self.adc_max}")
        if int(self.tare_sets) < 1:
            raise ValueError(f"tare_sets must be >= 1, got {self.tare_sets}")
        g = np.asarray(self.gravity_world, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity_world must be a finite 3-vector, got {g}")

    @classmethod
    def from_calibration(cls, cal: LordCalibration, **overrides) -> "SgtoftConfig":
        """Config from a sensor's datasheet (:class:`LordCalibration`)."""
        return cls(calibration_english=cal.calibration, adc_min=cal.config.adc_min,
                   adc_max=cal.config.adc_max, **overrides)


@dataclass(frozen=True, eq=False)
class DriverResult:
    """Outcome of one set."""

    wrench: np.ndarray
    """(6,) F (N), tau (N*m) in the output frame; all NaN unless ``valid``."""
    wrench_sensor: np.ndarray
    """(6,) the same in the sensor frame at the sensor origin (after steps 1-4
    and the filter); all NaN unless ``valid``."""
    valid: bool
    """True only if the wrench may be used."""
    flags: frozenset
    """Names from :data:`ALL_FLAGS`; may be non-empty on a valid set (a gap)."""
    seq: int
    """Sequence number of the set, -."""
    stamp_s: float
    """Acquisition stamp of the set, s (consumers measure age from it)."""
    missed_sets: int = 0
    """Sets lost just before this one, -."""


def _shaped(x, shape: tuple, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    return a


class SgtoftDriver:
    """Stateful sgtoft(): bias, sequence tracking, filter, flag counters."""

    def __init__(self, cfg: SgtoftConfig) -> None:
        self.cfg = cfg
        self._c_si = ENGLISH_TO_SI[:, None] * cfg.calibration_english  # steps 2+3
        self._g = np.asarray(cfg.gravity_world, dtype=float)
        self._filter = LowPass(cfg.lowpass)
        self.bias_counts: np.ndarray | None = None
        """(8,) bias vector, counts (None before the first tare)."""
        self.tool_wrench_at_tare = np.zeros(6)
        """(6,) tool-weight wrench at the tare orientation, sensor frame, N and N*m."""
        self._last_seq: int | None = None
        self._tare_n = self._tare_tool_n = self._tare_target = 0
        self._tare_counts = np.zeros(N_GAUGES)
        self._tare_tool = np.zeros(6)
        self.counters = {name: 0 for name in ALL_FLAGS}
        """Per-flag counts since construction (diagnostics)."""
        self.counters["sets"] = 0
        self.counters["valid"] = 0
        if cfg.auto_tare:
            self.tare()

    @property
    def taring(self) -> bool:
        """True while a tare is collecting sets."""
        return self._tare_target > 0

    @property
    def lag_s(self) -> float:
        """DC lag of the optional low-pass, s (0 when off)."""
        return self._filter.lag_s()

    def tare(self, n_sets: int | None = None) -> None:
        """Start a tare: the next ``n_sets`` good sets (default ``tare_sets``) form the bias."""
        n = self.cfg.tare_sets if n_sets is None else int(n_sets)
        if n < 1:
            raise ValueError(f"n_sets must be >= 1, got {n_sets}")
        self._tare_target, self._tare_n, self._tare_tool_n = n, 0, 0
        self._tare_counts[:] = 0.0
        self._tare_tool[:] = 0.0

    def set_bias(self, bias_counts, tool_wrench_at_tare=None) -> None:
        """Load a bias vector (8,) counts directly (e.g. from a factory calibration)."""
        b = _shaped(bias_counts, (N_GAUGES,), "bias_counts")
        if not np.all(np.isfinite(b)):
            raise ValueError("bias_counts contains NaN/inf")
        self.bias_counts = b.copy()
        self.tool_wrench_at_tare = (np.zeros(6) if tool_wrench_at_tare is None
                                    else _shaped(tool_wrench_at_tare, (6,), "tool_wrench_at_tare").copy())
        self._tare_target = 0
        self._filter.reset()

    def process_set(self, gauge_set, **pose) -> DriverResult:
        """:meth:`process` for a :class:`~force_sensor_driver.lord_stream.GaugeSet`."""
        return self.process(gauge_set.counts, gauge_set.seq, stamp_s=gauge_set.stamp_s,
                            overload=gauge_set.overload, **pose)

    def process(self, counts, seq: int, *, stamp_s: float = float("nan"),
                overload: bool = False, r_world_sensor=None, r_out_sensor=None,
                p_out_sensor=None) -> DriverResult:
        """Run sgtoft() on one set.

        counts        : (8,) ADC counts.
        seq           : sensor sequence number, -.
        stamp_s       : acquisition stamp, s (passed through).
        overload      : hardware overload bit.
        r_world_sensor: (3,3) sensor orientation in the world (step 4).
        r_out_sensor  : (3,3) sensor orientation in the output frame (step 5);
                        None keeps the sensor frame.
        p_out_sensor  : (3,) sensor origin relative to the output point, in the
                        output frame, m: tau_out = R tau_s + p x (R F_s).
        """
        c = _shaped(counts, (N_GAUGES,), "counts")
        seq = int(seq)
        r_ws = None if r_world_sensor is None else _shaped(r_world_sensor, (3, 3), "r_world_sensor")
        r_os = None if r_out_sensor is None else _shaped(r_out_sensor, (3, 3), "r_out_sensor")
        p_os = (np.zeros(3) if p_out_sensor is None
                else _shaped(p_out_sensor, (3,), "p_out_sensor"))
        flags: set[str] = set()
        missed = 0
        self.counters["sets"] += 1

        if self._last_seq is not None:
            if seq == self._last_seq:
                flags.add(DUPLICATE)
            elif seq < self._last_seq:
                flags.add(OUT_OF_ORDER)
            elif seq > self._last_seq + 1:
                flags.add(SEQUENCE_GAP)
                missed = seq - self._last_seq - 1
        if self._last_seq is None or seq > self._last_seq:
            self._last_seq = seq
        # a sum is non-finite iff some term is (or it overflows: invalid anyway)
        if not all(m is None or math.isfinite(m.sum()) for m in (c, r_ws, r_os, p_os)):
            flags.add(NAN)
        elif overload or c.min() <= self.cfg.adc_min or c.max() >= self.cfg.adc_max:
            flags.add(OVERLOAD)
        if self.cfg.compensate_tool and r_ws is None:
            flags.add(NO_ORIENTATION)

        bad = flags & {DUPLICATE, OUT_OF_ORDER, NAN, OVERLOAD}
        if SEQUENCE_GAP in flags and self.cfg.gap_invalidates:
            bad.add(SEQUENCE_GAP)
        if not bad and self.taring:
            self._accumulate_tare(c, r_ws)
            flags.add(TARING)
        elif not bad and self.bias_counts is None:
            flags.add(UNTARED)
        if bad or flags & {TARING, UNTARED, NO_ORIENTATION}:
            return self._result(None, None, False, flags, seq, stamp_s, missed)

        # steps 1-3: bias, calibration matrix and units (folded)
        w = self._c_si @ (c - self.bias_counts)
        # step 4: end-effector weight, eqs 28-33, relative to the tare orientation
        if self.cfg.compensate_tool:
            w = w - (tool_weight_wrench(r_ws, self.cfg.tool, self._g) - self.tool_wrench_at_tare)
        w = self._filter(w)
        # step 5: output (end-effector / task) frame
        out = w.copy()
        if r_os is not None:
            f = r_os @ w[:3]
            out = np.concatenate((f, r_os @ w[3:] + cross3(p_os, f)))
        elif p_out_sensor is not None:
            out = np.concatenate((w[:3], w[3:] + cross3(p_os, w[:3])))
        return self._result(out, w, True, flags, seq, stamp_s, missed)

    def _accumulate_tare(self, c: np.ndarray, r_ws) -> None:
        self._tare_counts += c
        if self.cfg.compensate_tool and r_ws is not None:
            self._tare_tool += tool_weight_wrench(r_ws, self.cfg.tool, self._g)
            self._tare_tool_n += 1
        self._tare_n += 1
        if self._tare_n >= self._tare_target:
            # tool weight at tare: mean over the sets that came with an orientation
            self.set_bias(self._tare_counts / self._tare_n,
                          self._tare_tool / max(self._tare_tool_n, 1))

    def _result(self, out, w, valid, flags, seq, stamp_s, missed) -> DriverResult:
        for name in flags:
            self.counters[name] += 1
        if valid:
            self.counters["valid"] += 1
        nan = np.full(6, np.nan)
        return DriverResult(wrench=nan if out is None else out,
                            wrench_sensor=nan.copy() if w is None else w,
                            valid=valid, flags=frozenset(flags), seq=seq,
                            stamp_s=float(stamp_s), missed_sets=missed)

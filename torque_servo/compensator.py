"""Discrete torque-feedback compensator with anti-windup (Pfeffer et al. 1989 eq. (23), Sec. IV).

A compensator is C(z) = k S(z)/R(z) with R monic and deg S <= deg R (the paper's eq (23)
compensators are second order, k = k_c = 5 V/V). It maps the torque error, expressed in
sensor volts, to amplifier volts.

Anti-windup follows the observer-polynomial form of Astrom & Wittenmark (Computer-Controlled
Systems, ch. 9): with A_o monic of the same degree as R,

    A_o(q) v = T(q) r - k S(q) y + (A_o(q) - R(q)) u_s,        u_s = sat(v),

with T = k S for the error form (e = r - y). It reduces to R u = k S e when nothing saturates
and leaves the compensator state governed by the stable A_o while saturated. A_o = z^n (the
default) feeds back the saturated output in place of the unsaturated one.

Inputs per step: reference r and measurement y [V] (sensor volts), limits [V].
Output: saturated command [V]. State: the last n inputs, saturated and unsaturated outputs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CompensatorCoeffs:
    """Transfer function C(z) = gain * num(z) / den(z), polynomials in descending powers of z."""

    num: tuple[float, ...]
    """Numerator S(z) coefficients [V/V], descending powers of z."""
    den: tuple[float, ...]
    """Denominator R(z) coefficients, descending powers of z; normalised to monic on use."""
    gain: float = 1.0
    """Overall gain k [V/V] (eq 23: k = k_c = 5)."""
    name: str = ""
    """Human-readable label (e.g. "eq23-free")."""
    observer_poles: tuple[float, ...] = field(default=())
    """Anti-windup observer poles (roots of A_o) [-]; empty means all at z = 0."""

    def __post_init__(self) -> None:
        num = np.asarray(self.num, dtype=float)
        den = np.asarray(self.den, dtype=float)
        if num.ndim != 1 or den.ndim != 1 or den.size < 1:
            raise ValueError("CompensatorCoeffs: num and den must be 1-D sequences")
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den)) and np.isfinite(self.gain)):
            raise ValueError(f"CompensatorCoeffs {self.name!r}: coefficients must be finite")
        if den[0] == 0.0:
            raise ValueError(f"CompensatorCoeffs {self.name!r}: leading denominator coefficient is zero")
        if num.size > den.size:
            raise ValueError(f"CompensatorCoeffs {self.name!r}: improper (deg num > deg den)")
        if self.observer_poles and len(self.observer_poles) != den.size - 1:
            raise ValueError(f"CompensatorCoeffs {self.name!r}: need {den.size - 1} observer poles")
        if self.observer_poles and np.any(np.abs(self.observer_poles) >= 1.0):
            raise ValueError(f"CompensatorCoeffs {self.name!r}: observer poles must lie inside the unit circle")

    @property
    def order(self) -> int:
        """Degree of R(z)."""
        return len(self.den) - 1

    def polys(self) -> tuple[np.ndarray, np.ndarray]:
        """(gain*S, R) with R monic and S zero-padded to deg R, descending powers of z."""
        den = np.asarray(self.den, dtype=float)
        num = np.asarray(self.num, dtype=float)
        num = np.concatenate([np.zeros(den.size - num.size), num])
        return self.gain * num / den[0], den / den[0]

    def dc_gain(self) -> float:
        """C(1) [V/V]; infinite when R(1) = 0 (integral action)."""
        num, den = self.polys()
        d = np.polyval(den, 1.0)
        return float(np.inf) if abs(d) < 1e-12 else float(np.polyval(num, 1.0) / d)


REFERENCE_PATHS = ("error", "feedback")
"""How the reference enters: "error" filters r - y through C(z) (C in the forward path);
"feedback" puts C(z) in the measurement path only and passes the reference through the static
gain S(1) (two-degree-of-freedom R u = S(1) r - S y), so the reference sees no compensator zeros."""


class DiscreteCompensator:
    """One joint's compensator state; ``step`` is called once per control period.

    Implements A_o v = T r - S y + (A_o - R) u_s with T = S ("error") or T = S(1) ("feedback").
    """

    def __init__(self, coeffs: CompensatorCoeffs, reference_path: str = "error") -> None:
        if reference_path not in REFERENCE_PATHS:
            raise ValueError(f"reference_path must be one of {REFERENCE_PATHS}, got {reference_path!r}")
        self.coeffs = coeffs
        self.reference_path = reference_path
        s, r = coeffs.polys()
        n = coeffs.order
        a_o = np.poly(coeffs.observer_poles) if coeffs.observer_poles else np.eye(1, n + 1)[0]
        self._s = s                     # s_0..s_n, multiplies y_k .. y_{k-n}
        self._t = s.copy() if reference_path == "error" else np.eye(1, n + 1)[0] * s.sum()
        self._ao = a_o[1:]              # ao_1..ao_n, multiplies v_{k-1} ..
        self._fb = (a_o - r)[1:]        # (ao_i - r_i), multiplies u_s,{k-i}
        self._n = n
        self.reset()

    def reset(self) -> None:
        """Zero all past inputs and outputs."""
        self._r = np.zeros(self._n + 1)
        self._y = np.zeros(self._n + 1)
        self._u = np.zeros(self._n)
        self._v = np.zeros(self._n)
        self.saturated = False

    def preload(self, reference_v: float, measured_v: float, output_v: float) -> None:
        """Fill the history with constant values (bumpless switch between compensators)."""
        self._r[:] = reference_v
        self._y[:] = measured_v
        self._u[:] = output_v
        self._v[:] = output_v
        self.saturated = False

    def step(self, reference_v: float, measured_v: float, u_min: float = -np.inf, u_max: float = np.inf) -> float:
        """Advance one sample with reference and measurement [V]; return sat(v) in [u_min, u_max] [V]."""
        if not (math.isfinite(reference_v) and math.isfinite(measured_v)):
            raise ValueError(
                f"compensator {self.coeffs.name!r}: input not finite (r={reference_v!r}, y={measured_v!r})")
        if u_min > u_max:
            raise ValueError(f"compensator {self.coeffs.name!r}: u_min {u_min} > u_max {u_max}")
        r, y = self._r, self._y
        r[1:] = r[:-1]                  # shift the histories in place (newest first)
        r[0] = reference_v
        y[1:] = y[:-1]
        y[0] = measured_v
        v = float(self._t @ r - self._s @ y + self._fb @ self._u - self._ao @ self._v)
        u_s = min(max(v, u_min), u_max)
        self.saturated = u_s != v
        if self._n:
            self._u[1:] = self._u[:-1]
            self._u[0] = u_s
            self._v[1:] = self._v[:-1]
            self._v[0] = v
        return u_s

"""Optional low-pass of the force signal (Volpe & Khosla 1993, sec. 6.2, Figs 8-9).

The paper shows that filtering the ~0.1 N force noise "is partially effective,
but introduces lag" (Fig 9). Two discrete filters, per wrench component:

* order 1: y_k = y_{k-1} + alpha (x_k - y_{k-1}), alpha = 1 - exp(-2 pi f_c T)
  (pole matched to the continuous 1 / (1 + s / (2 pi f_c)));
* order 2: Butterworth (Q = 1/sqrt(2)) by the bilinear transform, pre-warped
  so the -3 dB point is exactly f_c.

Lag: :meth:`LowPass.lag_s` is the exact DC group delay of the discrete filter,
T * (sum k b_k / sum b_k - sum k a_k / sum a_k); a ramp input is followed
with exactly this delay once the transient has died out. For f_c << 1/T it
tends to 1 / (2 pi f_c) (order 1) and sqrt(2) / (2 pi f_c) (order 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LowPassConfig:
    """Force low-pass settings (order 0 disables it)."""

    order: int = 0
    """0 (off), 1 or 2, -."""
    cutoff_hz: float = 30.0
    """-3 dB cut-off frequency f_c, Hz (must be below the Nyquist rate 1/(2T))."""
    sample_period_s: float = 1.0 / 416.0
    """Sample period T of the filtered stream, s (one sensor set)."""

    def __post_init__(self) -> None:
        if self.order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2, got {self.order}")
        if not np.isfinite(self.sample_period_s) or self.sample_period_s <= 0.0:
            raise ValueError(f"sample_period_s must be > 0, got {self.sample_period_s}")
        nyquist = 0.5 / self.sample_period_s
        if self.order and not 0.0 < self.cutoff_hz < nyquist:
            raise ValueError(f"cutoff_hz must be in (0, {nyquist:.1f}) Hz, got {self.cutoff_hz}")


def lowpass_coefficients(cfg: LowPassConfig) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the discrete filter, a[0] = 1 (see module doc)."""
    if cfg.order == 0:
        return np.array([1.0]), np.array([1.0])
    if cfg.order == 1:
        alpha = 1.0 - np.exp(-2.0 * np.pi * cfg.cutoff_hz * cfg.sample_period_s)
        return np.array([alpha]), np.array([1.0, alpha - 1.0])
    k = np.tan(np.pi * cfg.cutoff_hz * cfg.sample_period_s)
    q = 1.0 / np.sqrt(2.0)
    norm = 1.0 / (1.0 + k / q + k * k)
    b0 = k * k * norm
    return (np.array([b0, 2.0 * b0, b0]),
            np.array([1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm]))


class LowPass:
    """Per-component IIR low-pass of a (6,) wrench (transposed direct form II).

    The first sample after construction or :meth:`reset` initialises the state
    to steady state at that value, so there is no start-up transient.
    """

    def __init__(self, cfg: LowPassConfig = LowPassConfig(), width: int = 6) -> None:
        self.cfg = cfg
        self.b, self.a = lowpass_coefficients(cfg)
        n = max(len(self.a), len(self.b)) - 1
        self.b = np.pad(self.b, (0, n + 1 - len(self.b)))
        self.a = np.pad(self.a, (0, n + 1 - len(self.a)))
        self._z = np.zeros((n, width))
        self._primed = False

    def lag_s(self) -> float:
        """Exact DC group delay, s (0 when off)."""
        k = np.arange(len(self.b))
        return float(self.cfg.sample_period_s
                     * (k @ self.b / self.b.sum() - k @ self.a / self.a.sum()))

    def reset(self) -> None:
        """Forget the state; the next sample re-initialises it."""
        self._primed = False

    def __call__(self, x) -> np.ndarray:
        """Filter one sample (width,), same units out."""
        x = np.asarray(x, dtype=float)
        n = self._z.shape[0]
        if n == 0:
            return x.copy()
        if not self._primed:
            # steady state for constant input x: y = x, z_i = sum_{j>i} (b_j - a_j) x
            for i in range(n):
                self._z[i] = (self.b[i + 1:] - self.a[i + 1:]).sum() * x
            self._primed = True
        y = self.b[0] * x + self._z[0]
        for i in range(n - 1):
            self._z[i] = self.b[i + 1] * x - self.a[i + 1] * y + self._z[i + 1]
        self._z[n - 1] = self.b[n] * x - self.a[n] * y
        return y

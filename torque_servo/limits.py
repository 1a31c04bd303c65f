"""Safety limits on the commanded joint torque gamma_d, before the servo law (pure: numpy in, numpy out).

    limiter = CommandLimiter(tau_max, rate_max)       # [N m] and [N m/s] per joint; 0 / inf: none
    tau, clamped, rated = limiter(t, tau_desired)     # t [s] of the command (plant time in lockstep)

|gamma_d| is clipped at ``tau_max`` and its change between two commands at ``rate_max`` x (t - t_prev);
``clamped`` / ``rated`` flag the joints each limit acted on (the node counts them in /diagnostics).
The first command is only clipped; a command with a time at or before the previous one may not move
at all under a rate limit (its step is clamped to zero).
"""
from __future__ import annotations

import numpy as np


class CommandLimiter:
    def __init__(self, tau_max, rate_max, n: int):
        self.tau_max = self._per_joint(tau_max, n, "torque_limit")
        self.rate_max = self._per_joint(rate_max, n, "torque_rate_limit")
        self._prev: tuple[float, np.ndarray] | None = None

    @staticmethod
    def _per_joint(v, n: int, name: str) -> np.ndarray:
        a = np.asarray(v if len(v) else [np.inf] * n, dtype=float)
        if a.shape != (n,) or np.any(np.isnan(a)) or np.any(a <= 0):
            raise ValueError(f"{name}: {n} values > 0 (or [] for none), got {list(v)}")
        return a

    def __call__(self, t: float, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.asarray(tau, dtype=float)
        out = np.clip(tau, -self.tau_max, self.tau_max)
        clamped = out != tau
        rated = np.zeros(tau.shape, dtype=bool)
        if self._prev is not None and np.any(np.isfinite(self.rate_max)):
            t0, prev = self._prev
            step = self.rate_max * max(0.0, t - t0)
            limited = np.clip(out, prev - step, prev + step)
            rated = limited != out
            out = limited
        self._prev = (t, out.copy())
        return out, clamped, rated

"""Metrics the experiments report: step response (Pfeffer Fig 9), tracking (Fig 10), tables, JSON.

Definitions (also in docs/glossary.md):
- 10-90 % rise time, overshoot (peak beyond the settled value, relative to the settled swing),
  steady-state error (mean of the settled last 20 % of each half period, relative to the
  commanded swing), settling time (10 % of the settled swing) -- of the settled square-wave response;
- response ratio: settled response swing / commanded swing [-];
- tracking peak / RMS error relative to the commanded amplitude [-];
- 10-90 % rise of a sampled step (``rise_time``): the 10 % and 90 % crossings interpolated linearly
  between samples, so a 200 Hz record resolves a rise finer than its 5 ms period;
- saturation share: the share of a joint's amplifier commands at its limit (|U| >= (1 - 1e-3) U_max)
  [-], beside the command's standard deviation [V] -- how much of the time a loop runs bang-bang.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RESPONSE_FRACTION = 0.1
"""A square wave "produces a response" when the settled measured torque swing is at least this
fraction of the commanded swing [-] (our measurable definition of the Fig 9(a) threshold)."""

SATURATED = 1e-3
"""A command within this fraction of its limit counts as saturated [-]."""


def _crossing(t: np.ndarray, a: np.ndarray, level: float) -> float:
    """Time [s] at which ``a`` first reaches ``level``, interpolated linearly between samples."""
    i = int(np.argmax(a >= level))
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - a[i - 1]) / (a[i] - a[i - 1]) * (t[i] - t[i - 1]))


def rise_time(t, y, y0: float, y1: float) -> float:
    """10-90 % rise time [s] of samples ``y`` at times ``t`` [s] stepping from y0 to y1 (crossings
    interpolated, module docstring); nan if 90 % is never reached."""
    t = np.asarray(t, dtype=float)
    a = (np.asarray(y, dtype=float) - y0) / (y1 - y0)
    if not np.any(a >= 0.9):
        return float("nan")
    return _crossing(t, a, 0.9) - _crossing(t, a, 0.1)


def saturation(u: np.ndarray, limit) -> tuple[np.ndarray, np.ndarray]:
    """(share of samples at the limit [-], standard deviation) per column of ``u`` (samples x joints),
    ``limit`` the |u| bound per column (or one for all).  No samples: NaN."""
    u = np.asarray(u, dtype=float)
    if u.ndim != 2 or not len(u):
        n = u.shape[1] if u.ndim == 2 else 0
        return np.full(n, np.nan), np.full(n, np.nan)
    at = np.abs(u) >= (1.0 - SATURATED) * np.broadcast_to(np.asarray(limit, dtype=float), u.shape[1:])
    return at.mean(axis=0), u.std(axis=0)


def square_wave(amplitude: float, half_period_s: float, n_half: int, period_s: float) -> np.ndarray:
    """+A / -A square wave starting at +A, ``n_half`` half periods, sampled every period [N.m]."""
    m = int(round(half_period_s / period_s))
    return amplitude * np.repeat(np.resize([1.0, -1.0], n_half), m)

# --------------------------------------------------------------------------- Fig 9 metrics
@dataclass
class StepMetrics:
    """Square-wave response metrics averaged over the transitions after the first half period."""

    rise_s: float
    """10-90 % rise time of the measured torque [s]."""
    overshoot: float
    """Peak beyond the settled value / step size [-]."""
    steady_state_error: float
    """|settled - A| / A, settled = mean of the last 20 % of each half period [-]."""
    response_ratio: float
    """Settled swing / commanded swing [-]."""
    settling_s: float
    """Time after the transition until the response stays within 10 % of the step of its settled value [s]."""

def step_metrics(y: np.ndarray, amplitude: float, half_period_s: float, period_s: float) -> StepMetrics:
    """Metrics of measured torque ``y`` for a ``square_wave`` of ``amplitude`` [N.m]."""
    m = int(round(half_period_s / period_s))
    n_half = y.size // m
    tail = max(m // 5, 1)
    settled = [y[h * m:(h + 1) * m][-tail:].mean() * (1 if h % 2 == 0 else -1) for h in range(n_half)]
    rises, overs, errs, settles = [], [], [], []
    for h in range(1, n_half):
        sgn = 1.0 if h % 2 == 0 else -1.0
        seg = sgn * y[h * m:(h + 1) * m]
        start, final = -settled[h - 1], settled[h]
        step = final - start
        errs.append(abs(final - amplitude) / amplitude)
        outside = np.flatnonzero(np.abs(seg - final) > 0.1 * abs(step))
        settles.append((outside[-1] + 1) * period_s if outside.size else 0.0)
        if step <= 0:
            rises.append(np.inf)
            overs.append(np.nan)
            continue
        above10 = np.flatnonzero(seg >= start + 0.1 * step)
        above90 = np.flatnonzero(seg >= start + 0.9 * step)
        rises.append((above90[0] - above10[0]) * period_s if above10.size and above90.size else np.inf)
        overs.append(max(seg.max() - final, 0.0) / step)
    ratio = np.mean([(settled[h] + settled[h - 1]) / (2 * amplitude) for h in range(1, n_half)])
    return StepMetrics(float(np.mean(rises)), float(np.nanmean(overs)) if overs else np.nan,
                       float(np.mean(errs)), float(ratio), float(np.mean(settles)))

def response_ratio(y: np.ndarray, amplitude: float, half_period_s: float, period_s: float,
                   min_t: float = 4.0) -> float:
    """Settled swing / commanded swing [-] of a ``square_wave`` response, 0 if not significant.

    Settled windows: the second half of every half period after the first. The swing counts only
    if it exceeds ``min_t`` standard errors of the window means (sensor noise and ADC steps would
    otherwise fake a response at tiny amplitudes).
    """
    m = int(round(half_period_s / period_s))
    n_half = y.size // m
    hi_w = [y[h * m + m // 2:(h + 1) * m] for h in range(1, n_half) if h % 2 == 0]
    lo_w = [y[h * m + m // 2:(h + 1) * m] for h in range(1, n_half) if h % 2 == 1]
    hi, lo = np.concatenate(hi_w), np.concatenate(lo_w)
    swing = hi.mean() - lo.mean()
    se = np.sqrt(hi.var() / hi.size + lo.var() / lo.size)
    return float(swing / (2 * amplitude)) if swing > min_t * se else 0.0

@dataclass
class TrackingMetrics:
    """Fig 10 tracking error over the last full cycle of the sinusoid."""

    peak_error: float
    """max |theta_ref - theta| / amplitude [-] (the paper's "approximately 14 percent")."""
    rms_error: float
    """rms(theta_ref - theta) / rms(theta_ref) [-]."""

def tracking_metrics(tr, amplitude: float, freq_hz: float) -> TrackingMetrics:
    """Errors of ``tr`` (a trace with t, theta, theta_ref) over its last 1/freq_hz seconds."""
    period = tr.t[1] - tr.t[0]
    m = int(round(1.0 / (freq_hz * period)))
    e = (tr.theta_ref - tr.theta)[-m:]
    return TrackingMetrics(float(np.max(np.abs(e)) / amplitude),
                           float(np.sqrt(np.mean(e**2)) / np.sqrt(np.mean(tr.theta_ref[-m:] ** 2))))

def format_table(rows: list[dict], keys: list[str]) -> str:
    def f(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)
    w = [max(len(k), *(len(f(r.get(k, ""))) for r in rows)) for k in keys]
    out = ["  ".join(k.ljust(n) for k, n in zip(keys, w))]
    out += ["  ".join(f(r.get(k, "")).ljust(n) for k, n in zip(keys, w)) for r in rows]
    return "\n".join(out)

def json_safe(x):
    """Non-finite floats -> None (strict JSON); joints are numbered from 1 in the outputs."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    return x

"""Shared pieces of the Khatib 1987 experiments: metrics, paper figures, output."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from experiments.common.metrics import json_safe, rise_time

PAPER = {"servo_rate_hz": 200.0, "dynamics_rate_hz": 100.0, "force_rise_s": 0.02, "force_steady_error": 0.12,
         "impact_speed_m_s": 4.0 * 0.0254}
"""Khatib 1987 sec. IX (COSMOS on NYMPH): 200 Hz servo / 100 Hz dynamics; square-wave force rise < 0.02 s,
steady force error < 12 %; bounce-free impact up to 4.0 in/s."""
TARGETS = {"force_rise_s": 0.02, "force_steady_error": 0.02}
"""Our targets (issue 11): rise < 0.02 s, steady error < 2 %."""


def square_wave_metrics(t, f, levels, t0: float, half: float, first: float) -> dict:
    """Per transition of a force square wave between ``levels`` starting at t0 (from ``first``): 10-90 %
    rise [s] and steady error = |mean of the last 40 % of the half period - level| / step size [-]."""
    rise, err, err_level = [], [], []
    prev = first
    for i in range(int(round((t[-1] - t0) / half))):
        tgt = levels[i % 2]
        m = (t >= t0 + i * half) & (t < t0 + (i + 1) * half)
        if m.sum() < 5:
            break
        tt, y = t[m] - (t0 + i * half), f[m]
        rise.append(rise_time(tt, y, prev, tgt))
        ss = y[tt >= 0.6 * half]
        err.append(abs(ss.mean() - tgt) / abs(tgt - prev))
        err_level.append(abs(ss.mean() - tgt) / abs(tgt))
        prev = tgt
    return {"rise_s": rise, "steady_error_of_step": err, "steady_error_of_level": err_level,
            "rise_max_s": float(np.nanmax(rise)) if rise else float("nan"),
            "steady_error_max": float(max(err)) if err else float("nan")}


def write(out: Path, name: str, data: dict) -> Path:
    p = Path(out) / f"{name}.json"
    p.write_text(json.dumps(json_safe(data), indent=2))
    return p


def plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot
    return pyplot

"""Pfeffer, Khatib & Hake 1989: control rate and computation delay (paper: 500 Hz, 0.4 ms).

500 Hz vs 1 kHz (compensators redesigned per rate), 0 vs 0.4 ms delay designed for, and 0.4 ms
not accounted for in the design: Fig 9 / Fig 10 metrics and loop margins on the full eq (19) model.

    .venv/bin/python -m experiments.pfeffer1989.rate_delay [--out DIR]
"""
from __future__ import annotations

import json
from dataclasses import replace


from force_graph import progress
from experiments.common.metrics import format_table, json_safe
from experiments.common.output import out_only
from experiments.pfeffer1989.rig import (fig9_metrics, fig10)
from torque_servo.actuator_model import ActuatorParams
from torque_servo.compensator import CompensatorCoeffs
from torque_servo.design import PAPER_DELAY, discrete_plant, loop_margins
from torque_servo.presets import paper_config, redesigned_config

KEYS = ["case", "rate_hz", "delay_s", "free_rise_s", "free_overshoot", "free_sse", "locked_sse",
        "tracking_peak_error", "gm_db_full_model", "pm_deg_full_model"]


def run_rate_delay() -> dict:
    """500 Hz vs 1 kHz, delay 0 / 0.4 ms (designed for), and 0.4 ms not accounted for in design."""
    rows = []
    p = ActuatorParams()
    cases = [
        ("eq23, 500 Hz", paper_config(0.0), 0.0),
        ("eq23, 500 Hz", paper_config(PAPER_DELAY), PAPER_DELAY),
        ("redesign, 500 Hz", redesigned_config(500.0, 0.0), 0.0),
        ("redesign, 500 Hz", redesigned_config(500.0, PAPER_DELAY), PAPER_DELAY),
        ("redesign, 1 kHz", redesigned_config(1000.0, 0.0), 0.0),
        ("redesign, 1 kHz", redesigned_config(1000.0, PAPER_DELAY), PAPER_DELAY),
    ]
    # designed for zero delay, run with the paper's 0.4 ms
    for rate in (500.0, 1000.0):
        c0 = redesigned_config(rate, 0.0)
        cases.append((f"redesign {rate:g} Hz, delay ignored in design",
                      replace(c0, computation_delay_s=PAPER_DELAY), PAPER_DELAY))
    for name, cfg, delay in progress.track(cases, "rate/delay", "case"):
        m, _ = fig9_metrics(cfg, "free")
        ml, _ = fig9_metrics(cfg, "locked")
        tm, _ = fig10(cfg)
        free = cfg.free if isinstance(cfg.free, CompensatorCoeffs) else cfg.free[0]
        marg = loop_margins(discrete_plant(p, "free", cfg.period_s, delay, "full"), free, cfg.period_s)
        rows.append({"case": name, "rate_hz": cfg.rate_hz, "delay_s": delay,
                     "free_rise_s": m.rise_s, "free_overshoot": m.overshoot, "free_sse": m.steady_state_error,
                     "locked_rise_s": ml.rise_s, "locked_overshoot": ml.overshoot, "locked_sse": ml.steady_state_error,
                     "tracking_peak_error": tm.peak_error,
                     "gm_db_full_model": marg.gain_margin_db, "pm_deg_full_model": marg.phase_margin_deg})
    return {"rows": rows}


def text(res: dict) -> str:
    return "\n".join(["Rate and computation delay (paper: 0.4 ms)", format_table(res["rows"], KEYS)])


def main(argv=None) -> int:
    out = out_only(argv, __doc__, "pfeffer1989", "rate_delay")
    res = run_rate_delay()
    print(text(res))
    (out / "rate_delay.json").write_text(json.dumps(json_safe(res), indent=2))
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Pfeffer, Khatib & Hake 1989 Fig 9: square-wave torque test on the joint-3 rig, open vs closed loop.

Effective friction (the project's own measurable metric for the paper's "no response below
1.5 N m"): the smallest square-wave amplitude whose settled measured-torque swing is at least
``RESPONSE_FRACTION`` of the commanded swing; friction reduction = 1 - closed / open.

    .venv/bin/python -m experiments.pfeffer1989.fig9 [--out DIR]
"""
from __future__ import annotations

import argparse
import json

from pathlib import Path


from force_graph import progress
from experiments.common.metrics import RESPONSE_FRACTION, format_table, json_safe
from experiments.common.output import add_out_argument, out_dir
from experiments.pfeffer1989.rig import (PAPER_FIG9, effective_friction, fig9_metrics, metrics_row, paper_dc_analysis)
from torque_servo.presets import paper_config, redesigned_config

KEYS = ["link", "case", "effective_friction_nm", "friction_reduction", "rise_s", "overshoot",
        "steady_state_error", "settling_s", "response_ratio"]


def run_fig9(amplitude: float = 1.0) -> dict:
    """Fig 9 on the free and locked rig: thresholds, metrics, traces (for plotting)."""
    res = {"definition": (f"effective friction = smallest square-wave amplitude (+-A, 0.25 s half period) whose "
                          f"settled measured-torque swing is >= {RESPONSE_FRACTION:.0%} of the commanded swing "
                          f"and significant (> 4 standard errors); metrics at A = {amplitude} N.m"),
           "paper": PAPER_FIG9, "paper_compensator_dc_analysis": paper_dc_analysis(), "rows": [], "traces": {}}
    configs = {"open loop": None, "eq23 as printed": paper_config(), "redesign 500 Hz": redesigned_config(),
               "redesign 1 kHz": redesigned_config(1000.0)}
    with progress.Bar(2 * len(configs), "fig9 rig", "case") as bar:
        for link in ("free", "locked"):
            thr_ol = effective_friction(None, link)
            for name, cfg in configs.items():
                thr = thr_ol if cfg is None else effective_friction(cfg, link)
                m, tr = fig9_metrics(cfg, link, amplitude)
                res["rows"].append({"link": link, **metrics_row(name, m, thr, None if cfg is None else thr_ol)})
                res["traces"][(link, name)] = tr
                bar.update()
    return res


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    tr = res["traces"][("free", "open loop")]
    ax[0].plot(tr.t, tr.tau_cmd, "k--", lw=0.8, label="command")
    ax[0].plot(tr.t, tr.tau_meas, label="measured, open loop")
    amp = float(abs(tr.tau_cmd).max())  # the square wave's amplitude, for the titles [N m]
    ax[0].set_title(f"(a) open loop, free link, +-{amp:g} N m square wave, 0.25 s half period")
    for name in ("eq23 as printed", "redesign 500 Hz"):
        tr = res["traces"][("free", name)]
        ax[1].plot(tr.t, tr.tau_meas, label=name)
        sl = (tr.t >= 0.24) & (tr.t < 0.34)
        ax[2].plot(tr.t[sl], tr.tau_meas[sl], ".-", label=name)
    tr = res["traces"][("free", "redesign 500 Hz")]
    ax[1].plot(tr.t, tr.tau_cmd, "k--", lw=0.8, label="command")
    sl = (tr.t >= 0.24) & (tr.t < 0.34)
    ax[2].plot(tr.t[sl], tr.tau_cmd[sl], "k--", lw=0.8)
    ax[1].set_title(f"(b) closed loop, free link, +-{amp:g} N m")
    ax[2].set_title(f"(c) closed loop, +-{amp:g} N m, expanded time scale")
    for a in ax:
        a.set_xlabel("t [s]")
        a.set_ylabel("joint torque [N m]")
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def text(res: dict) -> str:
    return "\n".join(["Fig 9 (" + res["definition"] + ")",
                      "paper: 97 % friction reduction, rise < 0.01 s, overshoot 30 %, steady-state error 7 %",
                      format_table(res["rows"], KEYS),
                      "eq (23) as printed, dc analysis: " + ", ".join(
                          f"{k}={v:.3g}" for k, v in res["paper_compensator_dc_analysis"].items())])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "fig9")
    out = out_dir(ap.parse_args(argv).out)
    res = run_fig9()
    plot(res, out / "fig9_square_wave.png")
    print(text(res))
    (out / "fig9.json").write_text(json.dumps(json_safe({k: v for k, v in res.items() if k != "traces"}), indent=2))
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

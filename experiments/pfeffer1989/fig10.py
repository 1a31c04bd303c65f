"""Pfeffer, Khatib & Hake 1989 Fig 10: 1 Hz, 0.1 rad position tracking on the rig with a lead/lag
outer loop, without and with the joint-torque inner loop (paper: ~14 % error with torque feedback).

    .venv/bin/python -m experiments.pfeffer1989.fig10 [--out DIR]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from force_graph import progress
from experiments.common.metrics import format_table, json_safe
from experiments.common.output import add_out_argument, out_dir
from experiments.pfeffer1989.rig import (FAST_OUTER, fig10)
from torque_servo.presets import paper_config, redesigned_config

KEYS = ["case", "peak_error", "rms_error", "max_abs_u_v"]


def run_fig10() -> dict:
    """Fig 10: tracking without / with the torque loop (eq 23 and our redesign)."""
    res = {"rows": [], "traces": {}, "paper_tracking_error": 0.14}
    cases = {"no torque feedback": (None, None), "eq23 as printed": (paper_config(), None),
             "redesign 500 Hz": (redesigned_config(), None), "redesign 1 kHz": (redesigned_config(1000.0), None),
             "redesign 500 Hz, 3x outer": (redesigned_config(), FAST_OUTER),
             "redesign 1 kHz, 3x outer": (redesigned_config(1000.0), FAST_OUTER)}
    for name, (cfg, outer) in progress.track(cases.items(), "fig10 rig", "case"):
        m, tr = fig10(cfg, outer=outer)
        res["rows"].append({"case": name, **asdict(m), "max_abs_u_v": float(np.max(np.abs(tr.u)))})
        if outer is None:
            res["traces"][name] = tr
    return res


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    first = next(iter(res["traces"].values()))
    ax[0].plot(first.t, first.theta_ref, "k--", lw=0.8, label="reference")
    for name, tr in res["traces"].items():
        ax[0].plot(tr.t, tr.theta, label=name)
        ax[1].plot(tr.t, tr.theta_ref - tr.theta, label=name)
    ax[0].set_ylabel("link angle [rad]")
    ax[1].set_ylabel("tracking error [rad]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title("Fig 10: 1 Hz, 0.1 rad tracking, lead/lag outer loop")
    ax[1].set_title("tracking error, 0.1 rad 1 Hz reference")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def text(res: dict) -> str:
    return "\n".join(["Fig 10 (paper: ~14 % tracking error with torque feedback)", format_table(res["rows"], KEYS)])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "fig10")
    out = out_dir(ap.parse_args(argv).out)
    res = run_fig10()
    plot(res, out / "fig10_tracking.png")
    print(text(res))
    (out / "fig10.json").write_text(json.dumps(json_safe({k: v for k, v in res.items() if k != "traces"}), indent=2))
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

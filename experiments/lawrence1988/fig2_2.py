"""Lawrence 1988 Fig 2-2: the limiting describing function l and the linearity parameter delta
versus the amplitude factor lambda (eqs (2-4), (2-5)), with the paper's check points.

    .venv/bin/python -m experiments.lawrence1988.fig2_2 [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from impedance_limits.describing import delta, limiting_df

PAPER = {"l(2 tau_o)": 0.61, "l(5 tau_o)": 0.25}
"""Sec. 3: twice the linear limit -> 61 % linear, five times -> 25 % linear."""


def run() -> dict:
    r = np.linspace(0.0, 10.0, 1001)
    return {"lambda_over_tau_o": r.tolist(), "l": limiting_df(r, 1.0).tolist(),
            "delta": delta(r, 1.0).tolist(),
            "check": {"l(2 tau_o)": float(limiting_df(2.0, 1.0)), "l(5 tau_o)": float(limiting_df(5.0, 1.0))},
            "paper": PAPER}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(p, "lawrence1988", "fig2_2")
    args = p.parse_args(argv)
    res = run()
    for k, v in res["check"].items():
        print(f"{k}: ours {v:.4f}, paper {PAPER[k]:.2f} -> {100 * v:.1f} % linear / {100 * (1 - v):.1f} % limiting")
    folder = out_dir(args.out)
    (folder / "fig2_2.json").write_text(json.dumps(res))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4))
    r = np.array(res["lambda_over_tau_o"])
    ax.plot(r, res["l"], label="l(lambda), eq (2-4)")
    ax.plot(r, np.array(res["delta"]) / (np.pi / 2), label="delta(lambda) / (pi/2), eq (2-5)")
    ax.plot([2, 5], [res["check"]["l(2 tau_o)"], res["check"]["l(5 tau_o)"]], "ko", mfc="none",
            label="paper: 0.61 at 2 tau_o, 0.25 at 5 tau_o")
    ax.set_xlabel("lambda / tau_o")
    ax.set_ylim(0, 1.05)
    ax.set_title("Lawrence Fig 2-2")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(folder / "fig2_2.png", dpi=100)
    plt.close(fig)
    progress.done([folder / "fig2_2.json", folder / "fig2_2.png"])
    return 0


if __name__ == "__main__":
    sys.exit(main())

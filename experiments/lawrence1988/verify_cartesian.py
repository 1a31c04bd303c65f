"""Lawrence 1988 sec. 4 checked in simulation: the PUMA's tool tip along base_link x.

Six-joint sim_plant (rigid joints, eq (2-2) limit on every joint, gravity off) at PUMA560_QN
under a Cartesian PD impedance law (k = 5000 N/m, b = 100 N s/m per translation); a tip force
d sin(w t) along x.  The first-harmonic tip impedance F/x is overlaid on the multi-joint
describing function: eq (4-7) solved for T_d = J^T F, mapped by (4-2).

    .venv/bin/python -m experiments.lawrence1988.verify_cartesian [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.lawrence1988.sim import CartesianSetup, run_cartesian
from impedance_limits.puma import cartesian_axis

FREQS_HZ = [1.0, 2.0, 3.3, 5.0, 8.0]
AMPS = [150.0, 600.0, 1200.0]          # tip force amplitudes d [N]
WIN = {"settle_s": 0.4, "settle_cycles": 2, "measure_cycles": 3}


def row(setup: CartesianSetup, hz: float, d: float) -> dict:
    w = 2 * np.pi * hz
    m, tr = run_cartesian(setup, w, d, **WIN)
    p = setup.predict(w, d)
    return {"f_hz": hz, "d": d, "Z_abs": abs(m.Z), "Z_deg": float(np.degrees(np.angle(m.Z))),
            "x_amp": m.theta_amp, "distortion": m.distortion, "pred_abs": abs(p["Z"]),
            "pred_deg": float(np.degrees(np.angle(p["Z"]))), "err": abs(m.Z) / abs(p["Z"]) - 1,
            "l_min": float(np.min(p["l"])), "l": p["l"].tolist(),
            "max_joint_excursion_rad": float(np.max(tr["q_excursion"])),
            "tau_prime_ratio": tr["tau_prime_ratio"].tolist()}


def run(quick: bool = False) -> dict:
    s = CartesianSetup.default()
    freqs = FREQS_HZ[1::2] if quick else FREQS_HZ
    return {"setup": {"q0": s.q0.tolist(), "k_N_per_m": float(s.K_x[0, 0]), "b_N_s_per_m": float(s.B_x[0, 0]),
                      "axis": "x"},
            "rows": [row(s, hz, d) for hz, d in progress.track([(hz, d) for d in AMPS for hz in freqs],
                                                                "verify cartesian", "run")]}


def summary(res: dict) -> str:
    keys = ["f_hz", "d", "Z_abs", "pred_abs", "err", "Z_deg", "pred_deg", "l_min", "distortion",
            "x_amp", "max_joint_excursion_rad"]
    lines = [f"Lawrence eqs (4-7), (4-2) vs sim_plant, PUMA tool tip along x: {res['setup']}",
             " ".join(f"{k:>13}" for k in keys)]
    lines += [" ".join(f"{r[k]:13.4g}" for k in keys) for r in res["rows"]]
    return "\n".join(lines)


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = CartesianSetup.default()
    f = np.geomspace(0.5, 15, 60)
    pr = cartesian_axis(s.arm(), s.K_x, s.B_x, 0, 2 * np.pi * f, AMPS)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ax[0].loglog(f, np.abs(pr["Z_c"]), "k-", lw=1.5, label="Z_c along x")
    ax[0].loglog(f, np.abs(pr["Y"]), "k--", lw=1.5, label="(Z_m + jw B_o) along x")
    for i, d in enumerate(AMPS):
        ax[0].loglog(f, np.abs(pr["Z"][i]), color=f"C{i}", label=f"eq (4-7), d = {d:g} N")
        ax[1].semilogx(f, np.degrees(np.angle(pr["Z"][i])), color=f"C{i}")
        pts = [r for r in res["rows"] if r["d"] == d]
        ax[0].loglog([r["f_hz"] for r in pts], [r["Z_abs"] for r in pts], "o", color=f"C{i}", mfc="none")
        ax[1].semilogx([r["f_hz"] for r in pts], [r["Z_deg"] for r in pts], "o", color=f"C{i}", mfc="none")
        ax[2].plot([r["max_joint_excursion_rad"] for r in pts], [100 * r["err"] for r in pts], "o",
                   color=f"C{i}", label=f"d = {d:g} N")
    ax[0].set_ylabel("|F / x| [N/m]")
    ax[0].set_title("(a) tip impedance along x: prediction (lines), sim (o)")
    ax[0].legend(fontsize=7)
    ax[1].set_ylabel("phase [deg]")
    ax[1].set_title("(b) phase")
    for a in ax[:2]:
        a.set_xlabel("frequency [Hz]")
    ax[2].axhspan(-10, 10, color="C0", alpha=0.08)
    ax[2].set_xlabel("largest joint excursion |q - q0| [rad]")
    ax[2].set_ylabel("|Z| sim / prediction - 1 [%]")
    ax[2].set_title("(c) error vs joint excursion (eq (4-8) is about q0)")
    ax[2].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer frequencies")
    p.add_argument("--no-plots", action="store_true")
    add_out_argument(p, "lawrence1988", "verify_cartesian")
    args = p.parse_args(argv)
    res = run(args.quick)
    print(summary(res))
    folder = out_dir(args.out)
    (folder / "verify_cartesian.json").write_text(json.dumps(res))
    if not args.no_plots:
        plot(res, folder / "verify_cartesian.png")
    progress.done([folder])
    return 0


if __name__ == "__main__":
    sys.exit(main())

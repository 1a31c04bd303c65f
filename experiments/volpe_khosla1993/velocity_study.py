"""Sec. 6.1 / Fig 7: the n-sample velocity (eq 27) at 300 Hz, its lag and the damping it leaves.

    .venv/bin/python -m experiments.volpe_khosla1993.velocity_study [--out DIR]

Prints, for n = 1, 3, 5, 10: the filter's phase lag at the 12 Hz contact oscillation (alone and
with one period of computation delay), and the damping ratio of a mass on the 1e4 N/m surface
(m chosen so the contact mode is at 12 Hz, as in the paper's Fig 7) with K_v = 10 N s/m active
damping from that velocity -- the exact discrete closed loop.  Writes velocity_study.json,
fig7_velocity_lag.png and velocity_damping.png.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from opspace_controller.strategies.velocity import (NSampleVelocity, contact_closed_loop, damping_ratio,
                                                    phase_lag_deg)

RATE_HZ = 300.0
F_CONTACT_HZ = 12.0
K_ENV = 1.0e4
K_V = 10.0
NS = (1, 3, 5, 10)
PAPER = "about 45 deg at 12 Hz for a 0.01 s delay; n = 10 'would put the velocity in phase with the position'"


def study(rate_hz: float = RATE_HZ, f_hz: float = F_CONTACT_HZ, k_env: float = K_ENV, k_v: float = K_V) -> dict:
    t = 1.0 / rate_hz
    m = k_env / (2 * np.pi * f_hz) ** 2
    ideal = k_v / (2 * np.sqrt(k_env * m))
    rows = []
    for n in NS:
        z0, f0 = damping_ratio(contact_closed_loop(m, k_env, k_v, n, t), t, f_hz)
        z1, _ = damping_ratio(contact_closed_loop(m, k_env, k_v, n, t, delay_periods=1), t, f_hz)
        rows.append({"n": n, "delay_s": n * t / 2, "lag_deg": phase_lag_deg(n, t, f_hz),
                     "lag_with_1_period_deg": phase_lag_deg(n, t, f_hz, extra_delay_s=t),
                     "zeta": z0, "zeta_with_1_period": z1, "freq_hz": f0})
    return {"rate_hz": rate_hz, "f_contact_hz": f_hz, "k_env": k_env, "mass_kg": m, "k_v": k_v,
            "zeta_ideal": ideal, "rows": rows, "paper": PAPER}


def print_table(res: dict) -> None:
    print(f"eq (27) at {res['rate_hz']:.0f} Hz; contact mode {res['f_contact_hz']:.0f} Hz "
          f"(m = {res['mass_kg']:.2f} kg on {res['k_env']:.0e} N/m), K_v = {res['k_v']:g} N s/m, "
          f"ideal zeta = {res['zeta_ideal']:.4f}")
    print(f"{'n':>3} {'delay ms':>9} {'lag deg':>8} {'+1 period':>10} {'zeta':>8} {'zeta +1 per':>12}")
    for r in res["rows"]:
        print(f"{r['n']:>3} {1e3 * r['delay_s']:9.2f} {r['lag_deg']:8.1f} {r['lag_with_1_period_deg']:10.1f} "
              f"{r['zeta']:8.4f} {r['zeta_with_1_period']:12.4f}")
    print(f"paper: {res['paper']}")


def plot(res: dict, out) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_s = 1.0 / res["rate_hz"]
    tt = np.arange(0, 0.5, t_s)
    w = 2 * np.pi * res["f_contact_hz"]
    x = 1e-3 * np.exp(-1.0 * tt) * np.sin(w * tt)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(tt, 1e3 * x, "k")
    ax[0].set_ylabel("position [mm]")
    ax[1].plot(tt, np.gradient(x, tt), "k", lw=2, label="true velocity")
    for n in (3, 5, 10):
        est = NSampleVelocity(n, t_s)
        ax[1].step(tt, [est([xi])[0] for xi in x], where="post", label=f"eq (27), n = {n}")
    ax[1].set_ylabel("velocity [m/s]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    ax[0].set_title(f"Fig 7 analogue: {res['f_contact_hz']:.0f} Hz contact oscillation, 300 Hz sampling")
    fig.tight_layout()
    fig.savefig(out / "fig7_velocity_lag.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    ns = [r["n"] for r in res["rows"]]
    ax.plot(ns, [r["zeta"] for r in res["rows"]], "o-", label="eq (27) velocity")
    ax.plot(ns, [r["zeta_with_1_period"] for r in res["rows"]], "s--", label="+ one period delay")
    ax.axhline(res["zeta_ideal"], color="k", lw=0.8, label="ideal velocity")
    ax.axhline(0, color="r", lw=0.8)
    ax.set_xlabel("n (samples averaged)")
    ax.set_ylabel("damping ratio of the contact mode")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "velocity_damping.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "volpe_khosla1993", "velocity_study")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    res = study()
    print_table(res)
    (out / "velocity_study.json").write_text(json.dumps(res, indent=1))
    plot(res, out)
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

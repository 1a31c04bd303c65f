"""Lawrence 1988 sec. 3 design scenario on PUMA joint 3: does the actuator keep a desired Z_c
linear for a disturbance envelope, the largest linear stiffness per amplitude, and the gear-ratio
trade-off (stall torque ~ N, back-EMF damping and rotor inertia ~ N^2) for Pfeffer's joint-3 motor.

    .venv/bin/python -m experiments.lawrence1988.design_gear [--out DIR] [--zc k=2000,b=40,m=1.3]
        [--envelope 60] [--freq 0.2:30:60]
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.lawrence1988.impedance_limits import parse_freq
from impedance_limits.describing import JointLimits, MassSpringDamper
from impedance_limits.design import (
    gear_ratio_sweep,
    keep_linear,
    linear_stiffness_ranges,
    stiffness_bound,
)
from impedance_limits.puma import (
    amplifier_torque,
    joint_actuator,
    joint_open_loop,
    puma_at,
)
from robot_models import puma560_drives

RATIOS = np.geomspace(10, 250, 41)
SHOW = [20.0, 35.0, 53.37063, 80.0, 150.0]
AMPS = [30.0, 60.0, 90.0, 150.0, 300.0]


def run(zc_text: str, envelope: float, w: np.ndarray) -> dict:
    drive = puma560_drives()[2]
    il = float(puma_at().M_o[2, 2] - drive.gear_ratio ** 2 * drive.motor_inertia)
    zm, act = joint_open_loop(drive, il), joint_actuator(drive)
    zc = MassSpringDamper.parse(zc_text, default_m=zm.m)
    kl = keep_linear(zm, zc, act, w, envelope)
    kl_amp = keep_linear(zm, zc, act, w, envelope, amp_torque=amplifier_torque(drive))
    res = {"link_inertia": il, "Z_m": str(zm), "Z_c": str(zc), "tau_o": act.tau_o, "beta_o": act.beta_o,
           "envelope_N_m": envelope,
           "keep_linear": {"ok": kl["ok"], "worst_hz": kl["worst_omega"] / (2 * np.pi),
                           "worst_margin": kl["worst_margin"]},
           "keep_linear_with_amplifier_clip": {"ok": kl_amp["ok"], "worst_hz": kl_amp["worst_omega"] / (2 * np.pi),
                                               "worst_margin": kl_amp["worst_margin"],
                                               "amp_torque": amplifier_torque(drive)},
           "k_linear_ranges": {f"{d:g}": linear_stiffness_ranges(zm, act, w, d, zc.b, zc.m) for d in AMPS},
           "Z_max_at_lowest": {f"{d:g}": float(stiffness_bound(zm, act, w[:1], d)["Z_max"][0]) for d in AMPS},
           "sweep": gear_ratio_sweep(drive, il, zc, w, envelope, RATIOS),
           "f_hz": (w / (2 * np.pi)).tolist(),
           "d_max_curves": {f"{n:g}": JointLimits(joint_open_loop(drive, il, n), zc,
                                                   joint_actuator(drive, n)).d_max(w).tolist() for n in SHOW}}
    hi = w[-1:]
    res["Z_min_high"] = [float(stiffness_bound(joint_open_loop(drive, il, n), joint_actuator(drive, n), hi,
                                               envelope)["Z_min"][0]) for n in RATIOS]
    return res


def text(res: dict) -> str:
    kl, ka = res["keep_linear"], res["keep_linear_with_amplifier_clip"]
    best = max(res["sweep"], key=lambda r: r["d_max_min"])
    return "\n".join([
        (f"PUMA joint 3: Z_m {res['Z_m']}, tau_o {res['tau_o']:.1f} N m, beta_o {res['beta_o']:.2f} N m s/rad; "
        f"Z_c {res['Z_c']}"),
        (f"flat envelope d = {res['envelope_N_m']:g} N m over {res['f_hz'][0]:g}-{res['f_hz'][-1]:g} Hz: "
        f"linear (eq 3-4) {kl['ok']} (worst {kl['worst_hz']:.2f} Hz, margin {kl['worst_margin']:.2f}); "
        f"with the 10 V amplifier clip ({ka['amp_torque']:.1f} N m) {ka['ok']} (margin {ka['worst_margin']:.2f})"),
        f"stiffness ranges keeping eq (3-4) over the band (b = {res['Z_c'].split(',')[1][2:]}) [N m/rad]: " +
        "; ".join(f"d={k}: " + (", ".join(f"{a:.4g}-{b:.4g}" for a, b in v) or "none")
                  for k, v in res["k_linear_ranges"].items()),
        f"any-controller upper bound on |Z| at {res['f_hz'][0]:g} Hz [N m/rad]: " +
        ", ".join(f"d={k}: {v:.4g}" for k, v in res["Z_max_at_lowest"].items()),
        (f"gear ratio with the widest linear envelope for this Z_c: N = {best['N']:.1f} "
        f"(min d_max {best['d_max_min']:.1f} N m at {best['omega_worst'] / (2 * np.pi):.2f} Hz; PUMA: 53.4)"),
        " ".join(f"{k:>12}" for k in ("N", "tau_o", "beta_o", "inertia", "d_max_min", "k_lin_max"))] +
        [" ".join(f"{r[k]:12.4g}" for k in ("N", "tau_o", "beta_o", "inertia", "d_max_min", "k_linear_max"))
         for r in res["sweep"][::5]])


def plot(res: dict, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.3))
    for n, c in res["d_max_curves"].items():
        ax[0].loglog(res["f_hz"], c, label=f"N = {float(n):.1f}")
    ax[0].axhline(res["envelope_N_m"], color="k", ls=":", label="envelope")
    ax[0].set_xlabel("frequency [Hz]")
    ax[0].set_ylabel("d_max [N m], eq (3-4)")
    ax[0].set_title(f"(a) keep-linear envelope, Z_c {res['Z_c']}", fontsize=9)
    ax[0].legend(fontsize=7)
    n = [r["N"] for r in res["sweep"]]
    ax[1].loglog(n, [r["d_max_min"] for r in res["sweep"]], label="min over band of d_max (eq 3-4)")
    ax[1].loglog(n, [r["tau_o"] for r in res["sweep"]], "--", label="stall torque N tau_o,m")
    ax[1].loglog(n, [r["amp_torque"] for r in res["sweep"]], ":", label="amplifier clip N k_m g_a 10 V")
    ax[1].axvline(53.37, color="k", lw=0.8)
    ax[1].set_xlabel("gear ratio N (PUMA joint 3: 53.4)")
    ax[1].set_ylabel("[N m]")
    ax[1].set_title("(b) linear range vs gear ratio")
    ax[1].legend(fontsize=7)
    ax[2].loglog(n, [r["Z_max_at_w0"] for r in res["sweep"]],
                 label=f"upper bound |Z| at {res['f_hz'][0]:g} Hz (stiffness)")
    ax[2].loglog(n, res["Z_min_high"], label=f"lower bound |Z| at {res['f_hz'][-1]:g} Hz")
    ax[2].axvline(53.37, color="k", lw=0.8)
    ax[2].set_xlabel("gear ratio N")
    ax[2].set_ylabel("|Z| [N m/rad]")
    ax[2].set_title(f"(c) any-controller bounds at d = {res['envelope_N_m']:g} N m", fontsize=9)
    ax[2].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--zc", default="k=2000,b=40", help="desired Z_c, k=..,b=..[,m=..] (m: natural inertia)")
    p.add_argument("--envelope", type=float, default=150.0, help="flat disturbance envelope d [N m]")
    p.add_argument("--freq", default="0.2:30:60", help="start:stop:n [Hz]")
    add_out_argument(p, "lawrence1988", "design_gear")
    args = p.parse_args(argv)
    try:
        if not np.isfinite(args.envelope) or args.envelope <= 0:
            raise ValueError("--envelope must be > 0")
        res = run(args.zc, args.envelope, parse_freq(args.freq))
    except ValueError as e:
        print(f"design_gear: error: {e}", file=sys.stderr)
        return 2
    print(text(res))
    folder = out_dir(args.out)
    (folder / "design_gear.json").write_text(json.dumps(res, default=lambda x: str(x)))
    plot(res, folder / "design_gear.png")
    progress.done([folder / "design_gear.json", folder / "design_gear.png"])
    return 0


if __name__ == "__main__":
    sys.exit(main())

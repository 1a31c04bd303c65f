"""Achievable impedance under the PUMA's actuator torque/speed limits (Lawrence 1988): ``fgraph
impedance-limits`` (entry point of the ``force_graph.verbs`` group; the Lawrence experiment runs the
same with its output folder, experiments.lawrence1988.impedance_limits).

For one joint of the PUMA 560 (others locked, at a configuration) or one Cartesian axis of the
tool tip, a desired impedance Z_c, a frequency range and disturbance amplitudes, prints the
keep-it-linear envelope d_max(w) (eq (3-4)), the describing-function impedance |Z(jw)| of eq (3-5)
/ (4-7) for each amplitude, and the design checks of section 3; writes ``bode.png`` (|Z| and phase
beside Z_c and Z_m + jw beta_o), ``envelope.png`` (d_max(w) with the amplitudes) and
``impedance_limits.json`` to --out.

    fgraph impedance-limits --joint 3 --zc k=2000,b=40 --freq 0.2:50:60 --amplitudes 50,100,200,400
    fgraph impedance-limits --cartesian x --zc k=5000,b=100 --amplitudes 200,700,1500
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from force_graph import progress
from impedance_limits.describing import FOUR_OVER_PI, JointLimits, MassSpringDamper
from impedance_limits.design import (
    keep_linear,
    linear_stiffness_ranges,
    stiffness_bound,
)
from impedance_limits.puma import (
    amplifier_torque,
    cartesian_axis,
    cartesian_pd_gains,
    joint_actuator,
    joint_open_loop,
    puma_at,
)
from robot_models import PUMA560_QN, puma560_drives

AXES = {"x": 0, "y": 1, "z": 2}
DEFAULT_OUT = Path("out") / "impedance_limits"
"""--out by default: in the current folder."""


def _floats(text: str, name: str, n: int | None = None) -> np.ndarray:
    try:
        v = np.array([float(x) for x in str(text).split(",") if x.strip()], dtype=float)
    except ValueError:
        raise ValueError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if v.size == 0 or (n is not None and v.size != n) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: expected {n or 'one or more'} finite numbers, got {text!r}")
    return v


def parse_freq(text: str) -> np.ndarray:
    """``start:stop:n`` [Hz], log-spaced, or a comma list [Hz]; returns w [rad/s]."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"--freq: expected start:stop:n [Hz], got {text!r}")
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo <= 0 or hi < lo or n < 1:
            raise ValueError(f"--freq {text!r}: frequency range is empty (need 0 < start <= stop, n >= 1)")
        f = np.geomspace(lo, hi, n)
    else:
        f = _floats(text, "--freq")
        if np.any(f <= 0):
            raise ValueError("--freq: frequencies must be > 0 Hz")
    return 2 * np.pi * f


def build_parser(default_out: Path = DEFAULT_OUT) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fgraph impedance-limits", description=__doc__.split("\n\n")[0],
                                epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--joint", type=int, default=3, help="PUMA joint 1..6, others locked (default 3)")
    where.add_argument("--cartesian", choices=sorted(AXES), help="tool-tip axis of base_link instead of a joint")
    p.add_argument("--q", default=None, help="configuration, 6 comma-separated angles [rad] (default PUMA560_QN)")
    p.add_argument("--zc", default="k=2000,b=40",
                   help="desired impedance k=..,b=..[,m=..]: joint [N m/rad, N m s/rad, kg m^2]; Cartesian "
                        "[N/m, N s/m] (m: natural inertia when omitted; Cartesian: always natural)")
    p.add_argument("--freq", default="0.2:50:60", help="start:stop:n [Hz], log-spaced, or a list [Hz]")
    p.add_argument("--amplitudes", default="50,100,200,400", help="disturbance amplitudes d [N m] or [N]")
    p.add_argument("--gear-ratio", type=float, default=None, help="joint mode: replace the drive's gear ratio N")
    p.add_argument("--rot-scale", type=float, default=0.1,
                   help="Cartesian mode: rotational gains = translational x r^2, r [m] (default 0.1)")
    p.add_argument("--no-plots", action="store_true", help="print and write JSON only")
    p.add_argument("--out", type=Path, default=default_out, help=f"output folder (default: {default_out})")
    return p


def analyse_joint(args, w: np.ndarray, amps: np.ndarray) -> dict:
    q = PUMA560_QN if args.q is None else _floats(args.q, "--q", 6)
    if not 1 <= args.joint <= 6:
        raise ValueError(f"--joint must be 1..6, got {args.joint}")
    i = args.joint - 1
    drive = puma560_drives()[i]
    arm = puma_at(q)
    link_inertia = float(arm.M_o[i, i] - drive.gear_ratio ** 2 * drive.motor_inertia)
    zm = joint_open_loop(drive, link_inertia, args.gear_ratio)
    act = joint_actuator(drive, args.gear_ratio)
    zc = MassSpringDamper.parse(args.zc, default_m=zm.m)
    jl = JointLimits(zm, zc, act)
    res = {"mode": f"joint {args.joint}", "units": ("N m", "N m/rad", "rad"), "q": list(map(float, q)),
           "Z_m": str(zm), "Z_c": str(zc), "tau_o": act.tau_o, "beta_o": act.beta_o,
           "amp_torque": amplifier_torque(drive, args.gear_ratio),
           "omega": w, "amplitudes": amps, "Z_c_w": zc(w), "Y_w": jl.extreme(w), "d_max": jl.d_max(w),
           "Z": np.empty((amps.size, w.size), complex), "l": np.empty((amps.size, w.size))}
    for k, d in enumerate(amps):
        sol = jl.at_disturbance(w, d)
        res["Z"][k], res["l"][k] = sol["Z"], sol["l"]
    # design checks of sec. 3, for a flat envelope at the largest amplitude
    kl = keep_linear(zm, zc, act, w, float(amps.max()), amp_torque=res["amp_torque"])
    res["design"] = {
        "flat_envelope_N_m": float(amps.max()), "linear_eq3_4": bool(np.all(res["d_max"] >= amps.max())),
        "linear_with_amplifier_clip": kl["ok"], "worst_hz": kl["worst_omega"] / (2 * np.pi),
        "worst_margin": kl["worst_margin"],
        "k_linear_ranges": {f"{d:g}": linear_stiffness_ranges(zm, act, w, d, zc.b, zc.m) for d in amps},
        "Z_max_at_lowest_freq": {f"{d:g}": float(stiffness_bound(zm, act, w[:1], d)["Z_max"][0]) for d in amps},
        "four_tau_o_over_pi": FOUR_OVER_PI * act.tau_o}
    return res


def analyse_cartesian(args, w: np.ndarray, amps: np.ndarray) -> dict:
    q = PUMA560_QN if args.q is None else _floats(args.q, "--q", 6)
    zc = MassSpringDamper.parse(args.zc, default_m=0.0)
    if zc.m != 0.0:
        raise ValueError("--zc: Cartesian mode keeps the arm's own inertia (PD law); omit m")
    if not np.isfinite(args.rot_scale) or args.rot_scale <= 0:
        raise ValueError("--rot-scale must be > 0")
    arm = puma_at(q)
    K, B = cartesian_pd_gains(zc.k, zc.b, args.rot_scale)
    r = cartesian_axis(arm, K, B, AXES[args.cartesian], w, amps)
    return {"mode": f"Cartesian {args.cartesian}", "units": ("N", "N/m", "m"), "q": list(map(float, q)),
            "Z_c": f"k={zc.k:g} N/m, b={zc.b:g} N s/m, rotations x {args.rot_scale:g}^2 m^2",
            "tip_position": list(map(float, arm.tip_position)), "T_o": list(map(float, arm.T_o)),
            "B_o": list(map(float, arm.B_o)), "omega": w, "amplitudes": amps, "Z_c_w": r["Z_c"],
            "Y_w": r["Y"], "d_max": r["d_max"], "joint_limiting": r["joint_limiting"] + 1,
            "Z": r["Z"], "l": r["l"].min(axis=2)}


def text(res: dict) -> str:
    f_u, z_u, _ = res["units"]
    head = [f"Lawrence 1988, {res['mode']} at q = {np.round(res['q'], 3).tolist()} rad",
            "Z_c " + res["Z_c"] + (f"; Z_m {res['Z_m']}; tau_o {res['tau_o']:.1f} N m, beta_o "
                                   f"{res['beta_o']:.2f} N m s/rad" if "Z_m" in res else "")]
    cols = ["f [Hz]", f"|Z_c| [{z_u}]", f"|Zm+jwBo| [{z_u}]", f"d_max [{f_u}]"] + \
        [f"|Z| d={d:g}" for d in res["amplitudes"]] + [f"l d={d:g}" for d in res["amplitudes"]]
    rows = [" ".join(f"{c:>14}" for c in cols)]
    for j in range(res["omega"].size):
        vals = [res["omega"][j] / (2 * np.pi), abs(res["Z_c_w"][j]), abs(res["Y_w"][j]), res["d_max"][j]]
        vals += list(np.abs(res["Z"][:, j])) + list(res["l"][:, j])
        rows.append(" ".join(f"{v:14.4g}" for v in vals))
    out = head + ["envelope, eq (3-4)" + (" (multi-joint)" if "joint_limiting" in res else "") +
                  "; |Z|: describing function, eq (3-5)/(4-7); l: smallest l_i"] + rows
    if "design" in res:
        ds = res["design"]
        out += [(f"design (flat envelope d = {ds['flat_envelope_N_m']:g} N m): linear by eq (3-4): "
                f"{ds['linear_eq3_4']}; with the amplifier clip ({res['amp_torque']:.1f} N m): "
                f"{ds['linear_with_amplifier_clip']} (worst {ds['worst_hz']:.2f} Hz, margin {ds['worst_margin']:.2f})"),
                "stiffness ranges keeping eq (3-4) over the band, same b and m [N m/rad]: " + "; ".join(
                    f"d={k}: " + (", ".join(f"{a:.4g}-{b:.4g}" for a, b in v) or "none")
                    for k, v in ds["k_linear_ranges"].items()),
                f"controller-independent upper bound on |Z| at {res['omega'][0] / (2 * np.pi):.3g} Hz "
                f"[N m/rad] (inf while d <= 4 tau_o/pi = {ds['four_tau_o_over_pi']:.1f} N m): " + ", ".join(
                    f"d={k}: {v:.4g}" for k, v in ds["Z_max_at_lowest_freq"].items())]
    else:
        out.append("first joint to clip: " + ", ".join(
            sorted({f"joint {int(j)}" for j in res["joint_limiting"]})))
    return "\n".join(out)


def plot(res: dict, folder: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = res["omega"] / (2 * np.pi)
    f_u, z_u, _ = res["units"]
    fig, ax = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True)
    ax[0].loglog(f, np.abs(res["Z_c_w"]), "k-", lw=2, label="Z_c (linear design)")
    ax[0].loglog(f, np.abs(res["Y_w"]), "k--", lw=2, label="Z_m + jw beta_o (limit)")
    ax[1].semilogx(f, np.degrees(np.angle(res["Z_c_w"])), "k-", lw=2)
    ax[1].semilogx(f, np.degrees(np.angle(res["Y_w"])), "k--", lw=2)
    for d, z in zip(res["amplitudes"], res["Z"]):
        ax[0].loglog(f, np.abs(z), label=f"Z, d = {d:g} {f_u}")
        ax[1].semilogx(f, np.degrees(np.angle(z)))
    ax[0].set_ylabel(f"|Z(jw)| [{z_u}]")
    ax[1].set_ylabel("phase [deg]")
    ax[1].set_xlabel("frequency [Hz]")
    ax[0].set_title(f"Lawrence eq (3-5): describing-function impedance, {res['mode']}")
    ax[0].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.tight_layout()
    p1 = folder / "bode.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7.5, 4))
    ax.loglog(f, res["d_max"], "k-", lw=2, label="d_max(w), eq (3-4): linear below")
    for d in res["amplitudes"]:
        ax.axhline(d, lw=0.8, ls=":", color="C1")
    ax.fill_between(f, res["d_max"], np.max(res["amplitudes"]) * 3, color="C3", alpha=0.1,
                    label="actuator limits (describing function)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"disturbance amplitude d [{f_u}]")
    ax.set_title(f"keep-it-linear envelope, {res['mode']}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    p2 = folder / "envelope.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return [p1, p2]


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, complex):
        return {"abs": abs(x), "phase_deg": float(np.degrees(np.angle(x)))}
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)
    return x


def main(argv=None, default_out: Path = DEFAULT_OUT) -> int:
    args = build_parser(default_out).parse_args(argv)
    try:
        w = parse_freq(args.freq)
        amps = _floats(args.amplitudes, "--amplitudes")
        if np.any(amps <= 0):
            raise ValueError("--amplitudes: disturbance amplitudes must be > 0")
        res = analyse_cartesian(args, w, amps) if args.cartesian else analyse_joint(args, w, amps)
    except ValueError as e:
        print(f"impedance-limits: error: {e}", file=sys.stderr)
        return 2
    print(text(res))                                # one row per frequency asked for
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "impedance_limits.json").write_text(json.dumps(_jsonable(res), indent=1))
    plots = [] if args.no_plots else plot(res, folder)
    progress.done([folder / "impedance_limits.json", *plots])
    return 0


if __name__ == "__main__":
    sys.exit(main())

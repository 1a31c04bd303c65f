"""Lawrence 1988 eq (3-5) checked in simulation: PUMA joint 3 under a joint impedance law.

sim_plant with the eq (2-2) torque/speed limit on, sinusoidal disturbance torques of growing
amplitude at several frequencies; the first-harmonic impedance identified from the simulated
motion is overlaid on the describing-function prediction.  Three sets:

- ``rigid``: Lawrence's model (rigid joint) -- where the describing function should hold;
- ``flexible``: the same law on the flexible-shaft plant (motor-side encoder feedback), linear
  amplitude, 5-25 Hz: the rigid Z_m of eq (4-9) misses the shaft mode;
- ``low_freq``: 0.3 Hz, d just above tau_o: Z_m gives no low-pass filtering, the motion is far
  from sinusoidal and the describing-function assumption fails.

    .venv/bin/python -m experiments.lawrence1988.verify_joint [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.lawrence1988.sim import JointSetup, predict_joint, run_joint

FREQS_HZ = [0.5, 1.0, 2.0, 3.3, 5.0, 8.0, 12.0]
AMPS = [40.0, 120.0, 250.0]                       # disturbance amplitudes d [N m]
FLEX_HZ = [5.0, 10.0, 15.0, 20.0, 25.0]
FLEX_AMP = 30.0
LOW_HZ, LOW_AMPS = 0.3, [95.0, 110.0, 130.0, 200.0]
WIN = {"settle_s": 0.4, "settle_cycles": 2, "measure_cycles": 3}


TRACES = {("low_freq", LOW_HZ, 110.0), ("rigid", 3.3, 250.0)}


def row(setup: JointSetup, hz: float, d: float, rigid: bool, case: str) -> dict:
    m, tr = run_joint(setup, 2 * np.pi * hz, d, rigid=rigid, **WIN)
    p = predict_joint(setup, m)
    out = {"case": case, "f_hz": hz, "d": d, "Z_abs": abs(m.Z), "Z_deg": float(np.degrees(np.angle(m.Z))),
            "a": m.theta_amp, "distortion": m.distortion, "peak_tau_prime_ratio": m.peak_torque_ratio,
            "pred_abs_at_a": abs(p["Z_at_motion"]), "pred_deg_at_a": float(np.degrees(np.angle(p["Z_at_motion"]))),
            "l_at_a": p["l_at_motion"], "pred_abs_at_d": abs(p["Z_at_d"]), "l_at_d": p["l_at_d"],
            "err_at_a": abs(m.Z) / abs(p["Z_at_motion"]) - 1, "err_at_d": abs(m.Z) / abs(p["Z_at_d"]) - 1,
            "multiple_df_solutions": p["multiple"]}
    if (case, hz, d) in TRACES:
        t0, t1 = tr["window"]
        sel = (tr["t"] >= t0) & (tr["t"] < t1)
        out["trace"] = {"t": (tr["t"][sel] - t0).tolist(), "theta": tr["theta"][sel].tolist(),
                        "tau_a": tr["tau_a"][sel].tolist()}
    return out


def run(quick: bool = False) -> dict:
    s = JointSetup.default()
    freqs = FREQS_HZ[1::2] if quick else FREQS_HZ
    runs = [(hz, d, True, "rigid") for d in AMPS for hz in freqs]
    runs += [(hz, FLEX_AMP, False, "flexible") for hz in (FLEX_HZ[::2] if quick else FLEX_HZ)]
    runs += [(LOW_HZ, d, True, "low_freq") for d in (LOW_AMPS[1:2] if quick else LOW_AMPS)]
    rows = [row(s, *r) for r in progress.track(runs, "verify joint", "run")]
    return {"setup": {"Z_m": str(s.limits.Zm), "Z_c": str(s.limits.Zc), "tau_o": s.limits.act.tau_o,
                      "beta_o": s.limits.act.beta_o, "link_inertia": s.link_inertia},
            "rows": rows}


def summary(res: dict) -> str:
    keys = ["case", "f_hz", "d", "Z_abs", "pred_abs_at_a", "err_at_a", "pred_abs_at_d", "err_at_d",
            "Z_deg", "pred_deg_at_a", "l_at_a", "distortion"]
    lines = ["Lawrence eq (3-5) vs sim_plant, PUMA joint 3: " + ", ".join(f"{k} {v}" for k, v in res["setup"].items()),
             " ".join(f"{k:>13}" for k in keys)]
    for r in res["rows"]:
        lines.append(" ".join(f"{r[k]:>13}" if isinstance(r[k], str) else f"{r[k]:13.4g}" for k in keys))
    rig = [r for r in res["rows"] if r["case"] == "rigid"]
    lines.append(f"rigid: max |err| at measured amplitude {max(abs(r['err_at_a']) for r in rig):.3f}, "
                 f"at the disturbance amplitude {max(abs(r['err_at_d']) for r in rig):.3f} ({len(rig)} runs)")
    return "\n".join(lines)


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = JointSetup.default()
    f = np.geomspace(0.2, 30, 120)
    w = 2 * np.pi * f
    rows = res["rows"]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
    a = ax[0, 0]
    a.loglog(f, np.abs(s.limits.Zc(w)), "k-", lw=1.5, label="Z_c")
    a.loglog(f, np.abs(s.limits.extreme(w)), "k--", lw=1.5, label="Z_m + jw beta_o")
    for i, d in enumerate(AMPS):
        z = s.limits.at_disturbance(w, d)["Z"]
        a.loglog(f, np.abs(z), color=f"C{i}", label=f"eq (3-5), d = {d:g} N m")
        ax[0, 1].semilogx(f, np.degrees(np.angle(z)), color=f"C{i}")
        pts = [r for r in rows if r["case"] == "rigid" and r["d"] == d]
        a.loglog([r["f_hz"] for r in pts], [r["Z_abs"] for r in pts], "o", color=f"C{i}", mfc="none")
        ax[0, 1].semilogx([r["f_hz"] for r in pts], [r["Z_deg"] for r in pts], "o", color=f"C{i}", mfc="none")
    flex = [r for r in rows if r["case"] == "flexible"]
    a.loglog([r["f_hz"] for r in flex], [r["Z_abs"] for r in flex], "x", color="C3", ms=8,
             label=f"flexible plant, d = {FLEX_AMP:g} N m")
    a.set_title("(a) |Z|: eq (3-5) (lines), sim (o rigid, x flexible)")
    a.set_ylabel("|Z| [N m/rad]")
    a.legend(fontsize=7)
    ax[0, 1].set_title("(b) phase of Z (o: sim, rigid)")
    ax[0, 1].set_ylabel("[deg]")
    for a in ax[0, :2]:
        a.set_xlabel("frequency [Hz]")
    # (c) growing amplitude at low frequency
    a = ax[0, 2]
    dd = np.geomspace(20, 400, 200)
    for hz, c in ((LOW_HZ, "C2"), (0.5, "C4"), (1.0, "C5")):
        z = np.array([abs(s.limits.at_disturbance(2 * np.pi * hz, x)["Z"][0]) for x in dd])
        a.loglog(dd, z, color=c, label=f"eq (3-5), {hz:g} Hz")
        pts = [r for r in rows if r["f_hz"] == hz and r["case"] != "flexible"]
        a.loglog([r["d"] for r in pts], [r["Z_abs"] for r in pts], "o", color=c, mfc="none")
    tau_o = s.limits.act.tau_o
    a.axvline(tau_o, color="k", lw=0.8, ls=":")
    a.axvline(4 * tau_o / np.pi, color="k", lw=0.8, ls="--")
    from matplotlib.ticker import NullFormatter
    a.xaxis.set_minor_formatter(NullFormatter())
    a.yaxis.set_minor_formatter(NullFormatter())
    a.set_xlabel("disturbance amplitude d [N m] (dotted tau_o, dashed 4 tau_o/pi)")
    a.set_ylabel("|Z| [N m/rad]")
    a.set_title("(c) growing amplitude, low frequency (o: sim)")
    a.legend(fontsize=7)
    # (d) error vs harmonic distortion
    a = ax[1, 0]
    style = {"rigid": ("o", "C0"), "flexible": ("x", "C3"), "low_freq": ("s", "C2")}
    for r in rows:
        mk, c = style[r["case"]]
        a.plot(max(r["distortion"], 1e-5), 100 * r["err_at_a"], mk, color=c, mfc="none")
        a.plot(max(r["distortion"], 1e-5), 100 * r["err_at_d"], mk, color=c, ms=3)
    a.axhspan(-10, 10, color="C0", alpha=0.08)
    a.set_xscale("log")
    a.set_xlabel("harmonic distortion of theta, |h2..h5| / |h1|")
    a.set_ylabel("|Z| sim / prediction - 1 [%]")
    a.set_title("(d) error: open = eq (3-5) at measured amplitude, dot = from d\n"
                "o rigid, x flexible, s 0.3 Hz", fontsize=10)
    # (e) flexible plant vs frequency
    a = ax[1, 1]
    a.plot([r["f_hz"] for r in flex], [100 * r["err_at_a"] for r in flex], "x-", color="C3", ms=8)
    a.axhspan(-10, 10, color="C0", alpha=0.08)
    drive = s.drive
    f_lock = np.sqrt(drive.gear_ratio ** 2 * drive.shaft_stiffness / s.link_inertia) / (2 * np.pi)
    a.axvline(f_lock, color="k", ls="--", lw=0.8)
    a.set_xlabel(f"frequency [Hz] (dashed: link on the shaft, motor held, {f_lock:.1f} Hz)")
    a.set_ylabel("error [%]")
    a.set_title(f"(e) flexible shafts, linear amplitude d = {FLEX_AMP:g} N m")
    # (f) traces
    a = ax[1, 2]
    for r in rows:
        if "trace" in r:
            t = np.array(r["trace"]["t"]) * r["f_hz"]
            th = np.array(r["trace"]["theta"])
            a.plot(t, th / np.max(np.abs(th)), label=f"{r['f_hz']:g} Hz, d = {r['d']:g} N m, "
                   f"distortion {r['distortion']:.2f}")
    a.plot(np.linspace(0, 3, 300), np.sin(2 * np.pi * np.linspace(0, 3, 300)), "k:", lw=0.8, label="sine")
    a.set_xlabel("t [periods]")
    a.set_ylabel("theta / max |theta|")
    a.set_title("(f) motion: harmonically pure vs not")
    a.legend(fontsize=7)
    for a in ax.flat:
        a.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer frequencies (a few seconds)")
    p.add_argument("--no-plots", action="store_true")
    add_out_argument(p, "lawrence1988", "verify_joint")
    args = p.parse_args(argv)
    res = run(args.quick)
    print(summary(res))
    folder = out_dir(args.out)
    (folder / "verify_joint.json").write_text(json.dumps(res))
    if not args.no_plots:
        plot(res, folder / "verify_joint.png")
    progress.done([folder])
    return 0


if __name__ == "__main__":
    sys.exit(main())

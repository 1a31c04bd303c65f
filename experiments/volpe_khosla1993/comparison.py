"""Volpe & Khosla 1993 sec. 7 / Figs 11-15: every strategy through approach, impact, step, ramp, sine.

    .venv/bin/python -m experiments.volpe_khosla1993.comparison [--out DIR] [--quick]

In-process lockstep with the real components (``lockstep.ForceRig``: sim_plant PUMA 560 with
flexible joints on a 1e4 N/m plane, Lord 15-50 emulation + sgtoft at 416 Hz decimated 3 of 4,
torque_servo at 1 kHz, the strategy at 300 Hz through J^T + g).  Two scenarios per strategy:

* tracking: approach at 0.05 m/s, hybrid switch at 2 N (back below 1 N), then relative to the first
  contact: 10 N until 1 s, a step to 20 N, a ramp 20 -> 5 N over 1 s, 5 N for 0.5 s, and a 1 Hz
  sine 12.5 +- 7.5 N for 2 s;
* impact: approach at 0.5 m/s onto the surface with 10 N commanded, 1.2 s.

Writes ``results.json``, ``results.md`` (the tables) and the figures (fig11..fig15 analogues).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.volpe_khosla1993.lockstep import ForceRig
from opspace_controller.strategies import (CartesianPD, HybridStrategy, HybridSwitch, ImpactControl, ImpedanceFull,
                                           ImpedanceSteadyState, Integral, PDFiltered, PDUnfiltered, Proportional,
                                           ProportionalIntegral, SecondOrderLowPass)

K_V_PAPER = 10.0
"""Sec. 6.3: K_v = 10 (CMU DD Arm II) [N s/m]."""
K_V = 500.0
"""Our active damping on the force axis [N s/m]: integral control on a mass m against a spring is
stable only if b + K_v > m K_fi (Routh on m s^3 + (b + K_v) s^2 + k s + K_fi k); the PUMA's Lambda_zz
is ~14 kg (6.6 kg link side), so K_fi = 22.5 needs K_v > ~310 N s/m; 500 leaves a 1.6x margin.  The
direct-drive arm of the paper had its own motor damping; ours, behind a friction-cancelling torque
servo, has little (the K_v = 10 rows show what the paper's number does here)."""
MOTION_KP = (1000.0, 1000.0, 1000.0, 10.0, 10.0, 10.0)
"""Eq (25) stiffness on the motion axes [N/m, N m/rad] (approach on z too)."""
MOTION_KV = (50.0, 50.0, 50.0, 0.5, 0.5, 0.5)
"""Eq (25) damping on the motion axes [N s/m, N m s/rad]."""
LAMBDA_ZZ = 13.9
"""Lambda_zz of the PUMA at the start pose [kg] (rotors included), for the eq (21) target mass."""

APPROACH_TRACKING = 0.05
"""[m/s]"""
APPROACH_IMPACT = 0.5
"""[m/s]"""


def tracking_profile(tc):
    """Commanded normal force [N] against time since first contact tc [s] (None before contact)."""
    if tc is None or tc < 1.0:
        return 10.0
    if tc < 2.0:
        return 20.0
    if tc < 3.0:
        return 20.0 - 15.0 * (tc - 2.0)
    if tc < 3.5:
        return 5.0
    return 12.5 + 7.5 * np.sin(2 * np.pi * (tc - 3.5))


def impact_profile(tc):
    return 10.0


def motion():
    return CartesianPD(k_p=MOTION_KP, k_v=MOTION_KV)


def hybrid(force_law):
    return HybridStrategy(motion(), force_law, switch=HybridSwitch(2.0, 1.0, bidirectional=True, rate_hz=150.0))


def cases(k_v: float = K_V) -> dict:
    """name -> (strategy factory, description)."""
    return {
        "P K_fp=0.5": (lambda: hybrid(Proportional(k_fp=0.5, k_v=k_v)), "eq (1), Fig 14"),
        "P K_fp=2": (lambda: hybrid(Proportional(k_fp=2.0, k_v=k_v)), "eq (1), higher gain"),
        "I K_fi=22.5": (lambda: hybrid(Integral(k_fi=22.5, k_v=k_v, feedforward=True)), "eq (2) + ff, Fig 13"),
        "PI": (lambda: hybrid(ProportionalIntegral(k_fp=0.5, k_fi=22.5, k_v=k_v)), "eq (3)"),
        "PD filt K_fd=0.01": (lambda: hybrid(PDFiltered(k_fp=0.5, k_fd=0.01, k_v=k_v, a=10.0)), "eq (5), Fig 11"),
        "PD filt K_fd=0.3": (lambda: hybrid(PDFiltered(k_fp=0.5, k_fd=0.3, k_v=k_v, a=10.0)),
                             "eq (5), appreciable K_fd"),
        "PD filt K_fd=1": (lambda: hybrid(PDFiltered(k_fp=0.5, k_fd=1.0, k_v=k_v, a=10.0)), "eq (5), large K_fd"),
        "PD unfilt K_fd=0.01": (lambda: hybrid(PDUnfiltered(k_fp=0.5, k_fd=0.01, k_v=k_v)), "eq (4)"),
        "2nd-order LP": (lambda: hybrid(SecondOrderLowPass(k=225.0, a=10.0, k_v=k_v)), "eq (6)"),
        "impedance s.s.": (lambda: hybrid(ImpedanceSteadyState(lm=1.5, lmc=k_v, lmk=0.0)), "eq (22), = P 0.5"),
        "impedance full": (lambda: hybrid(ImpedanceFull(m=LAMBDA_ZZ / 1.5, c=k_v / 1.5, k=0.0)), "eq (21)"),
        "impact -> I": (lambda: ImpactControl(motion(), k_v=k_v), "sec. 6.5, Fig 15"),
    }


def paper_kv_cases() -> dict:
    c = cases(K_V_PAPER)
    return {f"{k} (K_v=10)": c[k] for k in ("P K_fp=0.5", "I K_fi=22.5", "PD filt K_fd=0.01", "PD filt K_fd=0.3")}


# ------------------------------------------------------------------------------------------ metrics
def _win(tr, a, b):
    tc = tr["t"] - tr["first_contact_t"]
    return (tc >= a) & (tc < b)


SMOOTH_N = 15
"""Samples (50 ms at 300 Hz) of the moving average used for overshoot and settling: it removes the
sensor noise and the ~40 Hz torque-servo/joint mode, keeps the force loop's few-Hz dynamics."""


def smooth(x, n: int = SMOOTH_N):
    """Causal-free centred moving average (edges: shorter windows)."""
    x = np.asarray(x, dtype=float)
    k = np.ones(n) / n
    num = np.convolve(x, k, mode="same")
    den = np.convolve(np.ones_like(x), k, mode="same")
    return num / den


def tracking_metrics(tr) -> dict:
    """Metrics against the command F_c [N]: steady-state error of the true contact force and of the
    measured (sgtoft) force, mean over the last 0.3 s of the 10 N and 20 N holds; overshoot and
    settling (into +-1 N = 10 % of the step around its final value) of the 50 ms-smoothed true force
    after the 10 -> 20 N step;
    RMS error of the true force over the ramp and the sine; ripple = std of the true force error in
    the 10 N hold (0.5-1 s); contact losses after first contact."""
    if tr["first_contact_t"] is None:
        return {"stable": False, "note": "no contact"}
    f, fc, fm = tr["f_true"], tr["f_cmd"], tr["f_meas"]
    tc = tr["t"] - tr["first_contact_t"]
    fs_all = smooth(f)
    m = {"contact_losses": int(tr["contact_losses"]), "diverged": bool(tr["diverged"])}
    w = _win(tr, 0.7, 1.0)
    m["ss_error_10N"] = float(np.mean(fc[w] - f[w])) if w.any() else np.nan
    m["ss_error_10N_meas"] = float(np.mean(fc[w] - fm[w])) if w.any() else np.nan
    w = _win(tr, 0.5, 1.0)
    m["ripple_10N"] = float(np.std(f[w] - fc[w])) if w.any() else np.nan
    w = _win(tr, 1.0, 2.0)
    if w.any():
        fs, ts = fs_all[w], tc[w]
        m["overshoot_pct"] = float(100 * max(0.0, fs.max() - 20.0) / 10.0)
        final = float(np.mean(f[_win(tr, 1.7, 2.0)]))
        out = np.nonzero(np.abs(fs - final) > 1.0)[0]
        m["settling_s"] = float(ts[out[-1]] - 1.0 + 1 / 300) if out.size else 0.0
        ww = _win(tr, 1.7, 2.0)
        m["ss_error_20N"] = float(np.mean(fc[ww] - f[ww]))
        m["ss_error_20N_meas"] = float(np.mean(fc[ww] - fm[ww]))
    for key, (a, b) in (("rms_ramp", (2.0, 3.0)), ("rms_sine", (3.5, 5.5)), ("rms_all", (0.5, 5.5))):
        ww = _win(tr, a, b)
        m[key] = float(np.sqrt(np.mean((f[ww] - fc[ww]) ** 2))) if ww.any() else np.nan
    late = _win(tr, 0.5, 99.0)
    m["stable"] = bool(not tr["diverged"] and late.any() and np.max(np.abs(f[late] - fc[late])) < 15.0
                       and tc[-1] > 5.4)
    return m


def impact_metrics(tr) -> dict:
    if tr["first_contact_t"] is None:
        return {"stable": False, "note": "no contact"}
    f = tr["f_true"]
    w = _win(tr, 0.0, 0.5)
    late = _win(tr, 0.8, 99.0)
    return {"bounces": int(tr["contact_losses"]), "peak_force": float(f[w].max()),
            "final_error": float(np.mean(10.0 - f[late])) if late.any() else np.nan,
            "diverged": bool(tr["diverged"]),
            "stable": bool(not tr["diverged"] and late.any() and np.max(np.abs(f[late] - 10.0)) < 10.0)}


def filter_phase(tr, a: float = 10.0) -> dict:
    """Dominant oscillation of the measured force in contact and the lag of a/(s+a) there."""
    w = _win(tr, 0.5, 1.0)
    x = tr["f_meas"][w] - tr["f_meas"][w].mean()
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    fr = np.fft.rfftfreq(x.size, 1 / 300)
    k = 1 + int(np.argmax(spec[1:]))
    f0 = float(fr[k])
    return {"freq_hz": f0, "filter_lag_deg": float(np.degrees(np.arctan(2 * np.pi * f0 / a)))}


# ------------------------------------------------------------------------------------------ runs
def run_all(quick: bool = False, seed: int = 0, log=progress.echo, only=None, k_v: float = K_V) -> dict:
    res = {"tracking": {}, "impact": {}, "traces": {}}
    track = dict(cases(k_v))
    track.update(paper_kv_cases())
    imp_names = ("P K_fp=0.5", "I K_fi=22.5", "PI", "impedance s.s.", "impact -> I", "P K_fp=0.5 (K_v=10)")
    if quick:
        track = {k: track[k] for k in ("P K_fp=0.5", "I K_fi=22.5", "PD filt K_fd=0.3", "impact -> I")}
        imp_names = ("P K_fp=0.5", "I K_fi=22.5", "impact -> I")
    if only:
        track = {k: v for k, v in track.items() if k in only}
        imp_names = tuple(k for k in imp_names if k in only)
    rig = ForceRig(seed=seed)
    bar = progress.Bar(len(track) + len(imp_names), "strategies", "run")
    for name, (factory, what) in track.items():
        t0 = time.perf_counter()
        tr = rig.run(factory(), tracking_profile, 6.0, approach_speed=APPROACH_TRACKING).arrays()
        m = tracking_metrics(tr)
        m["what"] = what
        if "PD filt" in name and tr["first_contact_t"] is not None:
            m.update(filter_phase(tr))
        res["tracking"][name] = m
        res["traces"][f"tracking/{name}"] = tr
        log(f"tracking {name:28s} {time.perf_counter() - t0:5.1f} s  {m}")
        bar.update()
    allc = dict(cases(k_v))
    allc.update(paper_kv_cases())
    for name in imp_names:
        t0 = time.perf_counter()
        tr = rig.run(allc[name][0](), impact_profile, 1.4, approach_speed=APPROACH_IMPACT).arrays()
        m = impact_metrics(tr)
        res["impact"][name] = m
        res["traces"][f"impact/{name}"] = tr
        log(f"impact   {name:28s} {time.perf_counter() - t0:5.1f} s  {m}")
        bar.update()
    bar.close()
    return res


def _fmt(v, spec=".2f"):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return format(v, spec)


def tables_md(res: dict) -> str:
    lines = ["| strategy | law | ss error @10 N true / meas. [N] | ss error @20 N true / meas. [N] | overshoot [%] | "
             "settling [s] | ripple @10 N [N] | RMS ramp [N] | RMS sine [N] | contact losses | stable |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, m in res["tracking"].items():
        lines.append(f"| {name} | {m.get('what', '')} | "
                     f"{_fmt(m.get('ss_error_10N'))} / {_fmt(m.get('ss_error_10N_meas'))} | "
                     f"{_fmt(m.get('ss_error_20N'))} / {_fmt(m.get('ss_error_20N_meas'))} | "
                     f"{_fmt(m.get('overshoot_pct'), '.0f')} | {_fmt(m.get('settling_s'))} | "
                     f"{_fmt(m.get('ripple_10N'))} | {_fmt(m.get('rms_ramp'))} | "
                     f"{_fmt(m.get('rms_sine'))} | {m.get('contact_losses', '-')} | {_fmt(m.get('stable'))} |")
    lines += ["", "| strategy (impact at 0.5 m/s, 10 N) | bounces | peak force [N] | error after 0.8 s [N] | stable |",
              "|---|---|---|---|---|"]
    for name, m in res["impact"].items():
        lines.append(f"| {name} | {m.get('bounces', '-')} | {_fmt(m.get('peak_force'), '.1f')} | "
                     f"{_fmt(m.get('final_error'))} | {_fmt(m.get('stable'))} |")
    pd = {k: v for k, v in res["tracking"].items() if "freq_hz" in v}
    if pd:
        lines += ["", "| PD run | contact oscillation [Hz] | lag of a/(s+a), a = 10 [deg] |", "|---|---|---|"]
        for k, v in pd.items():
            lines.append(f"| {k} | {v['freq_hz']:.1f} | {v['filter_lag_deg']:.0f} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------ plots
def plots(res: dict, out) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []

    def tc(tr):
        return tr["t"] - tr["first_contact_t"]

    def force_fig(key, title, fname, extra=None):
        tr = res["traces"].get(key)
        if tr is None or tr["first_contact_t"] is None:
            return
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tc(tr), tr["f_meas"], "k", lw=0.8, label="measured (sgtoft, 300 Hz)")
        ax.plot(tc(tr), tr["f_cmd"], "k:", lw=1.4, label="reference")
        if extra:
            extra(ax, tr)
        ax.set_xlabel("time since contact [s]")
        ax.set_ylabel("normal force [N]")
        ax.set_xlim(-0.3, tc(tr)[-1])
        ax.set_title(title)
        ax.legend(fontsize=8, loc="upper right")
        fig.tight_layout()
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
        made.append(fname)

    force_fig("tracking/I K_fi=22.5", "Fig 13 analogue: integral force control with feed-forward, K_fi = 22.5",
              "fig13_integral.png")
    force_fig("tracking/P K_fp=0.5", "Fig 14 analogue: proportional force control with feed-forward, K_fp = 0.5",
              "fig14_proportional.png")

    def filt(ax, tr):
        ax.plot(tc(tr), tr["f_filt"], "--", color="tab:blue", lw=1.0, label="filtered, a = 10")
    force_fig("tracking/PD filt K_fd=0.01", "Fig 11 analogue: PD on the filtered force, K_fp = 0.5, K_fd = 0.01",
              "fig11_pd.png", filt)

    # Fig 9 / 12: a close-up of measured, filtered and the filter's derivative (PD, appreciable K_fd)
    tr = res["traces"].get("tracking/PD filt K_fd=0.3")
    if tr is not None and tr["first_contact_t"] is not None:
        w = (tc(tr) > 0.5) & (tc(tr) < 1.0)
        fdot = 10.0 * (tr["f_meas"] - tr["f_filt"])
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tc(tr)[w], tr["f_meas"][w] - np.mean(tr["f_meas"][w]), "k", lw=0.8, label="measured - mean [N]")
        ax.plot(tc(tr)[w], tr["f_filt"][w] - np.mean(tr["f_filt"][w]), "--", label="filtered - mean [N]")
        ax.plot(tc(tr)[w], 0.1 * fdot[w], ":", label="0.1 x d/dt filtered [N/s]")
        ax.set_xlabel("time since contact [s]")
        ax.set_title("Figs 9/12 analogue: the filter lag (PD, K_fd = 0.3, a = 10)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "fig09_12_filter_lag.png", dpi=110)
        plt.close(fig)
        made.append("fig09_12_filter_lag.png")

    # Fig 15: impact control -- measured velocity (dotted), commanded force (dashed), measured force
    tr = res["traces"].get("impact/impact -> I")
    if tr is not None and tr["first_contact_t"] is not None:
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tc(tr), tr["f_meas"], "k", lw=0.9, label="measured force [N]")
        ax.plot(tc(tr), -np.asarray(tr["w_z"]), "k--", lw=0.9, label="commanded force -w_z [N]")
        ax.plot(tc(tr), 100 * tr["zd"], "k:", lw=1.2, label="measured velocity x 100 [m/s]")
        for x in (0.15, 0.30):
            ax.axvline(x, color="0.7", lw=0.8)
        ax.set_xlim(-0.1, 1.2)
        ax.set_xlabel("time since contact [s]")
        ax.set_title("Fig 15 analogue: impact control (0.15 s negative-gain P, 0.15 s blend, then integral)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "fig15_impact.png", dpi=110)
        plt.close(fig)
        made.append("fig15_impact.png")

    # impact comparison and P gain comparison
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for name in res["impact"]:
        tr = res["traces"][f"impact/{name}"]
        if tr["first_contact_t"] is not None:
            ax.plot(tc(tr), tr["f_true"], lw=0.9, label=f"{name} ({res['impact'][name]['bounces']} bounces)")
    ax.set_xlim(-0.05, 1.0)
    ax.set_xlabel("time since contact [s]")
    ax.set_ylabel("contact force [N]")
    ax.set_title("Impact at 0.5 m/s on 1e4 N/m, 10 N commanded")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "impact_comparison.png", dpi=110)
    plt.close(fig)
    made.append("impact_comparison.png")

    fig, ax = plt.subplots(figsize=(8, 3.6))
    for name in ("P K_fp=0.5", "P K_fp=2", "I K_fi=22.5"):
        tr = res["traces"].get(f"tracking/{name}")
        if tr is not None and tr["first_contact_t"] is not None:
            w = (tc(tr) > 0.8) & (tc(tr) < 2.0)
            ax.plot(tc(tr)[w], tr["f_true"][w], lw=0.9, label=name)
    ax.set_xlabel("time since contact [s]")
    ax.set_ylabel("contact force [N]")
    ax.set_title("Force step 10 -> 20 N: proportional gains against integral")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "step_gains.png", dpi=110)
    plt.close(fig)
    made.append("step_gains.png")
    return made


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "volpe_khosla1993", "comparison")
    ap.add_argument("--quick", action="store_true", help="four strategies only")
    ap.add_argument("--seed", type=int, default=0, help="plant and sensor noise seed")
    ap.add_argument("--only", default="", help="comma-separated strategy names (default: all)")
    ap.add_argument("--kv", type=float, default=K_V, help=f"force-axis damping K_v [N s/m] (default {K_V:g})")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    only = [s.strip() for s in args.only.split(",") if s.strip()] or None
    res = run_all(args.quick, args.seed, only=only, k_v=args.kv)
    md = tables_md(res)
    print(md)
    (out / "results.md").write_text(md)
    (out / "results.json").write_text(json.dumps({k: res[k] for k in ("tracking", "impact")}, indent=1))
    made = plots(res, out)
    progress.done([out / f for f in ["results.md", "results.json"] + made])
    return res


if __name__ == "__main__":
    main()

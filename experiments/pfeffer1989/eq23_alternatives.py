"""Pfeffer, Khatib & Hake 1989 eq (23): what it takes to reach the paper's 7 % steady-state error.

The printed free-link compensator H(z) = k (0.9268 z^2 - 1.4829 z + 0.6511)/(z^2 - 0.95 z + 0.046),
k = 5, run on the joint-3 rig (``experiments.pfeffer1989.rig``) gives about 50 % steady-state error
at A = 1 N m (Sec. IV reports 7 %). This script shows, rather than asserts, what each reading of
the paper does:

1. the dc chain (linear steady-state error from the loop gains, ``dc_chain``);
2. compensator placement: error path C(r - y) vs the torque feedback path R u = S(1) r - S y
   (the paper: "placed in the torque feedback path");
3. a static feed-forward gamma_d / (N k_m g_a) (not in the paper);
4. coefficient misprints: the gain k (``gain_scan``) and every single-character edit of the five
   printed coefficients -- one digit changed, two adjacent digits swapped, the sign flipped
   (``misprint_scan``), screened by stability and the linear error, the best run on the rig;
5. other error definitions and test conditions on the literal run (``error_definitions``).

All rig runs are in-process and in lockstep (0.4 ms computation delay), a few seconds in all.

    .venv/bin/python -m experiments.pfeffer1989.eq23_alternatives [--out DIR]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from force_graph import progress
from experiments.common.metrics import format_table, json_safe, step_metrics
from experiments.common.output import add_out_argument, out_dir
from experiments.pfeffer1989.rig import PAPER_FIG9, effective_friction, fig9_metrics, paper_dc_analysis
from torque_servo.actuator_model import ActuatorParams
from torque_servo.compensator import CompensatorCoeffs
from torque_servo.design import (PAPER_DELAY, PAPER_EQ23_FREE, PAPER_T, closed_loop_poles, discrete_plant,
                                 loop_margins)
from torque_servo.presets import paper_config

PAPER_SSE = PAPER_FIG9["steady_state_error"]
"""The paper's steady-state error, Sec. IV: 7 % [-]."""

AMPLITUDE = 1.0
"""Square-wave amplitude of every run unless stated [N.m] (+-A, 0.25 s half period)."""

PRINTED = ("0.9268", "-1.4829", "0.6511", "-0.95", "0.046")
"""Eq (23) H(z) coefficients as printed: numerator z^2, z^1, z^0, denominator z^1, z^0."""

COEF_NAMES = ("b2", "b1", "b0", "a1", "a2")
"""Names of ``PRINTED``: H = k (b2 z^2 + b1 z + b0) / (z^2 + a1 z + a2)."""


def dc_chain(params: ActuatorParams | None = None) -> dict:
    """Every step from Table II to the linear steady-state error of eq (23), free link.

    Steady state of a loop with dc gain L: error = 1 / (1 + L) (reference in the error or in the
    feedback path alike, since S(1) r - S(1) y = S(1) (r - y) at dc).
    """
    p = params or ActuatorParams()
    d = paper_dc_analysis(p)
    g_phys = p.N * p.k_m * p.g_a * p.g_s       # eq (19) at s = 0 (= N) times eqs (17), (18) [V/V]
    g_eq20 = p.g_a * p.k_m * p.g_s * p.N * p.k_s / (p.I_m * p.omega_free**2)   # eq (20) at s = 0 [V/V]
    h1 = PAPER_EQ23_FREE.dc_gain()            # k * S(1)/R(1) = 5 * 0.0950/0.0960 [V/V]
    drag = d["motor_viscous_drag_factor"]     # 1 + N^2 f_m / f_3 [-]
    return {
        "H_dc_gain": h1,
        "eq20_static_gain": g_eq20, "eq20_dc_loop_gain": g_eq20 * h1, "eq20_linear_sse": 1 / (1 + g_eq20 * h1),
        "eq22_dc_loop_gain": d["eq22_dc_loop_gain_free"],
        "eq19_static_gain": g_phys, "eq19_dc_loop_gain": g_phys * h1, "eq19_linear_sse": 1 / (1 + g_phys * h1),
        "motor_viscous_drag_factor": drag,
        "rig_static_gain": g_phys / drag, "rig_dc_loop_gain": d["rig_dc_loop_gain_free"],
        "rig_linear_sse": d["rig_linear_sse_free"],
        "rig_coulomb_error_nm": d["rig_coulomb_error_free_nm"],
        "rig_predicted_sse_at_1nm": d["rig_linear_sse_free"] + d["rig_coulomb_error_free_nm"] / AMPLITUDE,
    }


def _stable(comp: CompensatorCoeffs, params: ActuatorParams) -> bool:
    """Closed loop stable on eq (22) and on the full eq (19) model, both with the 0.4 ms delay."""
    for model in ("simplified", "full"):
        plant = discrete_plant(params, "free", PAPER_T, PAPER_DELAY, model)
        if not np.all(np.abs(closed_loop_poles(plant, comp)) < 1.0):
            return False
    return True


def _coeffs(values, gain: float = 5.0, name: str = "") -> CompensatorCoeffs:
    b2, b1, b0, a1, a2 = values
    return CompensatorCoeffs((b2, b1, b0), (1.0, a1, a2), gain, name)


def _edits(text: str):
    """Single-character misprints of a printed number: a digit changed, two digits swapped, sign."""
    neg, digits = text.startswith("-"), text.lstrip("-")
    sign = "-" if neg else ""
    yield "sign", ("" if neg else "-") + digits
    for j, ch in enumerate(digits):
        if not ch.isdigit():
            continue
        for d in "0123456789":
            if d != ch:
                yield "digit", sign + digits[:j] + d + digits[j + 1:]
        if j + 1 < len(digits) and digits[j + 1].isdigit() and digits[j + 1] != ch:
            yield "swap", sign + digits[:j] + digits[j + 1] + ch + digits[j + 2:]


def misprint_scan(params: ActuatorParams | None = None) -> list[dict]:
    """Every single-character edit of the five printed coefficients: stability (eqs 22 and 19 with
    the 0.4 ms delay), dc gain of H, and the linear steady-state error on the rig's static gain."""
    p = params or ActuatorParams()
    g_rig = dc_chain(p)["rig_static_gain"]
    rows = []
    for i, text in enumerate(PRINTED):
        for kind, edited in _edits(text):
            values = [float(t) for t in PRINTED]
            values[i] = float(edited)
            comp = _coeffs(values, name=f"{COEF_NAMES[i]}={edited}")
            h1 = comp.dc_gain()
            loop = g_rig * h1
            rows.append({"coefficient": COEF_NAMES[i], "printed": text, "edited": edited, "kind": kind,
                         "H_dc_gain": h1, "stable": _stable(comp, p),
                         "linear_sse": 1 / (1 + loop) if loop > -1 else float("nan")})
    return rows


def gain_scan(gains=(2, 3, 4, 5, 6, 8, 10, 12, 14, 15, 16, 20, 30), params: ActuatorParams | None = None) -> list[dict]:
    """The printed H(z) with another k: stability, gain margin (eq 22 + delay), linear error."""
    p = params or ActuatorParams()
    g_rig = dc_chain(p)["rig_static_gain"]
    plant = discrete_plant(p, "free", PAPER_T, PAPER_DELAY)
    rows = []
    for k in gains:
        comp = replace(PAPER_EQ23_FREE, gain=float(k))
        rows.append({"k": float(k), "stable": _stable(comp, p),
                     "gain_margin_eq22": loop_margins(plant, comp, PAPER_T).gain_margin,
                     "linear_sse": 1 / (1 + g_rig * comp.dc_gain())})
    return rows


def max_stable_gain(params: ActuatorParams | None = None) -> float:
    """Largest k [V/V] keeping eq (22) + 0.4 ms delay and eq (19) + delay stable (bisection)."""
    p = params or ActuatorParams()
    lo, hi = 5.0, 100.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _stable(replace(PAPER_EQ23_FREE, gain=mid), p) else (lo, mid)
    return lo


SIGN_FLIP_A2 = _coeffs((0.9268, -1.4829, 0.6511, -0.95, -0.046), name="eq23-free, a2 = -0.046")
"""The one single-character edit that screens below 10 %: z^2 - 0.95 z - 0.046 (poles 0.996, -0.046)."""


def alternatives() -> dict:
    """Readings of eq (23) as servo configurations (all 500 Hz, 0.4 ms delay, free link)."""
    base = paper_config()
    k_best = 12.0  # the best measured k below the stability limit (see gain_scan / run_alternatives)
    return {
        "as printed (error path)": base,
        "feedback path": replace(base, reference_path="feedback"),
        "error path + feed-forward": replace(base, feedforward_gain=1.0),
        "feedback path + feed-forward": replace(base, reference_path="feedback", feedforward_gain=1.0),
        f"k = {k_best:g}": replace(base, free=replace(PAPER_EQ23_FREE, gain=k_best)),
        f"k = {k_best:g} + feed-forward": replace(base, free=replace(PAPER_EQ23_FREE, gain=k_best),
                                                  feedforward_gain=1.0),
        "a2 = -0.046 (error path)": replace(base, free=SIGN_FLIP_A2),
        "a2 = -0.046 (feedback path)": replace(base, free=SIGN_FLIP_A2, reference_path="feedback"),
    }


def run_alternatives(with_friction: bool = True) -> tuple[list[dict], dict]:
    """Fig 9 metrics at A = 1 N m for every ``alternatives`` entry; traces for the plot."""
    rows, traces = [], {}
    for name, cfg in progress.track(alternatives().items(), "eq23 readings", "case"):
        m, tr = fig9_metrics(cfg, "free", AMPLITUDE)
        row = {"case": name, "steady_state_error": m.steady_state_error, "overshoot": m.overshoot,
               "rise_s": m.rise_s, "response_ratio": m.response_ratio}
        if with_friction and name in ("as printed (error path)", "a2 = -0.046 (error path)"):
            row["effective_friction_nm"] = effective_friction(cfg, "free")
        rows.append(row)
        traces[name] = tr
    return rows, traces


def error_definitions() -> list[dict]:
    """The literal run (error path, k = 5) under other error definitions and test conditions."""
    cfg = paper_config()
    m, tr = fig9_metrics(cfg, "free", AMPLITUDE)
    true = step_metrics(tr.tau_true, AMPLITUDE, 0.25, cfg.period_s)
    rows = [
        {"definition": "|settled - A| / A, sensor torque (the project's)", "steady_state_error": m.steady_state_error},
        {"definition": "|settled - A| / (2 A), relative to the commanded swing", "steady_state_error":
            m.steady_state_error / 2},
        {"definition": "|settled - A| / A, true transmitted torque gamma_3", "steady_state_error":
            true.steady_state_error},
    ]
    for label, kw in (("A = 5 N m (Coulomb share / 5)", {"amplitude": 5.0}),
                      ("1 s half period (longer settling)", {"half_period_s": 1.0, "n_half": 4}),
                      ("no computation delay (actuation at t_k)", {"actuation_offset_s": 0.0})):
        mm, _ = fig9_metrics(cfg, "free", **{"amplitude": AMPLITUDE, **kw})
        rows.append({"definition": label, "steady_state_error": mm.steady_state_error})
    ml, _ = fig9_metrics(cfg, "locked", AMPLITUDE)
    rows.append({"definition": "link locked (H_c, k_c = 5)", "steady_state_error": ml.steady_state_error})
    return rows


def plot(res: dict, traces: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(13, 9))
    a = ax[0, 0]
    shown = ("as printed (error path)", "feedback path", "error path + feed-forward", "k = 12 + feed-forward",
             "a2 = -0.046 (error path)")
    first = traces[shown[0]]
    sl = (first.t >= 0.45) & (first.t < 0.75)
    a.step(first.t[sl], first.tau_cmd[sl], "k--", where="post", lw=0.8, label="command")
    for name in shown:
        tr = traces[name]
        a.plot(tr.t[sl], tr.tau_meas[sl], lw=1.0, label=name)
    a.set_title(f"(a) measured torque, free link, +-{AMPLITUDE:g} N m square wave, 0.25 s half period")
    a.set_xlabel("t [s]")
    a.set_ylabel("joint torque V_s / g_s [N m]")
    a.legend(fontsize=7)

    a = ax[0, 1]
    rows = res["alternatives"]
    a.barh([r["case"] for r in rows], [100 * r["steady_state_error"] for r in rows])
    a.axvline(100 * PAPER_SSE, color="r", ls="--", label="paper: 7 %")
    a.set_xlabel("steady-state error [%]")
    a.set_title(f"(b) readings of eq (23) on the rig, +-{AMPLITUDE:g} N m")
    a.invert_yaxis()
    a.tick_params(axis="y", labelsize=7)
    a.legend(fontsize=7)

    a = ax[1, 0]
    scan = res["misprint_scan"]
    for stable, colour, label in ((True, "C0", "stable (eq 22 and eq 19, 0.4 ms delay)"), (False, "C3", "unstable")):
        pts = [(r["H_dc_gain"], 100 * r["linear_sse"]) for r in scan
               if r["stable"] == stable and np.isfinite(r["linear_sse"]) and r["H_dc_gain"] > 0]
        if pts:
            a.scatter(*zip(*pts), s=10, color=colour, label=label)
    a.axhline(100 * PAPER_SSE, color="r", ls="--", label="paper: 7 %")
    a.set_xscale("log")
    a.set_xlabel("dc gain of the edited H(z) [V/V] (printed: 4.95)")
    a.set_ylabel("linear steady-state error on the rig [%]")
    a.set_title(f"(c) {len(scan)} single-character misprints of eq (23) (linear, amplitude-free)")
    a.legend(fontsize=7)

    a = ax[1, 1]
    gs = res["gain_scan"]
    a.plot([r["k"] for r in gs], [100 * r["linear_sse"] for r in gs], "o-", label="linear prediction")
    a.axvline(res["max_stable_gain"], color="k", ls=":", label=f"stability limit k = {res['max_stable_gain']:.1f}")
    a.axhline(100 * PAPER_SSE, color="r", ls="--", label="paper: 7 %")
    meas = [(float(r["case"].split("=")[1].split()[0]), 100 * r["steady_state_error"]) for r in rows
            if r["case"].startswith("k = ") and "feed" not in r["case"]]
    meas.append((5.0, 100 * rows[0]["steady_state_error"]))
    a.scatter(*zip(*meas), color="C1", zorder=3, label=f"rig, +-{AMPLITUDE:g} N m")
    a.set_xlabel("k [V/V]")
    a.set_ylabel("steady-state error [%]")
    a.set_title("(d) the printed H(z) with another gain k (linear: amplitude-free)")
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run() -> tuple[dict, dict]:
    """Everything the report and the plot need."""
    alt, traces = run_alternatives()
    res = {"paper_steady_state_error": PAPER_SSE, "amplitude_nm": AMPLITUDE, "dc_chain": dc_chain(),
           "alternatives": alt, "error_definitions": error_definitions(), "gain_scan": gain_scan(),
           "max_stable_gain": max_stable_gain(), "misprint_scan": misprint_scan()}
    return res, traces


def report(res: dict) -> str:
    c = res["dc_chain"]
    scan = res["misprint_scan"]
    good = [r for r in scan if r["stable"] and r["linear_sse"] < 0.10]
    lines = ["Pfeffer, Khatib & Hake 1989 eq (23): alternatives for the paper's 7 % steady-state error",
             "", "dc chain (free link):"]
    lines += [f"  {k} = {v:.4g}" for k, v in c.items()]
    lines += ["", f"readings on the rig (free link, +-{AMPLITUDE:g} N m, 0.25 s half period, 0.4 ms delay):",
              format_table(res["alternatives"], ["case", "steady_state_error", "overshoot", "rise_s",
                                                 "response_ratio", "effective_friction_nm"]),
              "", "error definitions / test conditions, as printed:",
              format_table(res["error_definitions"], ["definition", "steady_state_error"]),
              "", f"gain k: stable up to k = {res['max_stable_gain']:.2f}",
              format_table(res["gain_scan"], ["k", "stable", "gain_margin_eq22", "linear_sse"]),
              "", f"misprint scan: {len(scan)} single-character edits, {sum(r['stable'] for r in scan)} stable, "
              f"{len(good)} stable with a linear error < 10 %:",
              format_table(good, ["coefficient", "printed", "edited", "kind", "H_dc_gain", "linear_sse"])]
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_out_argument(ap, "pfeffer1989", "eq23_alternatives")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    res, traces = run()
    text = report(res)
    print(text)
    (out / "results.txt").write_text(text + "\n")
    (out / "results.json").write_text(json.dumps(json_safe(res), indent=1))
    plot(res, traces, out / "eq23_alternatives.png")
    progress.done([out / "results.txt", out / "results.json", out / "eq23_alternatives.png"])


if __name__ == "__main__":
    main()

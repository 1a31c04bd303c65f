"""Volpe & Khosla 1993 sec. 7 through the whole graph: each strategy selected by TaskSpec.strategy.

    .venv/bin/python -m experiments.volpe_khosla1993.graph_comparison [--out DIR] [--quick]

Every node is its own process, in lockstep (``graph_rig``): the strategies run inside
opspace_controller's force-law slot (``opspace_controller.force_law``), the motion part and the
damping being Khatib's unified law (eq (47): Lambda-decoupled, k_v,f = 80 1/s on the force axis, i.e.
~1100 N s/m at Lambda_zz ~ 14 kg -- the in-process comparison's K_v = 500 N s/m argument, met by the
servo's F*_s).  Scenarios as ``comparison``: tracking (approach 0.05 m/s; from contact 10 N, step to
20 N at 1 s, ramp 20 -> 5 N over 1 s, 5 N, 1 Hz sine 12.5 +- 7.5 N) and impact (0.5 m/s onto the
surface, 10 N).  Writes results.md / results.json and the figures to --out.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from experiments.common.output import add_out_argument, out_dir
from experiments.volpe_khosla1993 import graph_rig
from experiments.volpe_khosla1993.comparison import (APPROACH_IMPACT, APPROACH_TRACKING, impact_metrics,
                                                     impact_profile, tables_md, tracking_metrics, tracking_profile)
from force_graph import progress

K_FP, K_FI, KV_F = 0.5, 22.5, 80.0
"""The paper's K_fp, K_fi (sec. 6.3) and our force-axis damping k_v,f [1/s] (Khatib eq (46))."""

IMPACT_BOUNCE_FREE_KFI = 10.0
"""K_fi [1/s] at which impact control through the graph keeps the contact at 0.5 m/s (issue 31).  With the
paper's 22.5 the integral law, taking over at the end of the blend, pulls the force left of the impact
peak (about 30 N at 0.3 s) through 10 N and off the surface once.  ``bench/impact_gains.py`` (K_fi: bounces,
lowest force after 50 ms of contact): 22.5: 1, 0 N; 15: 0, 0.35 N; 12: 0, 2.7 N; 10: 0, 4.3 N; 5: 0, 8.6 N
(and a larger error after 0.8 s).  10 keeps a margin of 4 N."""

CASES = {
    # name: (TaskSpec.strategy, controller parameters, task-spec gains, what)
    "hybrid PI (Khatib)": (0, {}, {}, "Khatib 1987 Fig 3 PI + eq (48) transition"),
    "P K_fp=0.5": (1, {"explicit_force_law": "proportional"}, {}, "eq (1), Fig 14"),
    "P K_fp=2": (1, {"explicit_force_law": "proportional"}, {"kf_p": 2.0}, "eq (1), higher gain"),
    "I K_fi=22.5": (1, {"explicit_force_law": "integral"}, {}, "eq (2) + ff, Fig 13"),
    "PI": (1, {"explicit_force_law": "proportional_integral"}, {}, "eq (3) + ff"),
    "PD filt K_fd=0.01": (1, {"explicit_force_law": "pd_filtered", "kf_d": 0.01}, {}, "eq (5), Fig 11"),
    "PD filt K_fd=0.3": (1, {"explicit_force_law": "pd_filtered", "kf_d": 0.3}, {}, "eq (5), appreciable K_fd"),
    "impedance s.s.": (2, {}, {}, "eq (22), lm = 1 + K_fp (= P 0.5)"),
    "impact -> I": (4, {}, {}, "sec. 6.5, Fig 15"),
    "impact -> I K_fi=10": (4, {}, {"kf_i": IMPACT_BOUNCE_FREE_KFI}, "sec. 6.5, Fig 15, K_fi lowered"),
}
IMPACT_CASES = ("hybrid PI (Khatib)", "P K_fp=0.5", "I K_fi=22.5", "impedance s.s.", "impact -> I",
                "impact -> I K_fi=10")
QUICK = ("P K_fp=0.5", "I K_fi=22.5", "impact -> I")
"""--quick: tracking for P and I (2.2 s), impact for P, I and impact control (QUICK_IMPACT_S)."""
QUICK_IMPACT_S = 1.5
"""Plant time of a --quick impact run [s]: the last of the settling swing (11 N at 0.8-0.9 s after the
contact) is over by 1.0 s, so the mean of 0.8 s on measures the settled error (a 1.0 s run measured that
swing: -0.53 N of final error with the joint sensors sized to their joints, -0.09 N before)."""
TRACK_S, IMPACT_S = 5.5, 1.4


def run_case(name: str, scenario: str, duration: float, seed: int = 0, domain_id=None, progress_cb=None) -> dict:
    strategy, ctrl, g, _ = CASES[name]
    gains = {"kf_p": K_FP, "kf_i": K_FI, "kv_f": KV_F, **g}
    profile, v = (tracking_profile, APPROACH_TRACKING) if scenario == "tracking" else (impact_profile,
                                                                                     APPROACH_IMPACT)
    return graph_rig.run(strategy, profile, duration, v, gains=gains, controller=ctrl, seed=seed,
                         domain_id=domain_id, progress=progress_cb)


def run_all(quick: bool = False, seed: int = 0, domain_id=None) -> dict:
    track = QUICK[:2] if quick else tuple(CASES)
    imp = QUICK if quick else IMPACT_CASES
    t_track, t_imp = (2.2, QUICK_IMPACT_S) if quick else (TRACK_S, IMPACT_S)
    res = {"tracking": {}, "impact": {}, "traces": {}}
    jobs = [("tracking", n, t_track) for n in track] + [("impact", n, t_imp) for n in imp]
    with progress.Bar(total=sum(d for *_, d in jobs), desc="volpe-khosla graph", unit="s plant", precision=1) as bar:
        done = 0.0
        for scenario, name, dur in jobs:
            tr = run_case(name, scenario, dur, seed, domain_id,
                          lambda x, d0=done, d=dur: bar.set(d0 + x * d, note=f"{scenario} {name}"))
            done += dur
            m = tracking_metrics(tr) if scenario == "tracking" else impact_metrics(tr)
            if scenario == "tracking":
                m["what"] = CASES[name][3]
                if quick:                              # a 2.2 s run: no ramp / sine, judge what ran
                    m["stable"] = bool(not tr["diverged"] and np.nanmax(np.abs(tr["f_true"] - tr["f_cmd"])[
                        tr["t"] > tr["first_contact_t"] + 0.5]) < 15.0)
            m["wall_s"] = tr["info"]["wall_s"]
            res[scenario][name] = m
            res["traces"][f"{scenario}/{name}"] = tr
    return res


def plots(res: dict, out) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []
    for scenario, names, fname, title in (
            ("tracking", ("P K_fp=0.5", "I K_fi=22.5", "PD filt K_fd=0.3", "impact -> I"), "graph_tracking.png",
             "Through the graph: tracking (Figs 11, 13, 14 analogues)"),
            ("impact", IMPACT_CASES, "graph_impact.png", "Through the graph: impact at 0.5 m/s, 10 N (Fig 15)")):
        keys = [n for n in names if f"{scenario}/{n}" in res["traces"]]
        if not keys:
            continue
        fig, axes = plt.subplots(len(keys), 1, figsize=(8, 1.9 * len(keys)), sharex=True, squeeze=False)
        for ax, n in zip(axes[:, 0], keys):
            tr = res["traces"][f"{scenario}/{n}"]
            tc = tr["t"] - tr["first_contact_t"]
            ax.plot(tc, tr["f_true"], lw=0.8, label="true contact force")
            ax.plot(tc, tr["f_meas"], "k", lw=0.5, alpha=0.6, label="measured (driver)")
            ax.plot(tc, tr["f_cmd"], "k:", lw=1.2, label="reference")
            ax.set_ylabel("N")
            ax.set_title(n, fontsize=9, loc="left")
        axes[0, 0].legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("time since first contact [s]")
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
        made.append(fname)
    return made


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "volpe_khosla1993", "graph_comparison")
    ap.add_argument("--quick", action="store_true", help="P, I and impact control, short runs")
    ap.add_argument("--seed", type=int, default=0, help="plant and sensor noise seed")
    ap.add_argument("--domain", type=int, default=None, help="DDS domain id (default: from the pid)")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    res = run_all(args.quick, args.seed, args.domain)
    md = tables_md(res)
    print(md)
    (out / "results.md").write_text(md)
    (out / "results.json").write_text(json.dumps({k: res[k] for k in ("tracking", "impact")}, indent=1))
    made = plots(res, out)
    progress.done([out / f for f in ["results.md", "results.json"] + made])
    return res


if __name__ == "__main__":
    main()

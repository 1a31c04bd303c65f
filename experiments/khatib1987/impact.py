"""Khatib 1987 eq. (48): impact transition control -- pure dissipation at first contact, then force control.

The tool approaches the 1e4 N/m surface at 0.1 m/s (the paper's 4 in/s) under a -10 N force command
(approach speed in the force-controlled direction, free-motion phase); at first contact the servo
either runs eq. (48) (F_a = Lambda Omega~ F*_s, damping k_v,impact, for ``impact_time``) and then the
force law, or goes straight to the force law.  Flexible PUMA with the joint-torque servo, in process
(lockstep timing); contact from the plant's ground truth at every 2 ms sample.

    .venv/bin/python -m experiments.khatib1987.impact [--out DIR]
"""
from __future__ import annotations

import argparse

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import PAPER, plt, write
from experiments.khatib1987.graph_run import Q_PRESS

SPEED, F_D, DURATION = 0.1, -10.0, 0.8
SWEEP = (0.2, 0.3, 0.5)
"""Higher approach speeds [m/s]: where the transition control starts to matter."""


def run(impact_time: float, kv_impact: float = 120.0, gap: float = 0.01, speed: float = SPEED) -> dict:
    from experiments.khatib1987.inprocess import run as ip_run
    from opspace_controller.servo import ServoConfig
    cfg = ServoConfig(blend_time=0.0, approach_speed=speed, impact_time=impact_time, kv_impact=kv_impact,
                      contact_force=2.0)
    r = ip_run(lambda t: F_D, DURATION, q0=Q_PRESS, cfg=cfg, gap=gap,
               progress_desc=f"impact at {speed:g} m/s, " + ("eq. (48)" if impact_time else "no eq. (48)"))
    c = r.contact_plant
    first = int(np.argmax(c)) if c.any() else None
    losses = int(np.sum(c[first:-1] & ~c[first + 1:])) if first is not None else 0
    lost_time = float((~c[first:]).sum() * (r.t_plant[1] - r.t_plant[0])) if first is not None else float("nan")
    # tool speed just before the first touch (from the servo-rate positions)
    i = np.searchsorted(r.t, r.t_plant[first]) if first is not None else 1
    j = max(i - 3, 0)
    v_imp = float(-(r.x[i - 1, 2] - r.x[j, 2]) / (r.t[i - 1] - r.t[j])) if i > 2 else float("nan")
    late = r.t_plant > DURATION - 0.2
    return {"impact_time_s": impact_time, "approach_speed_m_s": speed, "contact_losses_after_first_touch": losses,
            "time_out_of_contact_s": lost_time,
            "impact_speed_m_s": v_imp, "first_touch_s": float(r.t_plant[first]) if first is not None else None,
            "peak_force_n": float(r.f_true_plant.max()), "final_force_n": float(r.f_true_plant[late].mean()),
            "trace": r}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "impact")
    out = out_dir(ap.parse_args(argv).out)
    runs = [run(0.05), run(0.0)]
    p = plt()
    fig, ax = p.subplots(2, 1, figsize=(9, 6))
    for r in runs:
        tr = r["trace"]
        lab = f"eq. (48) for {r['impact_time_s'] * 1e3:.0f} ms" if r["impact_time_s"] else "without eq. (48)"
        ax[0].plot(tr.t_plant, tr.f_true_plant, label=lab)
        ax[1].plot(tr.t, tr.x[:, 2] * 1e3, label=lab)
    ax[0].set_ylabel("true normal force [N]"), ax[1].set_ylabel("tool z [mm]")
    for a in ax:
        a.set_xlabel("t [s]"), a.legend(), a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "impact.png", dpi=90)
    rows = [{k: v for k, v in r.items() if k != "trace"} for r in runs]
    sweep = [{k: v for k, v in run(it, speed=sp).items() if k != "trace"} for sp in SWEEP for it in (0.05, 0.0)]
    res = {"paper": f"no bounce at impact speeds up to 4.0 in/s ({PAPER['impact_speed_m_s']:.3f} m/s)", "rows": rows,
           "speed_sweep": sweep}
    write(out, "impact", res)
    print("approach [m/s]  eq48  impact speed [m/s]  contact losses  time out of contact [s]  peak force [N]")
    for r in rows + sweep:
        eq48 = "yes" if r["impact_time_s"] else "no"
        print(f"{r['approach_speed_m_s']:13.2f}  {eq48:4s}  {r['impact_speed_m_s']:18.3f}  "
              f"{r['contact_losses_after_first_touch']:14d}  {r['time_out_of_contact_s']:23.3f}  "
              f"{r['peak_force_n']:14.1f}")
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

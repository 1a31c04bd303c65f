"""Khatib 1987 sec. IX: square-wave force on a stiff surface, through the whole graph.

sim_plant (flexible PUMA, plane of 1e4 N/m 5 mm under the tool), force_sensor_driver (Lord 15-50,
416 Hz, sim time), torque_servo (500 Hz), dynamics_coefficients (100 Hz) and opspace_controller
(200 Hz, eq. (47) with z force-controlled) as separate processes in lockstep; the force command
steps between -10 N and -20 N (the tool's push, base z) every 0.25 s.  The same run in one process
(inprocess.py, true contact force 4 ms late) is beside it, and both again with the wrist's free-link
torque loops kept in contact (``constrained_in_contact`` false, the chattering baseline of issue 31).
Paper: rise < 0.02 s, steady error < 12 %.

    .venv/bin/python -m experiments.khatib1987.force_square_wave [--out DIR] [--half-periods 4]
"""
from __future__ import annotations

import argparse

import numpy as np

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import PAPER, TARGETS, plt, square_wave_metrics, write
from experiments.khatib1987.graph_run import Q_PRESS

LEVELS, HALF, F0 = (-20.0, -10.0), 0.25, -15.0
T_SETTLE = 1.0
"""The square wave starts here [s]: the tool touches at 0.3 s, and its impact swing (to -23 N) is over
0.5 s later, so the first step starts from a settled -15 N press.  From 0.5 s it started 0.2 s after the
touch, with the force still swinging back (0.04 s rise against 0.02 s for every later step)."""
CONTROLLER = {"blend_time": 0.0}
"""A step is what the experiment commands: no reference blending."""


def schedule(n_half: int) -> list:
    return [(0.0, F0)] + [(T_SETTLE + i * HALF, LEVELS[i % 2]) for i in range(n_half)]


def force_of_t(t: float) -> float:
    return F0 if t < T_SETTLE else LEVELS[int((t - T_SETTLE) / HALF) % 2]


def graph(n_half: int = 4, domain_id=None, servo_rate: float = 200.0, coeff_rate: float = 100.0,
          torque_rate: float = 500.0, constrained_in_contact: bool = True):
    """The square wave through the graph; ``constrained_in_contact`` False: the wrist joints keep their
    free-link torque loops in contact (opspace_controller's parameter; the baseline of issue 31)."""
    from experiments.khatib1987.graph_run import run
    r = run(schedule(n_half), T_SETTLE + n_half * HALF, domain_id=domain_id, servo_rate=servo_rate,
            coeff_rate=coeff_rate, torque_rate=torque_rate,
            controller={**CONTROLLER, "constrained_in_contact": constrained_in_contact})
    m = square_wave_metrics(r.t, r.f_meas, LEVELS, T_SETTLE, HALF, F0)
    m["true_force_500hz"] = square_wave_metrics(r.t_plant, -r.f_true_plant, LEVELS, T_SETTLE, HALF, F0)
    return r, m


def in_process(n_half: int = 4, **kw):
    """The same square wave in one process (``inprocess.run``; ``kw`` passed on)."""
    from experiments.khatib1987.inprocess import run
    from opspace_controller.servo import ServoConfig
    r = run(force_of_t, T_SETTLE + n_half * HALF, q0=Q_PRESS, cfg=ServoConfig(blend_time=0.0),
            progress_desc="in process, plant time", **kw)
    return r, square_wave_metrics(r.t, r.f_meas, LEVELS, T_SETTLE, HALF, F0)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "force_square_wave")
    ap.add_argument("--half-periods", type=int, default=4)
    a = ap.parse_args(argv)
    out = out_dir(a.out)
    rg, mg = graph(a.half_periods)
    _, mf = graph(a.half_periods, constrained_in_contact=False)
    ri, mi = in_process(a.half_periods)
    _, mif = in_process(a.half_periods, constrained_in_contact=False)
    p = plt()
    fig, ax = p.subplots(2, 1, figsize=(9, 7))
    ax[0].plot(rg.t, rg.f_meas, label="graph: measured (sensor driver)")
    ax[0].plot(rg.t, -rg.f_true, ":", label="graph: true contact force")
    ax[0].plot(ri.t, ri.f_meas, "--", lw=0.8, label="in process")
    ax[0].step(rg.t, rg.f_cmd, "k", where="post", lw=0.8, label="command")
    ax[1].plot(rg.t, rg.x[:, 2] * 1e3, label="graph: tool z")
    ax[0].set_ylabel("force on surface, base z [N]"), ax[1].set_ylabel("z [mm]")
    for x in ax:
        x.set_xlabel("t [s]"), x.legend(fontsize=7), x.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "force_square_wave.png", dpi=90)
    res = {"paper": {"rise_s": PAPER["force_rise_s"], "steady_error": PAPER["force_steady_error"]},
           "targets": TARGETS, "graph": mg, "in_process": mi, "graph_run": rg.info,
           "free_wrist": {"graph": mf, "in_process": mif,
                          "note": "constrained_in_contact false: joints 4 and 5 keep their free-link torque "
                                  "loops in contact, which run bang-bang against the tip's stick friction"},
           "definition": "rise 10-90 % per transition (measured force at the servo samples; true contact force "
                         "at every plant sample); steady error |mean of last 40 % of half period - level| / step"}
    write(out, "force_square_wave", res)
    print(f"paper: rise < {PAPER['force_rise_s']} s, steady error < {PAPER['force_steady_error']:.0%}")
    for k, m in (("graph", mg), ("graph, true 500 Hz", mg["true_force_500hz"]), ("in process", mi),
                 ("graph, free wrist", mf), ("in process, free wrist", mif)):
        print(f"{k:10s}: rise {np.round(m['rise_s'], 4)} s (max {m['rise_max_s']:.4f}), steady error "
              f"{np.round(m['steady_error_of_step'], 4)} (max {m['steady_error_max']:.2%})")
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

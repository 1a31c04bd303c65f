"""Khatib 1987 Fig. 5: a 2-link planar arm moved into and out of its singular configuration (sec. VIII).

Goal first at full reach (x = l1 + l2: the stretched singularity), then back at x = 1.5 m on the
singular direction.  In the neighbourhood s(q) <= s0 the coefficients restrict Lambda to the
well-conditioned subspace and the servo controls the singular direction through s(q) with null-space
joint forces; the sign of s when leaving selects the posture (elbow +/-).  Rigid arm, ABA at 1 kHz.

    .venv/bin/python -m experiments.khatib1987.fig5 [--out DIR]
"""
from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import plt, write
from opspace_controller.dynamics import DynamicsCoefficientsLaw
from opspace_controller.servo import OpspaceServo, ServoConfig
from opspace_controller.task import TaskGains
from robot_models import planar_2link

S0 = 0.2
"""Singular neighbourhood s(q) = sigma_min(J) <= S0 [m/rad] (eq. 70)."""


def run(posture: float, t_in: float = 2.0, t_out: float = 2.0, dt: float = 1e-3) -> dict:
    r = planar_2link()
    dyn = DynamicsCoefficientsLaw(r, frame="ee", axes=(0, 1), tool=None, s0=S0)
    servo = OpspaceServo(dyn, ServoConfig(k_vq=0.0, v_max=0.0, singular_posture=posture),
                         TaskGains(kp=np.full(6, 100.0), kv=np.full(6, 20.0)))
    data = dyn.model.createData()
    q, v = np.array([0.3, 0.6]), np.zeros(2)
    servo.set_goal(0.0, np.array([2.0, 0.0, 0.0]), np.eye(3))
    rec = {k: [] for k in ("t", "q", "x", "s", "singular", "tau")}
    for k in range(int(round((t_in + t_out) / dt))):
        t = k * dt
        if k == int(round(t_in / dt)):
            servo.set_goal(t, np.array([1.5, 0.0, 0.0]), np.eye(3))
        c = dyn(q, v)
        o = servo.step(t, q, v, c, 0.0)
        for key, val in (("t", t), ("q", q.copy()), ("x", o.x[:2].copy()), ("s", servo.signed_s(q)),
                         ("singular", c.singular), ("tau", o.tau.copy())):
            rec[key].append(val)
        v = v + pin.aba(dyn.model, data, q, v, o.tau) * dt
        q = q + v * dt
    a = {k: np.array(val) for k, val in rec.items()}
    i_in = int(round(t_in / dt)) - 1
    return {"posture": posture, **a, "x_at_singularity_m": float(a["x"][i_in, 0]),
            "q2_at_singularity_rad": float(a["q"][i_in, 1]), "final_x_m": a["x"][-1].tolist(),
            "final_q2_rad": float(a["q"][-1, 1]), "max_abs_torque_nm": float(np.abs(a["tau"]).max()),
            "time_in_singular_neighbourhood_s": float(a["singular"].sum() * dt)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "fig5")
    out = out_dir(ap.parse_args(argv).out)
    runs = [run(p) for p in progress.track((1.0, -1.0), "fig5", "run")]
    p = plt()
    fig, ax = p.subplots(1, 3, figsize=(14, 4))
    for r in runs:
        lab = f"posture {r['posture']:+.0f}"
        ax[0].plot(r["t"], r["x"][:, 0], label=lab)
        ax[1].plot(r["t"], r["s"], label=lab)
        for i in range(0, len(r["t"]), 250):
            q1, q2 = r["q"][i]
            pts = np.array([[0, 0], [np.cos(q1), np.sin(q1)],
                            [np.cos(q1) + np.cos(q1 + q2), np.sin(q1) + np.sin(q1 + q2)]])
            ax[2].plot(pts[:, 0], pts[:, 1], "-", lw=0.6, color="C0" if r["posture"] > 0 else "C1")
    ax[0].set_ylabel("x(t), singular direction [m]"), ax[1].set_ylabel("s(q) signed [m/rad]")
    ax[1].axhline(S0, ls=":", c="k"), ax[1].axhline(-S0, ls=":", c="k")
    ax[2].set_aspect("equal"), ax[2].set_title("postures (every 0.25 s)")
    for a in ax[:2]:
        a.set_xlabel("t [s]"), a.legend()
    fig.tight_layout()
    fig.savefig(out / "fig5.png", dpi=90)
    keys = ("posture", "x_at_singularity_m", "q2_at_singularity_rad", "final_x_m", "final_q2_rad",
            "max_abs_torque_nm", "time_in_singular_neighbourhood_s")
    res = {"paper": "Fig 5: into and out of the singular configuration, two postures; x(t) along the singular "
                    "direction", "s0": S0, "rows": [{k: r[k] for k in keys} for r in runs]}
    write(out, "fig5", res)
    for r in res["rows"]:
        print(r)
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

"""Khatib 1987 Fig. 4: stabilisation of a redundant arm by null-space damping (eqs. (58), (63)-(67)).

3-link planar arm (robot_models.planar_3link), end-effector at its goal, every joint starting at
0.5 rad/s, controlled by eq. (58) (k_vq = 0: the joints keep moving, eq. (62)) and by eq. (67)
(k_vq > 0: they come to rest).  Rigid arm, Pinocchio ABA at 1 kHz.

    .venv/bin/python -m experiments.khatib1987.fig4 [--out DIR]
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
from robot_models import planar_3link


def run(k_vq: float, duration: float = 3.0, dt: float = 1e-3, qd0: float = 0.5) -> dict:
    r = planar_3link()
    dyn = DynamicsCoefficientsLaw(r, frame="ee", axes=(0, 1), tool=None)
    servo = OpspaceServo(dyn, ServoConfig(k_vq=k_vq, v_max=0.0), TaskGains(kp=np.full(6, 100.0), kv=np.full(6, 20.0)))
    data = dyn.model.createData()
    q, v = r.q_home.copy(), np.full(3, qd0)
    t, qs, vs, xs = [], [], [], []
    for k in range(int(round(duration / dt))):
        o = servo.step(k * dt, q, v, dyn(q, v), 0.0)
        t.append(k * dt), qs.append(q.copy()), vs.append(v.copy()), xs.append(o.x[:2].copy())
        v = v + pin.aba(dyn.model, data, q, v, o.tau) * dt
        q = q + v * dt
    t, qs, vs, xs = map(np.array, (t, qs, vs, xs))
    return {"k_vq": k_vq, "t": t, "q": qs, "qd": vs, "x": xs,
            "final_joint_speed": float(np.linalg.norm(vs[-1])),
            "max_ee_excursion_m": float(np.abs(xs - xs[0]).max()),
            "final_ee_error_m": float(np.linalg.norm(xs[-1] - xs[0]))}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "fig4")
    out = out_dir(ap.parse_args(argv).out)
    runs = [run(k) for k in progress.track((0.0, 10.0), "fig4", "run")]
    p = plt()
    fig, ax = p.subplots(2, 2, figsize=(10, 7))
    for j, r in enumerate(runs):
        ax[0, j].plot(r["t"], r["q"])
        ax[0, j].set_title("(a) eq. (58), no null-space damping" if j == 0 else "(b) eq. (67), k_vq = 10 1/s")
        ax[0, j].set_ylabel("q [rad]")
        ax[1, j].plot(r["t"], np.linalg.norm(r["qd"], axis=1))
        ax[1, j].set_ylabel("|qd| [rad/s]")
        ax[1, j].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "fig4.png", dpi=90)
    res = {"paper": "Fig 4(a): joints keep moving with the end-effector at rest; (b): with Gamma_s they stop",
           "rows": [{k: r[k] for k in ("k_vq", "final_joint_speed", "max_ee_excursion_m", "final_ee_error_m")}
                    for r in runs]}
    write(out, "fig4", res)
    for r in res["rows"]:
        print(f"k_vq = {r['k_vq']:5.1f} 1/s: |qd(3 s)| = {r['final_joint_speed']:.3g} rad/s, "
              f"end-effector excursion {r['max_ee_excursion_m']:.3f} m (initial J qd), "
              f"final error {r['final_ee_error_m']:.2e} m")
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

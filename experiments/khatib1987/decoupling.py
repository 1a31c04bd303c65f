"""Khatib 1987 secs. IV / VI: dynamic decoupling -- the end-effector behaves as a unit mass (eqs. (29)-(41)).

Position steps of 2 cm along x, y, z at 5 PUMA configurations under eq. (31) (k_p = 400 1/s^2,
k_v = 40 1/s: a critically damped unit mass).  With full compensation on a rigid arm (Pinocchio ABA,
ideal joint torques) the 10-90 % rise times agree with each other and with the unit-mass prediction;
the same steps on sim_plant's flexible arm through the joint-torque servo are reported beside them.

    .venv/bin/python -m experiments.khatib1987.decoupling [--out DIR] [--rate 200]
"""
from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import rise_time, write
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.servo import OpspaceServo, ServoConfig
from opspace_controller.task import TaskGains

KP, KV, STEP = 400.0, 40.0, 0.02
CONFIGS = np.array([[0.0, 0.785, -3.142, 0.0, -0.785, 0.0], [0.3, 0.6, -2.9, 0.2, -0.9, 0.1],
                    [-0.4, 0.9, -3.3, -0.3, -0.6, 0.0], [0.6, 0.5, -2.7, 0.4, -1.1, 0.3],
                    [-0.2, 1.0, -3.0, 0.1, -0.4, -0.2]])
"""Five non-singular PUMA configurations [rad] around the pressing posture."""


def unit_mass_rise(dt: float = 1e-5) -> float:
    """10-90 % rise of xdd = -kp (x - 1) - kv xd from rest (eq. 31 on a unit mass) [s]."""
    x = v = 0.0
    t, xs = [], []
    for k in range(int(1.0 / dt)):
        v += (-KP * (x - 1.0) - KV * v) * dt
        x += v * dt
        t.append(k * dt), xs.append(x)
    return rise_time(np.array(t), np.array(xs), 0.0, 1.0)


def rigid_step(q0, axis: int, servo_rate: float = 1000.0, coeff_rate: float = 1000.0, duration: float = 0.6,
               dt: float = 5e-4) -> float:
    """10-90 % rise [s] of a STEP along ``axis`` on the rigid arm, servo / coefficients at the given rates."""
    dyn = make_dynamics("puma560", "tool0", [0, 1, 2, 3, 4, 5], 0.02)
    servo = OpspaceServo(dyn, ServoConfig(v_max=0.0, blend_time=0.0), TaskGains(kp=np.full(6, KP), kv=np.full(6, KV)))
    data = dyn.model.createData()
    q, v = np.array(q0, dtype=float), np.zeros(6)
    p0, R0, _, _ = servo.kinematics(q, v)
    goal = p0.copy()
    goal[axis] += STEP
    servo.set_goal(0.0, goal, R0)
    se, ce = int(round(1 / (servo_rate * dt))), int(round(1 / (coeff_rate * dt)))
    t, xs, tau, c = [], [], None, None
    for k in range(int(round(duration / dt))):
        if k % ce == 0:
            c, tc = dyn(q, v), k * dt
        if k % se == 0:
            o = servo.step(k * dt, q, v, c, k * dt - tc)
            tau = o.tau
            t.append(k * dt), xs.append(o.x[axis])
        v = v + pin.aba(dyn.model, data, q, v, tau) * dt
        q = q + v * dt
    return rise_time(np.array(t), np.array(xs), p0[axis], goal[axis])


def flexible_step(q0, axis: int, servo_rate: float = 200.0, duration: float = 0.6, probe: str = "as is") -> float:
    """The same step on sim_plant's flexible arm with the joint-torque servo (in process, lockstep timing);
    ``probe``: one of PROBES, the arm with one of its imperfections removed or the rotors in Lambda."""
    from experiments.khatib1987.inprocess import run
    dyn = make_dynamics("puma560", "tool0", [0, 1, 2], 0.02)
    pin.framesForwardKinematics(dyn.model, dyn.data, np.asarray(q0, dtype=float))
    p0 = dyn.data.oMf[dyn.frame_id].translation.copy()
    goal = p0.copy()
    goal[axis] += STEP
    r = run(lambda t: 0.0, duration, servo_rate=servo_rate, contact=False, z_force=False, q0=q0,
            cfg=ServoConfig(v_max=0.0, blend_time=0.0), gains=TaskGains(kp=np.full(6, KP), kv=np.full(6, KV)),
            goal_of_t=lambda t: goal if t == 0.0 else None, armature=probe == "rotors in Lambda",
            plant_config=_probe_plant(probe))
    return rise_time(r.t, r.x[:, axis], p0[axis], goal[axis])


PROBES = ("as is", "no link viscous friction", "no friction", "ideal torque sensors", "rotors in Lambda")
"""What the flexible arm's spread is made of: the same 15 steps with one thing changed each (issue 31)."""


def _probe_plant(probe: str) -> dict:
    from dataclasses import replace
    from robot_models import TorqueSensorParams, puma560_drives
    if probe == "no link viscous friction":
        return {"drives": [replace(d, link_viscous=0.0) for d in puma560_drives()]}
    if probe == "no friction":
        return {"drives": [d.frictionless() for d in puma560_drives()]}
    if probe == "ideal torque sensors":
        return {"sensors": TorqueSensorParams.ideal()}
    if probe not in PROBES:
        raise ValueError(f"unknown probe {probe!r} (one of {PROBES})")
    return {}


def probes(configs=CONFIGS, servo_rate: float = 200.0) -> dict:
    """Rise-time spread over the 15 flexible-arm steps per probe of PROBES [-]."""
    out = {}
    with progress.Bar(len(PROBES) * 3 * len(configs), "decoupling probes", "step") as bar:
        for probe in PROBES:
            vals = []
            for q0 in configs:
                for ax in range(3):
                    vals.append(flexible_step(q0, ax, servo_rate, probe=probe))
                    bar.update()
            v = np.array(vals)
            out[probe] = {"min_s": float(np.nanmin(v)), "max_s": float(np.nanmax(v)),
                          "unreached": int(np.isnan(v).sum()),
                          "spread": float((np.nanmax(v) - np.nanmin(v)) / np.nanmean(v))}
    return out


def compute(configs=CONFIGS, servo_rate: float = 200.0, flexible: bool = True) -> dict:
    pred = unit_mass_rise()
    rows = []
    with progress.Bar(3 * len(configs), "decoupling", "step") as bar:
        for i, q0 in enumerate(configs):
            row = {"config": i, "q0": list(map(float, q0))}
            for ax, name in enumerate("xyz"):
                row[f"rigid_1000_{name}_s"] = rigid_step(q0, ax)
                row[f"rigid_{int(servo_rate)}_{name}_s"] = rigid_step(q0, ax, servo_rate, servo_rate / 2)
                if flexible:
                    row[f"flexible_{int(servo_rate)}_{name}_s"] = flexible_step(q0, ax, servo_rate)
                bar.update()
            rows.append(row)
    summary = {}
    for kind in ["rigid_1000", f"rigid_{int(servo_rate)}"] + ([f"flexible_{int(servo_rate)}"] if flexible else []):
        vals = np.array([r[f"{kind}_{n}_s"] for r in rows for n in "xyz"])
        summary[kind] = {"min_s": float(vals.min()), "max_s": float(vals.max()),
                         "spread": float((vals.max() - vals.min()) / vals.mean()),
                         "max_dev_from_unit_mass": float(np.abs(vals / pred - 1).max())}
    return {"unit_mass_rise_s": pred, "kp": KP, "kv": KV, "step_m": STEP, "rows": rows, "summary": summary,
            "criterion": "rigid, full compensation: all rise times within 5 % of each other and of the unit-mass one"}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "decoupling")
    ap.add_argument("--rate", type=float, default=200.0, help="servo rate of the second rigid and the flexible run")
    a = ap.parse_args(argv)
    out = out_dir(a.out)
    res = compute(servo_rate=a.rate)
    res["flexible_probes"] = probes(servo_rate=a.rate)
    write(out, "decoupling", res)
    print(f"unit-mass prediction: {res['unit_mass_rise_s'] * 1e3:.1f} ms")
    for k, v in res["summary"].items():
        print(f"{k:14s} rise {v['min_s'] * 1e3:.1f}-{v['max_s'] * 1e3:.1f} ms, spread {v['spread']:.1%}, "
              f"max deviation from unit mass {v['max_dev_from_unit_mass']:.1%}")
    for k, v in res["flexible_probes"].items():
        print(f"flexible, {k:26s} rise {v['min_s'] * 1e3:.1f}-{v['max_s'] * 1e3:.1f} ms, spread {v['spread']:.1%}"
              + (f", {v['unreached']} steps never reach 90 %" if v["unreached"] else ""))
    progress.done([out])
    return res


if __name__ == "__main__":
    main()

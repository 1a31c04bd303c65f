"""Routine timing table beside Volpe & Khosla 1993 Fig 3 (MC3200 column), our Python implementations.

    .venv/bin/python bench/routine_timing.py [--reps 2000] [--batches 7] [--out DIR]

Each row times the same routine as the paper's (per call, median over batches of ``reps`` calls,
in-process, no middleware): sgtoft() on the Lord 15-50 emulation, forward kinematics + Jacobian and
inverse dynamics on Pinocchio (robot_models PUMA 560 + tool), the opspace_controller.strategies
steps, the composite Cartesian laws of Fig 3 (x, xg, xfg, xfct, imp, impct) built from them, and the
whole 300 Hz servo period (sgtoft + FK/J + strategy + J^T + g + the torque_servo joint law).
Figures depend on the machine and its load; never asserted.  from320s()/to320s() have no
counterpart here (joint I/O is DDS: bench/dds_latency.py).  ``--out DIR`` also writes the table as
``DIR/routine_timing.json`` with the machine's load (docs/reproduction.md reads it).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from force_graph import progress  # noqa: E402
from force_sensor_driver import LordStream, LordStreamConfig, SgtoftConfig, SgtoftDriver  # noqa: E402
from opspace_controller.strategies import (CartesianPD, ImpedanceFull, ImpedanceSteadyState, Integral,  # noqa: E402
                                           JointPID, PDFiltered, Proportional, ResolvedAcceleration,
                                           StrategyReference, StrategyState)
from opspace_controller.strategies.impact import ImpactControl  # noqa: E402
from robot_models import PUMA560_QN, ToolParams, puma560, with_tool  # noqa: E402

# Fig 3, MC3200 column [us]
PAPER_US = {
    "sincos()": 72, "sgtoft()": 60, "invdynamics": 714, "gravcomp()": 130, "fkj()": 43, "fkjij()": 151,
    "pd()": 25, "pid()": 35, "pdg()": 160, "x()": 236, "xg()": 382, "xfg()": 578, "xfct()": 1261,
    "imp()": 550, "impct()": 1200, "from320s()": 63, "to320s()": 48,
}
DT = 1.0 / 300.0
N_ROUTINES = 15 + 8 + 1
"""Rows :func:`build_rows` times (Fig 3 routines, strategy steps, servo period): the progress bar's total."""


_status: list = []
"""The status line of a running :func:`build_rows` (routines timed so far), if any."""


def time_us(fn, reps: int, batches: int) -> float:
    """Median over batches of the mean time per call [us]."""
    fn()
    out = []
    for _ in range(batches):
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            fn()
        out.append((time.perf_counter_ns() - t0) / reps / 1e3)
    for line in _status:  # after the timed calls: never inside a measurement
        line.update(1)
    return float(np.median(out))


class Arm:
    """Pinocchio PUMA 560 + tool as the controller sees it (robot_models only)."""

    def __init__(self):
        robot = puma560(with_motor_inertia=True)
        self.model, self.sensor, self.tip = with_tool(robot, robot.ee_frame, ToolParams())
        self.data = self.model.createData()
        self.q = PUMA560_QN.copy()
        self.qd = np.full(6, 0.05)

    def fkj(self):
        pin.forwardKinematics(self.model, self.data, self.q)
        pin.computeJointJacobians(self.model, self.data, self.q)
        pin.updateFramePlacements(self.model, self.data)
        return self.data.oMf[self.tip], pin.getFrameJacobian(self.model, self.data, self.tip,
                                                             pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def fkjij(self):
        x, j = self.fkj()
        return x, j, np.linalg.inv(j)

    def gravity(self):
        return pin.computeGeneralizedGravity(self.model, self.data, self.q)

    def rnea(self, qdd):
        return pin.rnea(self.model, self.data, self.q, self.qd, qdd)

    def lam(self, j):
        m = pin.crba(self.model, self.data, self.q)
        return np.linalg.inv(j @ np.linalg.solve(m, j.T))


def state_from(arm, x, j, f=None, lam=None):
    p = np.concatenate([x.translation, pin.log3(x.rotation)])
    return StrategyState(t=0.0, x=p, xd=j @ arm.qd, f=np.zeros(6) if f is None else f, Lambda=lam)


def build_rows(reps: int, batches: int) -> list[tuple[str, float, str]]:
    """The table rows (routine, ours [us], what we time), with a progress bar on stderr while timing."""
    with progress.Bar(N_ROUTINES, "routine timing", "routine") as bar:
        _status.append(bar)
        try:
            return _build_rows(reps, batches)
        finally:
            _status.remove(bar)


def _build_rows(reps: int, batches: int) -> list[tuple[str, float, str]]:
    arm = Arm()
    stream = LordStream(LordStreamConfig(seed=1))
    drv = SgtoftDriver(SgtoftConfig.from_calibration(stream.calibration, auto_tare=False))
    drv.set_bias(stream.bias_counts(0.0))
    gs = stream.acquire(np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]))
    r_ws, _ = np.eye(3), None
    p_tip = np.array([0.0, 0.0, -0.10])
    seq = [0]

    def sgtoft():
        seq[0] += 1
        return drv.process(gs.counts, seq[0], stamp_s=0.0, r_world_sensor=r_ws, r_out_sensor=r_ws,
                           p_out_sensor=p_tip).wrench

    ref = StrategyReference(x=np.zeros(6), f=np.array([0, 0, -10.0, 0, 0, 0]))
    laws = {"Proportional eq (1)": Proportional(), "Integral eq (2)": Integral(feedforward=True),
            "PD filtered eq (5)": PDFiltered(), "Impedance s.s. eq (22)": ImpedanceSteadyState(),
            "Impedance full eq (21)": ImpedanceFull(), "Cartesian PD eq (25)": CartesianPD(),
            "Resolved accel. eq (26)": ResolvedAcceleration(), "Impact control (6.5)": ImpactControl(CartesianPD())}
    x0, j0 = arm.fkj()
    st = state_from(arm, x0, j0, lam=arm.lam(j0))
    pid, pd = JointPID(k_i=1.0), JointPID(k_i=0.0)
    jst = StrategyState(q=arm.q, qd=arm.qd)
    jref = StrategyReference(q=arm.q + 0.01)
    pd_law, fz = CartesianPD(), Integral(feedforward=True)
    mask = np.array([False, False, True, False, False, False])

    def x_ctrl(grav=False, force=False, dyn=False, imp=None):
        w_meas = sgtoft() if force else None
        x, j = arm.fkj()
        s = state_from(arm, x, j, None if w_meas is None else w_meas)
        if imp == "full":
            s.Lambda = arm.lam(j)
            w = laws["Impedance full eq (21)"](s, ref, DT).wrench
        elif imp == "ss":
            w = laws["Impedance s.s. eq (22)"](s, ref, DT).wrench
        else:
            w = pd_law(s, ref, DT).wrench
            if force:
                w[mask] = fz(s, ref, DT).wrench[mask]
        if dyn:    # computed torque: tau = M J^-1 (xdd - Jdot qd) + h (eqs 13, 15), via RNEA
            jinv = np.linalg.inv(j)
            return arm.rnea(jinv @ w) + j.T @ (s.f if force else 0.0)
        tau = j.T @ w
        return tau + arm.gravity() if grav else tau

    from torque_servo.full_arm import arm_law
    servo = arm_law(1000.0)
    tau_meas = arm.gravity().copy()

    def servo_period():
        tau = x_ctrl(grav=True, force=True)
        return servo(tau, tau_meas)

    rows = [
        ("sincos()", time_us(lambda: (np.sin(arm.q), np.cos(arm.q)), reps, batches), "numpy sin, cos of 6 angles"),
        ("sgtoft()", time_us(sgtoft, reps, batches), "force_sensor_driver SgtoftDriver.process, 5 steps"),
        ("invdynamics", time_us(lambda: arm.rnea(np.zeros(6)), reps, batches), "pin.rnea (Newton-Euler)"),
        ("gravcomp()", time_us(arm.gravity, reps, batches), "pin.computeGeneralizedGravity"),
        ("fkj()", time_us(arm.fkj, reps, batches), "pin FK + frame Jacobian (tool tip)"),
        ("fkjij()", time_us(arm.fkjij, reps, batches), "fkj + numpy inv(J)"),
        ("pd()", time_us(lambda: pd(jst, jref, DT), reps, batches), "JointPID eq (23), K_i = 0"),
        ("pid()", time_us(lambda: pid(jst, jref, DT), reps, batches), "JointPID eq (23)"),
        ("pdg()", time_us(lambda: pd(jst, jref, DT).joint_torque + arm.gravity(), reps, batches), "pd + gravcomp"),
        ("x()", time_us(lambda: x_ctrl(), reps, batches), "fkj + CartesianPD eq (25) + J^T"),
        ("xg()", time_us(lambda: x_ctrl(grav=True), reps, batches), "x + gravcomp"),
        ("xfg()", time_us(lambda: x_ctrl(grav=True, force=True), reps, batches), "xg + sgtoft + Integral on z"),
        ("xfct()", time_us(lambda: x_ctrl(force=True, dyn=True), reps, batches), "xfg with RNEA computed torque"),
        ("imp()", time_us(lambda: x_ctrl(grav=True, force=True, imp="ss"), reps, batches), "eq (22) + sgtoft + g"),
        ("impct()", time_us(lambda: x_ctrl(force=True, dyn=True, imp="full"), reps, batches),
         "eq (21) with Lambda (crba) + RNEA"),
    ]
    for name, law in laws.items():
        rows.append((f"  step: {name}", time_us(lambda law=law: law(st, ref, DT), reps, batches),
                     "opspace_controller.strategies"))
    rows.append(("servo period", time_us(servo_period, max(reps // 4, 1), batches),
                 "xfg + torque_servo PerJointServoLaw (6 joints)"))
    return rows


def write_json(rows: list, folder: Path, reps: int, batches: int) -> Path:
    """``folder/routine_timing.json``: the rows of :func:`build_rows` beside Fig 3, and the machine's load."""
    out = [{"routine": name.strip(), "paper_us": PAPER_US.get(name), "ours_us": us, "what": what}
           for name, us, what in rows]
    f = Path(folder) / "routine_timing.json"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps({"source": "bench/routine_timing.py build_rows", "reps": reps, "batches": batches,
                             "load_average_1min": os.getloadavg()[0], "cpu_count": os.cpu_count(),
                             "rows": out}, indent=1))
    return f


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=2000, help="calls per batch")
    ap.add_argument("--batches", type=int, default=7, help="batches (median reported)")
    ap.add_argument("--out", type=Path, help="also write routine_timing.json into this folder")
    args = ap.parse_args(argv)
    rows = build_rows(args.reps, args.batches)
    written = write_json(rows, args.out, args.reps, args.batches) if args.out else None
    print(f"{'routine':<34} {'MC3200 [us]':>11} {'ours [us]':>10}  what we time")
    for name, us, what in rows:
        paper = PAPER_US.get(name)
        print(f"{name:<34} {paper if paper is not None else '':>11} {us:10.1f}  {what}")
    print(f"{'from320s() / to320s()':<34} {'63 / 48':>11} {'-':>10}  joint I/O over DDS: bench/dds_latency.py")
    print("(Python 3 + numpy + Pinocchio, one core; the machine may be loaded: figures are indicative)")
    progress.done(written, file=sys.stderr)
    return rows


if __name__ == "__main__":
    main()

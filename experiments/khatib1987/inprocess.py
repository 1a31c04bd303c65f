"""The two-level controller on sim_plant's flexible PUMA in one process (fast, deterministic).

Same laws as the graph (opspace_controller.servo + dynamics), same timing as the lockstep graph:
per plant period T = 2 ms the joint-torque servo (torque_servo.full_arm per-joint designs, 500 Hz)
or the open loop U = gamma_d / (N k_m g_a) acts; the opspace servo runs every ``servo_every``
periods, the coefficients every ``coeff_every``; the force measurement is the plant's contact force
(or the sensor wrench minus the tool weight) delayed by ``force_delay`` periods.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from force_graph import progress
from force_graph.delay import PeriodDelay
from opspace_controller.coeff_msg import make_dynamics
from force_graph.lockstep import Grid
from opspace_controller.phases import constrained_flags
from opspace_controller.servo import OpspaceServo, ServoConfig, VelocityEstimator
from opspace_controller.task import TaskGains, TaskSelection
from robot_models import PUMA560_QN

PERIOD = 0.002


@dataclass
class Run:
    t: np.ndarray
    f_meas: np.ndarray        # measured force exerted on the surface, base z [N]
    f_cmd: np.ndarray         # force reference, base z [N]
    f_true: np.ndarray        # ground-truth normal force [N]
    in_contact: np.ndarray
    phase: np.ndarray
    x: np.ndarray             # tool0 position [m]
    t_plant: np.ndarray = None        # every plant sample [s]
    contact_plant: np.ndarray = None  # ground-truth contact at every plant sample
    f_true_plant: np.ndarray = None   # ground-truth normal force at every plant sample [N]
    tau: np.ndarray = None            # joint torque commanded by the opspace servo, per servo step [N m]
    u: np.ndarray = None              # amplifier commands U at every plant period [V]
    info: dict = field(default_factory=dict)


def make_plant(height: float | None, stiffness: float = 1e4, rigid: bool = False, seed: int = 0, **config):
    """sim_plant's PUMA with a plane ``height`` [m] (None: free space); ``config``: more PlantConfig fields."""
    from sim_plant import ContactEnvironment, Plane, Plant, PlantConfig
    env = ContactEnvironment([Plane(point=(0.0, 0.0, height), stiffness=stiffness)] if height is not None else [])
    return Plant(PlantConfig(rigid=rigid, seed=seed, contact=env, **config))


def tip_z(dyn, q) -> float:
    import pinocchio as pin
    pin.framesForwardKinematics(dyn.model, dyn.data, np.asarray(q, dtype=float))
    return float(dyn.data.oMf[dyn.frame_id].translation[2])


def run(force_of_t, duration: float, servo_rate: float = 200.0, coeff_rate: float = 100.0, inner_loop: bool = True,
        gap: float = 0.005, stiffness: float = 1e4, rigid: bool = False, cfg: ServoConfig | None = None,
        gains: TaskGains | None = None, force_delay: int = 2, v0: float = 0.0, goal_of_t=None,
        z_force: bool = True, q0=None, armature: bool = False, contact: bool = True, period: float = PERIOD,
        friction_compensation: bool = True, progress_desc: str | None = None, transport_periods: int = 0,
        transport_design_s: float = 0.0, constrained_in_contact: bool = True, plant_config: dict | None = None) -> Run:
    """force_of_t(t) -> desired f_z [N] (base, the tool's push; negative = down); goal_of_t(t) -> goal position
    or None.  v0: initial downward tool speed [m/s] (impact tests); period: plant / torque-servo period [s];
    progress_desc: show a bar over plant time on stderr under this name (None: none).
    transport_periods: U reaches the amplifiers this many periods late (0 V before; the realtime graph's
    delay); transport_design_s: the torque servo is designed for that much extra delay [s]
    (torque_servo ``transport_delay``); constrained_in_contact: as opspace_controller's parameter, the joints a
    tip contact locks (robot data) get the torque servo's constrained compensator in the force phase;
    plant_config: more PlantConfig fields of the simulated arm (e.g. other drives or sensors)."""
    PERIOD = period
    from torque_servo.full_arm import PAPER_DELAY, arm_law

    q0 = PUMA560_QN.copy() if q0 is None else np.asarray(q0, dtype=float)
    dyn = make_dynamics("puma560", "tool0", [0, 1, 2, 3, 4, 5], 0.02, armature=armature)
    servo = OpspaceServo(dyn, cfg or ServoConfig(), gains or TaskGains())
    servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, not z_force])), gains or TaskGains())
    plant = make_plant(tip_z(dyn, q0) - gap if contact else None, stiffness, rigid, **(plant_config or {}))
    v_init = None
    if v0:
        J = dyn.jacobian(q0)
        v_init = np.linalg.solve(J, np.array([0, 0, -v0, 0, 0, 0]))
    out = plant.reset(q0, v_init)
    law = arm_law(1.0 / PERIOD, PAPER_DELAY, friction_compensation, transport_design_s) if inner_loop else None
    transport = PeriodDelay(transport_periods, np.zeros(6))
    kmga_n = np.array([d.gear_ratio * d.torque_constant * d.amp_gain for d in plant.drives])
    u_max = np.array([d.amp_limit for d in plant.drives])
    sgrid, cgrid = Grid(int(round(1e9 / servo_rate))), Grid(int(round(1e9 / coeff_rate)))   # as the lockstep graph
    vel = VelocityEstimator(3)
    n = int(round(duration / PERIOD))
    fz_hist = [0.0] * (force_delay + 1)
    rec = {k: [] for k in ("t", "fm", "fc", "ft", "c", "ph", "x", "tau")}
    coeffs, c_t, tau, w_prev, th_prev, f_set = None, 0.0, plant.gravity_torque(q0), np.zeros(6), out.motor_angle, None
    locked, cons = dyn.contact_locked & constrained_in_contact, np.zeros(6, dtype=bool)
    plant_rec, u_rec = [], []
    bar = progress.Bar(n * PERIOD, progress_desc, "s plant time", precision=2) if progress_desc else None
    for k in range(n):
        t = k * PERIOD
        if bar is not None and k % 50 == 0:
            bar.set(t)
        q = out.position
        qd = vel(t, q) if not (v0 and k == 0) else v_init
        fz_hist.append(-out.contact_force_world[2])
        f_meas = np.zeros(6)
        f_meas[2] = fz_hist[-1 - force_delay]
        t_ns = int(round(t * 1e9))
        servo_due = sgrid.due(t_ns)
        if cgrid.due(t_ns):
            coeffs, c_t = dyn(q, qd), t
        if servo_due:
            fd = float(force_of_t(t))
            if fd != f_set:
                servo.set_force(t, np.array([0, 0, fd, 0, 0, 0]))
                f_set = fd
            g = goal_of_t(t) if goal_of_t is not None else None
            if g is not None:
                g, v, a = g if isinstance(g, tuple) else (g, None, None)
                servo.set_goal(t, g, servo.goal[1] if servo.goal else servo.kinematics(q, qd)[1], v, a)
            o = servo.step(t, q, qd, coeffs, t - c_t, f_meas, force_delay * PERIOD)
            tau, cons = o.tau, constrained_flags(locked, o.phase)
            for key, v in (("t", t), ("fm", f_meas[2]), ("fc", servo.force_reference[2]), ("ph", o.phase),
                           ("x", o.x.copy()), ("tau", np.array(o.tau))):
                rec[key].append(v)
            rec["ft"].append(out.normal_force)
            rec["c"].append(bool(out.in_contact))
        if law is not None:
            u = law(tau, out.torque_measured, cons, motor_velocity=w_prev)
        else:
            u = np.clip(tau / kmga_n, -u_max, u_max)
        u = transport(u)
        u_rec.append(u)
        out = plant.step_control_period(u, PERIOD)
        plant_rec.append(((k + 1) * PERIOD, bool(out.in_contact), float(out.normal_force)))
        w_prev, th_prev = (out.motor_angle - th_prev) / PERIOD, out.motor_angle
    if bar is not None:
        bar.set(n * PERIOD)
        bar.close()
    a = {k: np.array(v) for k, v in rec.items()}
    pr = np.array(plant_rec)
    return Run(a["t"], a["fm"], a["fc"], a["ft"], a["c"], a["ph"], a["x"], pr[:, 0], pr[:, 1] > 0.5, pr[:, 2],
               tau=a["tau"], u=np.array(u_rec))

"""Lawrence 1988 in simulation: sinusoidal disturbances on sim_plant under an impedance law.

The plant is ``sim_plant.Plant`` in-process with the eq (2-2) torque/speed limit on.  Two setups:

- one joint: PUMA joint 3 alone (others locked, as on Pfeffer's rig) -- link inertia M_33 of the
  PUMA at ``PUMA560_QN`` with the tool (robot_models), joint-3 drive of Table II; no gravity;
- the arm: the six-joint PUMA at ``PUMA560_QN`` under a Cartesian impedance law, forced along
  one base_link axis at the tool tip; gravity off.

Drive data changes, each a model assumption of Lawrence's analysis: Coulomb friction and
stiction off (Z_m is linear), amplifier clip raised (eq (2-2) is then the only limit; the PUMA's
10 V clip is a pure torque limit below stall, see ``impedance_limits.puma.amplifier_torque``).
Gravity is off because a bias torque moves the operating point inside the torque/speed band and
the describing function of eq (2-4) is that of a symmetric clip.  ``rigid=True`` is Lawrence's
rigid joint; ``rigid=False`` keeps the flexible shafts (where the analysis fails near their modes).

The disturbance is applied as a prescribed force at the tool tip (:class:`TipForcing`, passed as
the plant's contact environment: the integrator adds J^T F to the link torques every internal
step).  For the one-joint setup the force is tangential at a lever r, so J^T F = tau_d.

First-harmonic identification: least squares of x(t) = x0 + sum_h (A_h cos h w t + B_h sin h w t)
over a whole number of periods after the transient; phasor X = A_1 - j B_1 (x = Re X e^{jwt});
Z = T_d / Theta.  Harmonic distortion = |harmonics 2..5| / |first|.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from impedance_limits.describing import JointLimits, MassSpringDamper
from impedance_limits.multijoint import joint_response
from impedance_limits.puma import (
    cartesian_law_joint_impedance,
    cartesian_pd_gains,
    joint_actuator,
    joint_open_loop,
    puma_at,
)
from robot_models import (
    PUMA560_QN,
    DriveData,
    RobotModel,
    ToolParams,
    pfeffer_joint3,
    puma560,
    puma560_drives,
    with_tool,
)
from sim_plant import ContactEnvironment, Plant, PlantConfig
from sim_plant.contact import ContactState

CONTROL_PERIOD = 0.001
"""Impedance-law period [s] (1 kHz; the plant integrates at 5 kHz inside it)."""
LEVER = 1.0
"""Lever [m] of the tangential tip force that makes the one-joint disturbance torque."""
JOINT = 2
"""Index of PUMA joint 3 (Pfeffer's joint; 0-based)."""
JOINT_ZC = MassSpringDamper(m=0.0, b=40.0, k=2000.0)
"""Desired one-joint impedance: k [N m/rad], b [N m s/rad]; m is set to the natural inertia
(a PD law cannot move it without acceleration feedback)."""
CART_K, CART_B = 5000.0, 100.0
"""Cartesian impedance law along each translation: k [N/m], b [N s/m] (rotations: x (0.1 m)^2)."""


class _Everywhere:
    """A 'surface' that always touches, so the integrator asks the forcing every step."""

    def penetration(self, x):
        return 1.0, np.array([0.0, 0.0, 1.0])

    def clearance(self, x) -> float:
        return 0.0                                    # always within reach: tested at every step


class TipForcing(ContactEnvironment):
    """Prescribed tool-tip force F(t, x) [N, base_link axes] instead of a contact.

    The plant calls :meth:`force` once per internal step (dt [s]); the call count is the time.
    Every applied force is logged (``times``, ``forces``) so the disturbance is measured, not assumed.
    """

    def __init__(self, dt: float, force_fn):
        super().__init__(surfaces=[_Everywhere()])
        self.dt, self.force_fn = dt, force_fn
        self.k = 0
        self.times: list[float] = []
        self.forces: list[np.ndarray] = []
        self.points: list[np.ndarray] = []

    def force(self, x, v, damping_cap=np.inf) -> ContactState:
        t = self.k * self.dt
        self.k += 1
        f = np.asarray(self.force_fn(t, np.asarray(x)), float)
        self.times.append(t)
        self.forces.append(f)
        self.points.append(np.array(x, float))
        return ContactState(in_contact=True, penetration=0.0, normal_force=0.0, force=f)


def _check_forcing(forcing: TipForcing, plant: Plant, n_periods: int) -> None:
    """The forcing's clock is its call count: it must have been asked exactly once per step."""
    steps = n_periods * plant.steps_per_period(CONTROL_PERIOD)
    if forcing.k != steps:
        raise RuntimeError(f"tip forcing called {forcing.k} times in {steps} internal steps; "
                           "its time base would be wrong")


def lawrence_drive(d):
    """The drive as Lawrence models it: no Coulomb friction/stiction, no amplifier clip."""
    return replace(d, coulomb=0.0, stiction=0.0, cogging_amplitude=0.0, amp_limit=1e6)


# --------------------------------------------------------------------------- identification
def harmonics(t, x, omega: float, n_harm: int = 5) -> np.ndarray:
    """Complex phasors X_1..X_n (x = x0 + Re sum X_h e^{j h w t}) by least squares."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    cols = [np.ones_like(t)]
    for h in range(1, n_harm + 1):
        cols += [np.cos(h * omega * t), np.sin(h * omega * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), x, rcond=None)
    return np.array([coef[2 * h - 1] - 1j * coef[2 * h] for h in range(1, n_harm + 1)])


def distortion(ph: np.ndarray) -> float:
    """|harmonics 2..n| / |first harmonic| [-]."""
    return float(np.linalg.norm(ph[1:]) / max(abs(ph[0]), 1e-300))


def window(omega: float, settle_s: float = 0.4, settle_cycles: int = 3,
           measure_cycles: int = 4) -> tuple[float, float]:
    """(start, end) [s] of the measurement: after max(settle_s, settle_cycles periods), a whole
    number of periods rounded to the control period."""
    period = 2 * np.pi / omega
    start = max(settle_s, settle_cycles * period)
    start = np.ceil(start / period) * period
    return start, start + measure_cycles * period


# --------------------------------------------------------------------------- one joint
def one_joint_robot(link_inertia: float) -> RobotModel:
    """Joint 3 alone: a revolute joint about base_link z carrying I_l [kg m^2], frame ``ee`` at
    LEVER along x.  It sits on an idle prismatic joint along z (index 0, never loaded: the
    forcing is horizontal, no gravity, and z-translation is dynamically decoupled from rotation
    about z) only because the plant's contact hook needs nv >= 2 (Pinocchio returns a 1-D
    Jacobian for nv = 1, see the report)."""
    model = pin.Model()
    model.name = "puma_joint3"
    slide = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "slide")
    model.appendBodyToJoint(slide, pin.Inertia(1.0, np.zeros(3), np.diag([1e-3, 1e-3, 1e-3])),
                            pin.SE3.Identity())
    jid = model.addJoint(slide, pin.JointModelRZ(), pin.SE3.Identity(), "joint3")
    model.appendBodyToJoint(jid, pin.Inertia(1.0, np.zeros(3), np.diag([1e-3, 1e-3, link_inertia])),
                            pin.SE3.Identity())
    model.addFrame(pin.Frame("ee", jid, 0, pin.SE3(np.eye(3), np.array([LEVER, 0.0, 0.0])),
                             pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion.Zero()
    return RobotModel("puma_joint3", model, DriveData.none(2), "ee", np.zeros(2))


def joint3_link_inertia(q=None) -> float:
    """M_33 [kg m^2] of the PUMA (tool on, no rotor) at q (default PUMA560_QN): joint 3 with the
    other joints locked."""
    robot = puma560(with_motor_inertia=False)
    model, _, _ = with_tool(robot, robot.ee_frame, ToolParams())
    return float(pin.crba(model, model.createData(), np.array(PUMA560_QN if q is None else q))[2, 2])


@dataclass
class JointSetup:
    """The one-joint experiment: the analysis model and how to build the plant."""

    link_inertia: float
    drive: object
    limits: JointLimits

    @classmethod
    def default(cls, Zc: MassSpringDamper | None = None) -> JointSetup:
        il = joint3_link_inertia()
        drive = lawrence_drive(pfeffer_joint3())
        zm = joint_open_loop(drive, il)
        zc = JOINT_ZC if Zc is None else Zc
        if zc.m == 0.0:
            zc = replace(zc, m=zm.m)
        return cls(il, drive, JointLimits(zm, zc, joint_actuator(drive)))

    def law(self, theta: float, theta_dot: float) -> float:
        """One-joint impedance law tau_a = C theta, C = Z_m - Z_c (Lawrence eq (1-2)) with
        m_c = m (no inertia shaping): tau_a = -k theta - (b - f) theta' -- a PD term plus the
        feed-forward f theta' that cancels the drive's own viscous friction f (Hogan's
        impedance law, Z_c = m s^2 + b s + k)."""
        zm, zc = self.limits.Zm, self.limits.Zc
        return -zc.k * theta - (zc.b - zm.b) * theta_dot


@dataclass
class Measurement:
    omega: float          # [rad/s]
    d: float              # disturbance amplitude [N m] (or [N])
    Z: complex            # first-harmonic impedance [N m/rad] (or [N/m])
    theta_amp: float      # first-harmonic motion amplitude [rad] (or [m])
    distortion: float     # harmonics 2..5 / first, of the motion
    peak_torque_ratio: float   # max |tau' = tau_a + beta_o theta'| / tau_o at the limited joint(s)


def run_joint(setup: JointSetup, omega: float, d: float, rigid: bool = True,
              rate_hz: float = 5000.0, **win) -> tuple[Measurement, dict]:
    """Joint 3 under the impedance law, disturbance tau_d = d sin(w t) [N m]."""
    t0, t1 = window(omega, **win)
    forcing = TipForcing(1.0 / rate_hz, lambda t, x: (d * np.sin(omega * t) / LEVER) *
                         np.array([-x[1], x[0], 0.0]) / np.hypot(x[0], x[1]))
    plant = Plant(PlantConfig(robot=one_joint_robot(setup.link_inertia),
                              drives=[setup.drive, setup.drive], rigid=rigid,
                              tool=ToolParams(mass=0.0, com_offset=0.0, tip_offset=0.0),
                              contact=forcing, rate_hz=rate_hz))
    out = plant.reset(np.zeros(2), preload_gravity=False)
    forcing.k = 0
    forcing.times.clear()
    forcing.forces.clear()
    forcing.points.clear()
    kmga_n = setup.drive.torque_constant * setup.drive.amp_gain * setup.drive.gear_ratio
    n_per = round(t1 / CONTROL_PERIOD)
    t, th, tq, vel = np.empty(n_per), np.empty(n_per), np.empty(n_per), np.empty(n_per)
    for i in range(n_per):
        tau = setup.law(out.position[1], out.velocity[1])
        out = plant.step_control_period([0.0, tau / kmga_n], CONTROL_PERIOD)
        t[i], th[i], vel[i] = out.time, out.q_true[1], out.v_true[1]
        tq[i] = out.motor_torque[1] * setup.drive.gear_ratio
    _check_forcing(forcing, plant, n_per)
    ft = np.asarray(forcing.times)
    tau_d = np.array([x[0] * f[1] - x[1] * f[0] for x, f in zip(forcing.points, forcing.forces)])  # (x X F)_z = J^T F
    sel, fsel = (t >= t0 - 1e-9) & (t < t1 - 1e-9), (ft >= t0 - 1e-9) & (ft < t1 - 1e-9)
    p_th = harmonics(t[sel], th[sel], omega)
    p_td = harmonics(ft[fsel], tau_d[fsel], omega)
    act = setup.limits.act
    tau_prime = tq[sel] + act.beta_o * vel[sel]
    meas = Measurement(omega, d, complex(p_td[0] / p_th[0]), abs(p_th[0]), distortion(p_th),
                       float(np.max(np.abs(tau_prime)) / act.tau_o))
    return meas, {"t": t, "theta": th, "tau_a": tq, "window": (t0, t1)}


def predict_joint(setup: JointSetup, m: Measurement) -> dict:
    """Eq (3-5) at the measured motion amplitude and the full describing-function prediction
    for the disturbance amplitude (``JointLimits.at_disturbance``)."""
    z_a, l_a = setup.limits.at_motion(m.omega, m.theta_amp)
    pd = setup.limits.at_disturbance(m.omega, m.d)
    return {"Z_at_motion": complex(z_a[0]), "l_at_motion": float(l_a[0]),
            "Z_at_d": complex(pd["Z"][0]), "l_at_d": float(pd["l"][0]), "a_at_d": float(pd["a"][0]),
            "multiple": bool(pd["multiple"][0])}


# --------------------------------------------------------------------------- Cartesian
@dataclass
class CartesianSetup:
    """Six-joint PUMA at q0 under a Cartesian PD impedance law at the tool tip."""

    q0: np.ndarray
    drives: list
    axis: int
    K_x: np.ndarray
    B_x: np.ndarray
    model: pin.Model
    tip: int

    @classmethod
    def default(cls, axis: int = 0, k: float = CART_K, b: float = CART_B, q0=None) -> CartesianSetup:
        robot = puma560(with_motor_inertia=False)
        model, _, tip = with_tool(robot, robot.ee_frame, ToolParams())
        K, B = cartesian_pd_gains(k, b)
        return cls(np.array(PUMA560_QN if q0 is None else q0, float),
                   [lawrence_drive(d) for d in puma560_drives()], axis, K, B, model, tip)

    def arm(self):
        return puma_at(self.q0, self.drives)

    def law_factory(self):
        """tau = J^T (-K_x e - B_x J q'): e = (tip position - x0; log3 of the rotation from R0),
        base_link axes; the Cartesian impedance law (Hogan 1985 form, natural inertia)."""
        model, data, tip = self.model, self.model.createData(), self.tip
        pin.framesForwardKinematics(model, data, self.q0)
        x0 = data.oMf[tip].copy()

        def law(q, v):
            pin.framesForwardKinematics(model, data, q)
            x = data.oMf[tip]
            e = np.concatenate([x.translation - x0.translation, pin.log3(x.rotation @ x0.rotation.T)])
            J = pin.computeFrameJacobian(model, data, q, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            return J.T @ (-self.K_x @ e - self.B_x @ (J @ v))
        return law

    def predict(self, omega: float, d: float) -> dict:
        """Eq (4-7) solved for T_d = J^T e d, then x = J theta; Z along the axis = d / x_axis."""
        arm = self.arm()
        _, Zc = cartesian_law_joint_impedance(arm, self.K_x, self.B_x, omega)
        e = np.zeros(6)
        e[self.axis] = 1.0
        r = joint_response(arm.Zm(omega), Zc, arm.B_o, arm.T_o, omega, arm.J.T @ e * d)
        x = arm.J @ r["theta"]
        return {"Z": complex(d / x[self.axis]), "l": np.diag(r["L"]).copy(), "lam": r["lam"],
                "theta": r["theta"]}


def run_cartesian(setup: CartesianSetup, omega: float, d: float, rigid: bool = True,
                  rate_hz: float = 5000.0, **win) -> tuple[Measurement, dict]:
    """Force d sin(w t) [N] along the axis at the tool tip; x-motion of the tip identified."""
    t0, t1 = window(omega, **win)
    e = np.zeros(3)
    e[setup.axis] = 1.0
    forcing = TipForcing(1.0 / rate_hz, lambda t, x: d * np.sin(omega * t) * e)
    robot = puma560(with_motor_inertia=False)
    robot.model.gravity = pin.Motion.Zero()
    plant = Plant(PlantConfig(robot=robot, drives=setup.drives, rigid=rigid, contact=forcing,
                              rate_hz=rate_hz))
    out = plant.reset(setup.q0, preload_gravity=False)
    forcing.k = 0
    forcing.times.clear()
    forcing.forces.clear()
    forcing.points.clear()
    law = setup.law_factory()
    dr = setup.drives
    kmga_n = np.array([x.torque_constant * x.amp_gain * x.gear_ratio for x in dr])
    n = np.array([x.gear_ratio for x in dr])
    arm = setup.arm()
    n_per = round(t1 / CONTROL_PERIOD)
    t, xs = np.empty(n_per), np.empty(n_per)
    tp, qs = np.empty((n_per, 6)), np.empty((n_per, 6))
    for i in range(n_per):
        tau = law(out.position, out.velocity)
        out = plant.step_control_period(tau / kmga_n, CONTROL_PERIOD)
        t[i] = out.time
        qs[i] = out.q_true
        xs[i] = plant.tool_tip_position()[setup.axis]
        tp[i] = out.motor_torque * n + arm.B_o * out.v_true
    _check_forcing(forcing, plant, n_per)
    ft = np.asarray(forcing.times)
    fd = np.array([f[setup.axis] for f in forcing.forces])
    sel, fsel = (t >= t0 - 1e-9) & (t < t1 - 1e-9), (ft >= t0 - 1e-9) & (ft < t1 - 1e-9)
    p_x = harmonics(t[sel], xs[sel], omega)
    p_f = harmonics(ft[fsel], fd[fsel], omega)
    meas = Measurement(omega, d, complex(p_f[0] / p_x[0]), abs(p_x[0]), distortion(p_x),
                       float(np.max(np.abs(tp[sel]) / arm.T_o)))
    return meas, {"t": t, "x": xs, "window": (t0, t1),
                  "tau_prime_ratio": np.max(np.abs(tp[sel]) / arm.T_o, axis=0),
                  "q_excursion": np.max(np.abs(qs[sel] - setup.q0), axis=0)}

"""The joint-torque inner loop on the full flexible PUMA 560 (Pfeffer, Khatib & Hake 1989, Sec. IV).

Design (pure, numpy/pinocchio in, numbers out):

- ``joint_actuator_params``: Table II-style ``ActuatorParams`` of one PUMA joint from its
  ``sim_plant.transmission.JointDrive`` and the link inertia it sees;
- ``free_mode``: the lightly damped free-link pair of eqs (14)-(16) with motor viscous friction,
  which replaces the paper's identified (omega, zeta) of eq (20) for joints without a measurement;
- ``link_inertias`` / ``workspace_inertia_range``: diagonal of M(q) (other joints locked) and
  1 / (M^-1)_jj (other joints torque-controlled, i.e. free), at a configuration or over the
  joint-limit box;
- ``design_arm``: ``design.design_compensator`` per joint at the nominal inertia (diag M at home),
  ``check_arm_design``: closed-loop poles and margins at the workspace extremes;
- ``PerJointServoLaw``: ``servo_law.TorqueServoLaw`` with one config per joint (friction
  compensation and compensators differ per joint), starting bumpless.

"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from robot_models import (PUMA560_JOINTS, PUMA560_QN, ToolParams, puma560, puma560_drives,
                          sized_torque_sensors, with_tool)
from torque_servo.actuator_model import ActuatorParams
from torque_servo.design import (PAPER_DELAY, DesignResult, DesignSpec, closed_loop_poles, design_compensator,
                                 discrete_plant, feedforward_only, format_loop_report, loop_margins)
from torque_servo.presets import REDESIGN_SPECS, paper_config, redesigned_config
from torque_servo.servo_law import ServoConfig, TorqueServoLaw, validate_vector

N_JOINTS = 6

FRICTION_COMP_FRACTION = 0.85
"""Coulomb compensation per joint as a fraction of that joint's Coulomb level [-] (the rig's
redesign uses 0.02 / 0.0239 = 85 % for joint 3): deliberately under-compensated."""


# --------------------------------------------------------------------------- plant data
def puma_drives() -> list:
    """The six ``JointDrive`` of the PUMA 560 (robot data)."""
    return puma560_drives()


def sensor_gains(drives=None) -> np.ndarray:
    """g_s [V/(N.m)] of each joint's torque sensor, sized to its drive (robot data,
    ``robot_models.sensors``): 0.136 0.079 0.159 0.470 0.497 0.466 for the PUMA."""
    drives = drives if drives is not None else puma_drives()
    return np.array([s.gain for s in sized_torque_sensors(drives)])


def plant_model():
    """Pinocchio model of the arm as the robot data describes it (link side, tool included,
    no rotor inertia): the model the controllers design on."""
    robot = puma560(with_motor_inertia=False)
    return with_tool(robot, robot.ee_frame, ToolParams())[0]


def home_configuration() -> np.ndarray:
    """q_home of the PUMA model [rad] (Corke's qn: arm forward, elbow up, wrist bent 45 deg)."""
    return PUMA560_QN.copy()


def _mass_matrix(model, data, q: np.ndarray) -> np.ndarray:
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T


def link_inertias(model, q) -> tuple[np.ndarray, np.ndarray]:
    """(diag M(q), 1 / diag M(q)^-1) [kg.m^2]: the inertia a joint drives with the others locked,
    and with the others free (torque-controlled at high frequency); the first bounds the second."""
    q = validate_vector(q, model.nv, "q")
    m = _mass_matrix(model, model.createData(), q)
    return np.diag(m).copy(), 1.0 / np.diag(np.linalg.inv(m))


@dataclass(frozen=True)
class InertiaRange:
    """Link inertia seen by each joint: nominal and workspace extremes [kg.m^2]."""

    nominal: np.ndarray
    """diag M at the home configuration (the design point)."""
    low: np.ndarray
    """min over the samples of 1 / (M^-1)_jj (others free)."""
    high: np.ndarray
    """max over the samples of M_jj (others locked)."""
    q_low: np.ndarray
    """Configuration of each joint's ``low`` [rad] (row j for joint j)."""
    q_high: np.ndarray
    """Configuration of each joint's ``high`` [rad]."""


def workspace_inertia_range(model=None, n_samples: int = 400, seed: int = 0,
                            q_nominal=None) -> InertiaRange:
    """Sample ``n_samples`` configurations uniformly in the joint-limit box (plus the corners of
    q2, q3, q5, which set the arm's reach) and return the per-joint inertia range."""
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    model = model if model is not None else plant_model()
    q_nominal = home_configuration() if q_nominal is None else q_nominal
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    rng = np.random.default_rng(seed)
    qs = [np.asarray(q_nominal, dtype=float)] + list(rng.uniform(lo, hi, size=(n_samples, model.nv)))
    for c in range(8):
        q = np.array(q_nominal, dtype=float)
        for bit, j in enumerate((1, 2, 4)):
            q[j] = hi[j] if (c >> bit) & 1 else lo[j]
        qs.append(q)
    for a in (-np.pi / 2, 0.0, np.pi / 2):  # elbow straight / folded, shoulder level
        q = np.array(q_nominal, dtype=float)
        q[1], q[2] = 0.0, a
        qs.append(q)
    data = model.createData()
    diag, free = [], []
    for q in qs:
        m = _mass_matrix(model, data, q)
        diag.append(np.diag(m).copy())
        free.append(1.0 / np.diag(np.linalg.inv(m)))
    diag, free = np.array(diag), np.array(free)
    i_lo, i_hi = np.argmin(free, axis=0), np.argmax(diag, axis=0)
    nominal = link_inertias(model, q_nominal)[0]
    qs = np.array(qs)
    return InertiaRange(nominal, free[i_lo, range(model.nv)], diag[i_hi, range(model.nv)], qs[i_lo], qs[i_hi])


# --------------------------------------------------------------------------- per-joint models
def free_mode(drive, link_inertia: float) -> tuple[float, float]:
    """(omega [rad/s], zeta [-]) of the free-link oscillatory pair of eqs (14)-(16) with the link
    inertia ``link_inertia`` [kg.m^2], motor viscous f_m and link viscous f_l (Coulomb friction off).

    States (delta = theta_m - N theta, w_m, w_l):  I_m w_m' = gamma_m - k_s delta - f_m w_m,
    I w_l' = N k_s delta - f_l w_l, delta' = w_m - N w_l. For joint 3 with I = 0.336 this gives
    257.9 rad/s, zeta 0.076 next to the paper's identified 259.3 (258.0 from eq 22) and 0.1.
    """
    if not (np.isfinite(link_inertia) and link_inertia > 0):
        raise ValueError(f"link_inertia must be finite and > 0, got {link_inertia!r}")
    d = drive
    a = np.array([
        [0.0, 1.0, -d.gear_ratio],
        [-d.shaft_stiffness / d.motor_inertia, -d.motor_viscous / d.motor_inertia, 0.0],
        [d.gear_ratio * d.shaft_stiffness / link_inertia, 0.0, -d.link_viscous / link_inertia],
    ])
    ev = np.linalg.eigvals(a)
    pair = ev[np.argmax(np.abs(ev.imag))]
    if abs(pair.imag) < 1e-9:
        raise ValueError("free_mode: no oscillatory pair (overdamped drive)")
    wn = abs(pair)
    return float(wn), float(-pair.real / wn)


def joint_actuator_params(drive, link_inertia: float, sensor_gain: float) -> ActuatorParams:
    """``ActuatorParams`` of one joint: gains and drive data of ``drive`` (a JointDrive), its sensor's
    gain ``sensor_gain`` [V/(N.m)], link inertia I_3 -> ``link_inertia`` [kg.m^2], f_3 -> link viscous
    f_l; the eq (20) fit (omega_free, zeta_free) from ``free_mode``; eq (21) damping
    zeta_c = f_m / (2 sqrt(k_s I_m))."""
    wn, zeta = free_mode(drive, link_inertia)
    return ActuatorParams(
        g_a=drive.amp_gain, g_s=sensor_gain, k_m=drive.torque_constant, I_m=drive.motor_inertia,
        I_3=float(link_inertia), N=drive.gear_ratio, k_s=drive.shaft_stiffness, f_3=drive.link_viscous,
        zeta_free=zeta, omega_free=wn,
        zeta_constrained=drive.motor_viscous / (2.0 * np.sqrt(drive.shaft_stiffness * drive.motor_inertia)))


# --------------------------------------------------------------------------- design
def _simplified(omega_n: float, aux: float) -> tuple[str, float, float, float | None]:
    return ("simplified", omega_n, aux, None)


def _full(omega_n: float, aux: float, zeta: float = 0.7) -> tuple[str, float, float, float | None]:
    return ("full", omega_n, aux, zeta)


ARM_DESIGN = {
    500.0: (_simplified(300.0, 0.2), _simplified(300.0, 0.2), _simplified(300.0, 0.2),
            _full(400.0, 0.2), _full(400.0, 0.2), _full(150.0, 0.05, 1.0)),
    1000.0: (_simplified(400.0, 0.3), _simplified(400.0, 0.3), _simplified(400.0, 0.3),
             _full(300.0, 0.4), _full(300.0, 0.4), _full(300.0, 0.4)),
}
"""Free-link design choice per rate [Hz] and joint: (model, omega_n [rad/s], aux pole [-], zeta [-]).

Joints 1-3 (link inertia 0.5..3 kg.m^2, of the order of N^2 I_m): the rig's redesign targets on the
second-order eq (20) fit (zeta 0.6 at 500 Hz, 0.75 at 1 kHz). Wrist joints 4-6: the link inertia
(1e-4..3e-3 kg.m^2) is so small that the link-side zero f_l / I (120..1400 rad/s) sits inside the
loop band and eq (20) is no longer a usable model (a design on it is unstable on eq (19)); they are
designed on the full eq (19) model with one closed-loop pole on that zero. Chosen from a grid of
omega_n in {150, 200, 300, 400} and aux in {0.2, 0.4} at zeta 0.7 for the best worst-case margins
over the inertia range (see README).  Joint 6 at 500 Hz was chosen again once each sensor was sized
to its joint (issue 31): with its 0.06 N m hysteresis the old (400, 0.2, 0.7) design (PM 20 deg,
M_s 2.97) limit-cycles, 2.2 % of the periods at +-10 V and U std 5.4 V holding the arm
(``bench/wrist_chatter.py``); the grid widened by aux 0.05 and zeta 1.0 gives the best worst-case
M_s at (150, 0.05, 1.0): M_s 1.65, PM 48 deg, no saturation, U std 1.2 V."""

CONTACT_LOCKED = tuple(j for j, name in enumerate(PUMA560_JOINTS) if name in puma560().contact_locked_joints)
"""Joints (0-based) a tool-tip contact locks (robot data, ``RobotModel.contact_locked_joints``: PUMA joints
4, 5).  Their constrained compensator is C(z) = 0, feed-forward and Coulomb compensation only
(``design.feedforward_only``).  On their 1e-4..3e-3 kg.m^2 link the eq (21) design is stable on the whole
range of link damping the tip's stick friction adds but slow (a closed-loop pole at |z| 0.96,
``bench/wrist_contact_damping.py``); with no torque feedback a locked link holds the commanded torque up to
the motor friction, and the F/T loop closes around it (``bench/contact_wrist.py``; issue 31)."""

CONSTRAINED_SPECS = {500.0: DesignSpec(omega_n=300.0, zeta=0.9, aux_pole=0.2),
                     1000.0: DesignSpec(omega_n=400.0, zeta=0.9, aux_pole=0.3)}
"""Constrained (link locked, eq 21) targets per rate, the rig's; eq (21) has no link inertia."""


def free_spec(rate_hz: float, joint: int, params: ActuatorParams) -> DesignSpec:
    """The free-link ``DesignSpec`` of joint index ``joint`` (0-based) at ``rate_hz`` [Hz]."""
    if rate_hz not in ARM_DESIGN:
        raise ValueError(f"no PUMA design for {rate_hz} Hz (have {sorted(ARM_DESIGN)})")
    if not 0 <= joint < N_JOINTS:
        raise ValueError(f"joint index must be in 0..{N_JOINTS - 1}, got {joint}")
    model, wn, aux, zeta = ARM_DESIGN[rate_hz][joint]
    if model == "simplified":
        return replace(REDESIGN_SPECS[rate_hz][0], omega_n=wn, aux_pole=aux)
    z_zero = float(np.exp(-params.f_3 / params.I_3 / rate_hz))  # eq (19) zero at -f_3 / I_3
    return DesignSpec(omega_n=wn, zeta=zeta, aux_pole=aux, model="full", extra_poles=(z_zero,))


@dataclass(frozen=True)
class JointDesign:
    """The two compensators of one PUMA joint and the parameters they were designed for."""

    joint: int
    """Joint index (0-based)."""
    params: ActuatorParams
    """Design parameters (nominal link inertia)."""
    free: DesignResult
    """Free-link design (eq 20 or eq 19 model)."""
    constrained: DesignResult
    """Locked-link design (eq 21)."""
    friction_comp_nm: float
    """Coulomb compensation of this joint, motor side [N.m]."""


def design_arm(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY, inertia=None, drives=None) -> list[JointDesign]:
    """``design.design_compensator`` per joint for the 6-joint flexible PUMA at ``rate_hz`` [Hz]
    with computation delay ``delay_s`` [s]; ``inertia`` [kg.m^2] per joint defaults to diag M at
    the home configuration."""
    drives = drives if drives is not None else puma_drives()
    if inertia is None:
        inertia = link_inertias(plant_model(), home_configuration())[0]
    inertia = validate_vector(inertia, len(drives), "inertia")
    out = []
    for j, (d, i_j, g_s) in enumerate(zip(drives, inertia, sensor_gains(drives))):
        p = joint_actuator_params(d, float(i_j), float(g_s))
        out.append(JointDesign(
            j, p, design_compensator(p, "free", rate_hz, delay_s, free_spec(rate_hz, j, p)),
            feedforward_only(p, "constrained", rate_hz, delay_s) if j in CONTACT_LOCKED else
            design_compensator(p, "constrained", rate_hz, delay_s, CONSTRAINED_SPECS[rate_hz]),
            FRICTION_COMP_FRACTION * d.coulomb))
    return out


def arm_configs(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY, friction: bool = True,
                designs: list[JointDesign] | None = None) -> tuple[ServoConfig, ...]:
    """One ``ServoConfig`` per joint: the rig redesign's structure (2-DOF feedback path, full
    static feed-forward, integral action, anti-windup at +-10 V) with the joint's own compensators,
    parameters and Coulomb compensation."""
    designs = designs or design_arm(rate_hz, delay_s)
    return tuple(ServoConfig(rate_hz=rate_hz, params=d.params, free=d.free.coeffs, constrained=d.constrained.coeffs,
                             reference_path="feedback", feedforward_gain=1.0, computation_delay_s=delay_s,
                             friction_comp_nm=d.friction_comp_nm if friction else 0.0) for d in designs)


@dataclass(frozen=True)
class RobustnessRow:
    """Loop analysis of one joint's free design on eq (19) at one link inertia."""

    joint: int
    """Joint index (0-based)."""
    rate_hz: float
    """Control rate [Hz]."""
    label: str
    """"low" / "nominal" / "high" inertia, or "constrained" (eq 21)."""
    inertia: float
    """Link inertia of the check [kg.m^2] (nan for the constrained case)."""
    max_pole_radius: float
    """Largest closed-loop |z| [-]; < 1 is stable."""
    gain_margin_db: float
    """Gain margin [dB]."""
    phase_margin_deg: float
    """Phase margin [deg]."""
    peak_sensitivity: float
    """M_s [-]."""


def check_arm_design(designs: list[JointDesign], inertia: InertiaRange, drives=None) -> list[RobustnessRow]:
    """Closed-loop poles and margins of each joint's compensators on the full eq (19) model
    (f_m left out: the less damped case) at the low / nominal / high link inertia, and of the
    constrained compensator on eq (21)."""
    drives = drives if drives is not None else puma_drives()
    rows = []
    for d in designs:
        j, T = d.joint, d.free.period_s
        rate = 1.0 / T
        for label, i_j in (("low", inertia.low[j]), ("nominal", inertia.nominal[j]), ("high", inertia.high[j])):
            p = joint_actuator_params(drives[j], float(i_j), d.params.g_s)
            plant = discrete_plant(p, "free", T, d.free.delay_s, "full")
            m = loop_margins(plant, d.free.coeffs, T)
            rows.append(RobustnessRow(j, rate, label, float(i_j), float(np.max(np.abs(
                closed_loop_poles(plant, d.free.coeffs)))), m.gain_margin_db, m.phase_margin_deg, m.peak_sensitivity))
        m = d.constrained.margins
        rows.append(RobustnessRow(j, rate, "constrained", float("nan"), float(np.max(np.abs(d.constrained.poles))),
                                  m.gain_margin_db, m.phase_margin_deg, m.peak_sensitivity))
    return rows


def design_report(rates=(500.0, 1000.0), delay_s: float = PAPER_DELAY) -> tuple[str, list[RobustnessRow]]:
    """Text: per joint and rate, the design loops (poles, margins) and the workspace check."""
    rng = workspace_inertia_range()
    lines = ["PUMA 560 per-joint torque-loop design (Pfeffer et al. 1989 Sec. IV, design.design_compensator)",
             f"computation delay {1e3 * delay_s:g} ms; link inertia [kg m^2] per joint:",
             "  nominal (diag M at q_home): " + np.array2string(rng.nominal, precision=4),
             "  low  (min 1/(M^-1)_jj over workspace): " + np.array2string(rng.low, precision=4),
             "  high (max M_jj over workspace):        " + np.array2string(rng.high, precision=4), ""]
    rows = []
    for rate in rates:
        designs = design_arm(rate, delay_s, rng.nominal)
        for d in designs:
            p = d.params
            lines.append(f"#### joint {d.joint + 1} at {rate:g} Hz: N={p.N:.4g}, I_m={p.I_m:.3g}, k_s={p.k_s:.4g}, "
                         f"I={p.I_3:.4g}, f_l={p.f_3:.3g}, free mode {p.omega_free:.1f} rad/s zeta {p.zeta_free:.3f}, "
                         f"locked mode {p.omega_constrained:.1f} rad/s, friction comp {d.friction_comp_nm:.4g} N m")
            lines.append(format_loop_report(f"free, design model ({ARM_DESIGN[rate][d.joint][0]})", d.free.plant_z,
                                            d.free.coeffs, d.free.period_s))
            lines.append(format_loop_report("constrained, eq (21)", d.constrained.plant_z, d.constrained.coeffs,
                                            d.constrained.period_s))
        check = check_arm_design(designs, rng)
        rows += check
        lines.append(f"robustness on eq (19) at the inertia extremes, {rate:g} Hz:")
        lines.append("  joint  case         inertia     max|z|   GM[dB]  PM[deg]  Ms")
        for r in check:
            lines.append(f"  {r.joint + 1:<5}  {r.label:<11}  {r.inertia:<10.4g}  {r.max_pole_radius:.4f}  "
                         f"{r.gain_margin_db:6.2f}  {r.phase_margin_deg:6.1f}  {r.peak_sensitivity:.2f}")
        lines.append("")
    return "\n".join(lines), rows


# --------------------------------------------------------------------------- servo law
class PerJointServoLaw(TorqueServoLaw):
    """The arm's ``TorqueServoLaw`` with one ``ServoConfig`` per joint (compensators, actuator
    parameters and friction compensation differ per joint; rate and delay are shared), starting
    bumpless.  Joint j gets exactly what a one-joint law with config j gives (elementwise arithmetic)."""

    def __init__(self, configs, bumpless_start: bool = True) -> None:
        configs = tuple(configs)
        if not configs:
            raise ValueError("PerJointServoLaw: need at least one ServoConfig")
        if len({(c.rate_hz, c.computation_delay_s) for c in configs}) != 1:
            raise ValueError("PerJointServoLaw: all joints must share rate_hz and computation_delay_s")
        self.bumpless_start = bumpless_start
        """Take the first sample after ``reset`` as a steady state: fill every compensator's history
        with it (``DiscreteCompensator.preload``, compensator output 0 since the feed-forward
        carries the static torque). Without it, an arm that starts holding gravity torque (35 N m
        on joint 2) sees a step from the zero history and is kicked by ~0.07 rad."""
        super().__init__(configs, len(configs))

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return self.config.period_s

    def reset(self) -> None:
        """Reset every joint's law (the next call starts bumpless if ``bumpless_start``)."""
        super().reset()
        self._started = False

    def __call__(self, tau_desired, tau_measured, constrained=None, motor_velocity=None) -> np.ndarray:
        """One period: desired / measured link torques [N.m], flags, motor speeds [rad/s] -> U [V]."""
        n = self.n
        tau_d = validate_vector(tau_desired, n, "tau_desired")
        tau_m = validate_vector(tau_measured, n, "tau_measured")
        cons = np.zeros(n, dtype=bool) if constrained is None else np.asarray(constrained)
        if cons.shape != (n,):
            raise ValueError(f"constrained: expected {n} flags, got shape {cons.shape}")
        w = None if motor_velocity is None else validate_vector(motor_velocity, n, "motor_velocity")
        if self.bumpless_start and not self._started:
            self.preload(tau_d, tau_m)
        self._started = True
        return self.step_validated(tau_d, tau_m, cons.astype(bool), w)


def arm_law(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY, friction: bool = True,
            transport_s: float = 0.0) -> PerJointServoLaw:
    """The PUMA servo law at ``rate_hz`` [Hz] (500 or 1000) with the per-joint designs, designed for
    the delay ``delay_s + transport_s`` [s] and applying ``delay_s`` only (``transport_s``: the delay
    the graph adds between sample and actuation)."""
    configs = arm_configs(rate_hz, delay_s + transport_s, friction)
    return PerJointServoLaw(tuple(replace(c, computation_delay_s=delay_s) for c in configs) if transport_s else configs)


# --------------------------------------------------------------------------- lockstep loop on the arm


def build_law(robot: str, preset: str, rate_hz: float, delay_s: float, friction: bool, n_joints: int,
              transport_s: float = 0.0):
    """(law, g_s [V/N m] per joint, gear ratio N per joint) for the node's parameters.

    robot 'puma560': per-joint designs from the robot data (``torque_servo.full_arm``); 'rig': every
    joint gets the joint-3 (Table II) design, ``preset`` 'eq23_printed' (eq 23 as printed) or
    'redesigned'.  The redesigns are for ``delay_s + transport_s`` [s], applying ``delay_s`` only
    (``arm_law``); eq 23 as printed has its own design."""
    if robot == "puma560":
        law = arm_law(rate_hz, delay_s, friction, transport_s)
        params = [c.params for c in law.configs]
    else:
        cfg = (paper_config(delay_s) if preset == "eq23_printed" else
               replace(redesigned_config(rate_hz, delay_s + transport_s), computation_delay_s=delay_s))
        law = TorqueServoLaw(cfg if friction else replace(cfg, friction_comp_nm=0.0), n_joints)
        params = [cfg.params] * n_joints
    return law, np.array([x.g_s for x in params]), np.array([x.N for x in params])

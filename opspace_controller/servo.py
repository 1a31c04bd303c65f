"""The servo level of Khatib's two-level architecture: one call per servo period (pure, no DDS).

``OpspaceServo.step(t, q, qd, coeffs, wrench)`` evaluates x, xd and J from the joint state (Pinocchio),
takes Lambda, Jbar, B~, C~ (and A) from the most recent coefficients and runs the unified law
Khatib 1987 eq. (47) / (69) as named, switchable terms (law.TorqueTerms, ServoConfig.use):

    tau = tau_task + tau_nullspace + tau_coriolis + tau_gravity

returning the joint torque plus everything ``/opspace/state`` reports.  Beyond the law (each tested):
- blends (blend.Blend): Omega / Omega~ and gains of a new task spec, the force reference, the pose goal
  and a new force law (TaskSpec.strategy, preloaded with the old law's output) move from old to new
  over ``blend_time`` (no torque jump); the commanded force also obeys ``force_rate_max``;
- phases (phases.PhaseMachine): approach at ``approach_speed``, the eq. (48) impact transition on first
  contact, force control, hybrid switching (Volpe & Khosla 1993 sec. 6.4), hold;
- singular neighbourhood (singular.SingularServo, sec. VIII): the s(q) servo in the null space;
- hold (gravity compensation with damping) when the coefficients or the wrench are older than
  their limit, when a fault was reported, or in ``mode`` hold;
- limits: workspace box on the goal, wrench norms, joint torque and torque rate.
The caller's joint velocity: strategies.velocity.VelocityEstimator (Volpe & Khosla 1993 eq. (27)).
Every name other modules import from here stays importable from here.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from opspace_controller.blend import Blend, lerp, lerp_pose, lerp_task
from opspace_controller.dynamics import LWA, Coefficients, DynamicsCoefficientsLaw, velocity_term
from opspace_controller.force_law import PIForceLaw
from opspace_controller.law import (TERMS, hold_torque, limit_torque, limit_wrench, motion_command,
                                    nullspace_torque, rate_limit, unified_torque, workspace_clip)
from opspace_controller.phases import (PHASE_BLEND, PHASE_FAULT, PHASE_FORCE, PHASE_FREE_MOTION, PHASE_IMPACT,
                                       PhaseMachine)
from opspace_controller.singular import SingularServo
from opspace_controller.strategies.base import StrategyReference, StrategyState
from opspace_controller.strategies.hybrid import HybridSwitch
from opspace_controller.strategies.velocity import VelocityEstimator
from opspace_controller.task import TaskGains, TaskSelection, rotation_error

__all__ = ["PHASE_BLEND", "PHASE_FAULT", "PHASE_FORCE", "PHASE_FREE_MOTION", "PHASE_IMPACT", "Blend",
           "OpspaceServo", "PhaseMachine", "ServoConfig", "ServoOutput", "SingularServo", "VelocityEstimator"]


def _six(v: np.ndarray) -> np.ndarray:
    """v padded with zeros to 6 (task-frame vectors of the Strategy signature)."""
    if v.size == 6:
        return v
    out = np.zeros(6)
    out[:v.size] = v
    return out


@dataclass
class ServoConfig:
    """Servo-level settings (SI units).  Gains of the task come from the TaskSpec (``TaskGains``)."""

    use: dict = field(default_factory=lambda: dict(task=True, nullspace=True, coriolis=True, gravity=True))
    """Switches of the named torque terms (law.TERMS)."""
    decoupling: str = "full"
    """'full' (eq. 47) or 'motion' (partial: inertial decoupling of the motion part only)."""
    v_max: float = 0.25
    """V_max of eqs. (32)-(33) [m/s] (angular: the same number in rad/s); 0: eq. (31)."""
    k_vq: float = 10.0
    """Null-space damping k_vq of eq. (64) [1/s]."""
    k_pq: float = 0.0
    """Null-space posture stiffness [1/s^2] (toward ``q_posture``)."""
    q_posture: np.ndarray | None = None
    """Posture target [rad] (None: no posture term)."""
    tau_max: np.ndarray | None = None
    """Joint torque limit [N m] per joint (None / 0: none)."""
    tau_rate_max: np.ndarray | None = None
    """Joint torque rate limit [N m/s] per joint (None / 0: none)."""
    f_max: float = 0.0
    """Limit on |commanded task force| [N] (0: none)."""
    m_max: float = 0.0
    """Limit on |commanded task moment| [N m] (0: none)."""
    force_rate_max: float = 0.0
    """Limit on the rate of the commanded force reference [N/s] (0: none)."""
    workspace_lo: np.ndarray = field(default_factory=lambda: np.full(3, -10.0))
    """Workspace box, lower corner [m] (base_link)."""
    workspace_hi: np.ndarray = field(default_factory=lambda: np.full(3, 10.0))
    """Workspace box, upper corner [m] (base_link)."""
    blend_time: float = 0.1
    """Time over which a new reference / task spec / gains are blended in [s]."""
    coefficients_max_age: float = 0.05
    """Older coefficients -> hold [s]."""
    wrench_max_age: float = 0.05
    """Older wrench (when a direction is force-controlled) -> hold [s]."""
    hold_damping: float = 20.0
    """Hold: joint damping diag(A) * this [1/s]."""
    contact_force: float = 2.0
    """First contact: |measured force| along Omega~ above this [N]."""
    impact_time: float = 0.05
    """Duration of the eq. (48) impact transition [s] (0: none, straight to force control)."""
    kv_impact: float = 60.0
    """Velocity damping during the impact transition [1/s]."""
    approach_speed: float = 0.0
    """Free motion in force-controlled directions: approach speed along the commanded force [m/s]."""
    i_limit: float = 50.0
    """Clamp of the force integral [N, N m]."""
    contact_force_max: float = 0.0
    """Contact-force ceiling [N] (0: none): a measured |force| above it trips a controlled retreat --
    every axis motion-controlled, the goal ``retreat_distance`` away from the surface along the force."""
    retreat_distance: float = 0.02
    """How far the retreat backs off [m]."""
    switch_rate: float = 150.0
    """Rate the bidirectional hybrid switch is evaluated at [Hz] (Volpe & Khosla 1993 sec. 6.4: 150 Hz)."""
    singular_posture: float = 1.0
    """Sign (+1 / -1) of s(q) to leave a singularity with (sec. VIII: the posture)."""
    k_s: tuple = (400.0, 40.0)
    """(stiffness [1/s^2], damping [1/s]) of the s(q) servo in the singular neighbourhood."""


@dataclass
class ServoOutput:
    tau: np.ndarray
    """Joint torque command [N m] (link side)."""
    terms: dict
    """Named terms [N m] (task, nullspace, coriolis, gravity; or hold)."""
    phase: int
    x: np.ndarray
    """Control-frame position [m], base_link."""
    R: np.ndarray
    """Control-frame orientation (3x3), base_link."""
    xd: np.ndarray
    """Control-frame twist [m/s, rad/s], base axes (6)."""
    f: np.ndarray
    """Measured wrench the tool exerts on the environment [N, N m], base axes, about the control point."""
    f_err: np.ndarray
    """f_d - f [N, N m], base axes."""
    hold_reason: str
    """'' while controlling, else why the arm holds."""


class OpspaceServo:
    """Unified motion / force servo (Khatib 1987 eqs. (31)-(33), (47)-(48), (63)-(69), sec. VIII)."""

    def __init__(self, dyn: DynamicsCoefficientsLaw, config: ServoConfig | None = None,
                 gains: TaskGains | None = None, selection: TaskSelection | None = None):
        self.dyn, self.cfg = dyn, config or ServoConfig()
        self.model, self.data = dyn.model, dyn.model.createData()
        self.n, self.m = dyn.n, dyn.m
        if self.m not in (2, 3, 6) or tuple(dyn.axes) not in ((0, 1), (0, 1, 2), (0, 1, 2, 3, 4, 5)):
            raise ValueError("the servo supports task axes (x, y), (x, y, z) or all six")
        self.force_law = PIForceLaw(i_limit=self.cfg.i_limit)
        gains = (gains or TaskGains()).check()
        self._sel = (selection or TaskSelection()).check()
        # the four blends (blend.Blend), each from its old to its new value over cfg.blend_time:
        # task ((Omega, Omega~), gains), force reference f_d, goal pose (p, R), force law (set_force_law)
        task = (self._sel.omegas(), gains)
        self._task = Blend(task, task, mix=lerp_task)
        self._force = Blend(np.zeros(6), np.zeros(6))   # new: the target force f_d (base axes)
        self._goal = Blend(mix=lerp_pose)               # new: the (p [m], R) target (None: hold where we start)
        self._law = Blend()                             # old: the law being replaced (None: no change running)
        self.force_law.set_gains(gains.kf_p, gains.kf_i)
        self.force_law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))
        self._last_fa: tuple | None = None              # (state, ref, wrench) of the last force-law call
        self._f_ref = np.zeros(6)                   # rate-limited, blended force reference
        self._ff = (np.zeros(6), np.zeros(6))     # desired twist / acceleration feed-forward (eq. 31)
        self._phases = PhaseMachine()               # free / impact / force / fault, hybrid switch
        self._singular = SingularServo(dyn, lambda q: self.kinematics(q, np.zeros(self.n))[0])
        self._tau_prev: np.ndarray | None = None
        self._t_prev: float | None = None
        self.fault = ""                             # set by the caller (bad input) -> hold
        self.retreat_reason = ""                    # non-empty while retreating from a contact-force ceiling trip
        self.ceiling_trips = 0

    # ------------------------------------------------------------------ commands
    def set_task(self, t: float, selection: TaskSelection, gains: TaskGains, switch_on: float = 0.0,
                 switch_off: float = 0.0) -> None:
        """New Omega / Omega~ and gains, blended in over ``blend_time`` from time t [s].  switch_on /
        switch_off [N]: hybrid switching thresholds (0: contact above ``contact_force``, unidirectional).
        A new task ends a safety retreat (the user has re-commanded the arm)."""
        selection, gains = selection.check(), gains.check()
        self.retreat_reason = ""
        switch = self._phases.new_switch(float(switch_on), float(switch_off), self.cfg.contact_force,
                                         self.cfg.switch_rate)
        a = self._task.alpha(t, self.cfg.blend_time)
        self._task = Blend(self._task.mixed(a), (selection.omegas(), gains), t, lerp_task)
        self._sel, self._phases.switch = selection, switch
        self.force_law.set_gains(gains.kf_p, gains.kf_i)
        self.force_law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))

    def set_force_law(self, t: float, law) -> None:
        """Replace the force law at time t [s] without a torque jump: the new law is preloaded with the
        old one's last output (where it has an integrator) and both outputs are blended over
        ``blend_time`` (strategies.blend: the step added is at most the gap times dt / blend_time)."""
        law.set_gains(self.gains.kf_p, self.gains.kf_i)
        law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))
        if self._last_fa is not None and hasattr(law, "preload"):
            st, ref, w, _ = self._last_fa
            law.preload(w, st, ref)
        law.integrate = self.force_law.integrate
        self._law, self.force_law = Blend(self.force_law, law, t), law

    @property
    def force_controlled(self) -> bool:
        """The task spec in force (or being blended in) force-controls some direction (Omega~ != 0)."""
        return bool(np.any(self._task.new[0][1]))

    def set_force(self, t: float, f_base: np.ndarray) -> None:
        """Desired wrench on the environment [N, N m], base axes, about the control point."""
        f_base = np.asarray(f_base, dtype=float).reshape(6)
        self._force = Blend(self._f_ref.copy(), f_base.copy(), t)

    def set_goal(self, t: float, p: np.ndarray, R: np.ndarray, v=None, a=None) -> None:
        """Goal pose (position [m], rotation matrix), base_link; clipped into the workspace box.  v, a:
        optional desired linear velocity [m/s] and acceleration [m/s^2] (feed-forward of eq. 31)."""
        self._ff = (np.zeros(6) if v is None else np.pad(np.asarray(v, dtype=float), (0, 3)),
                    np.zeros(6) if a is None else np.pad(np.asarray(a, dtype=float), (0, 3)))
        p = workspace_clip(np.asarray(p, dtype=float), self.cfg.workspace_lo, self.cfg.workspace_hi)
        old = self._goal.old if self._goal.new is None else self._goal.at(t, self.cfg.blend_time)
        self._goal = Blend(old, (p, np.asarray(R, dtype=float)), t, lerp_pose)

    @property
    def selection(self) -> TaskSelection:
        return self._sel

    @property
    def gains(self) -> TaskGains:
        return self._task.new[1]

    @property
    def force_reference(self) -> np.ndarray:
        """The force reference in use [N, N m], base axes (blended, rate limited)."""
        return self._f_ref

    @property
    def goal(self):
        return self._goal.new

    @property
    def phase(self) -> int:
        """OpspaceState.PHASE_* of the last step (phases.PhaseMachine)."""
        return self._phases.phase

    @phase.setter
    def phase(self, value: int) -> None:
        self._phases.phase = value

    @property
    def switch(self) -> HybridSwitch | None:
        """The bidirectional hybrid switch of the task in force (set_task), or None."""
        return self._phases.switch

    @switch.setter
    def switch(self, value: HybridSwitch | None) -> None:
        self._phases.switch = value

    # ------------------------------------------------------------------ kinematics
    def kinematics(self, q: np.ndarray, qd: np.ndarray):
        """(p [m], R, J (6 x n, LWA at the control frame), xd (6)) at the current state."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        X = self.data.oMf[self.dyn.frame_id]
        J6 = pin.computeFrameJacobian(self.model, self.data, q, self.dyn.frame_id, LWA)
        return X.translation.copy(), X.rotation.copy(), J6, J6 @ qd

    def sensor_pose(self, q: np.ndarray):
        """(R_ws, p_ws): the ft_sensor frame in base_link."""
        pin.framesForwardKinematics(self.model, self.data, q)
        X = self.data.oMf[self.dyn.sensor_id]
        return X.rotation.copy(), X.translation.copy()

    def hold(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Gravity compensation with damping, from the robot data at q (no coefficients needed)."""
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        A = pin.crba(self.model, self.data, q)
        return hold_torque(g, np.diag(A).copy(), qd, self.cfg.hold_damping)

    def signed_s(self, q: np.ndarray) -> float:
        """Signed singularity measure s(q) (singular.SingularServo.signed_s)."""
        return self._singular.signed_s(q)

    # ------------------------------------------------------------------ the servo step
    def step(self, t: float, q, qd, coeffs: Coefficients | None, coeffs_age: float,
             f_meas: np.ndarray | None = None, wrench_age: float = 0.0) -> ServoOutput:
        """One servo period at time t [s]: q [rad], qd [rad/s] (averaged), the most recent coefficients
        and their age [s], the measured wrench the tool exerts on the environment (base axes, about the
        control point, 6) and its age [s]."""
        cfg, m = self.cfg, self.m
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        dt = 0.0 if self._t_prev is None else max(0.0, t - self._t_prev)
        self._t_prev = t
        p, R, J6, xd6 = self.kinematics(q, qd)
        if self._goal.new is None:
            self._goal = replace(self._goal, new=(p.copy(), R.copy()))    # hold where we start
        f6 = np.zeros(6) if f_meas is None else np.asarray(f_meas, dtype=float).reshape(6)
        fn = float(np.linalg.norm(f6[:3]))
        if cfg.contact_force_max > 0 and fn > cfg.contact_force_max and not self.retreat_reason:
            self._retreat(t, p, R, f6[:3] / fn, fn)
        # blended selection and gains (no jump on a new task spec)
        (Omega6, Omega_t6), gains = self._task.at(t, cfg.blend_time)
        force_dirs = bool(np.trace(Omega_t6[:m, :m]) > 1e-9)
        # references: blended force, rate limited
        f_target = self._force.mixed(self._force.alpha(t, cfg.blend_time))
        self._f_ref = rate_limit(f_target, self._f_ref, cfg.force_rate_max, dt) if dt > 0 else f_target
        f_err6 = self._f_ref - f6
        reason = self.fault
        if not reason and (coeffs is None or coeffs_age > cfg.coefficients_max_age):
            reason = "no coefficients" if coeffs is None else f"coefficients {coeffs_age:.3f} s old"
        if not reason and force_dirs and (f_meas is None or wrench_age > cfg.wrench_max_age):
            reason = "no wrench" if f_meas is None else f"wrench {wrench_age:.3f} s old"
        if reason:
            return self._hold_output(t, dt, q, qd, p, R, xd6, f6, f_err6, reason)
        sl = slice(0, m)
        J = J6[sl]
        xd = xd6[sl]
        Omega, Omega_t = Omega6[sl, sl], Omega_t6[sl, sl]
        # x - x_d: position error and quaternion rotation error (sec. V)
        p_d, R_d = self._goal.at(t, cfg.blend_time)
        e6 = np.concatenate([p - p_d, rotation_error(R, R_d)])
        # F*_m: eq. (31) or (32)-(33)
        Fm = motion_command(e6[sl], xd, gains.kp[sl], gains.kv[sl], self._ff[0][sl], self._ff[1][sl], v_max=cfg.v_max)
        # F*_s: velocity damping in force-controlled directions (eq. 46), approach speed in free motion
        phase = self._phases.update(t, Omega_t6, f6, self.force_law, cfg.contact_force, cfg.impact_time)
        v_app = np.zeros(m)
        if phase == PHASE_FREE_MOTION and cfg.approach_speed > 0:
            fdir = Omega_t @ self._force.new[sl]
            nf = float(np.linalg.norm(fdir[:3]))
            if nf > 0:
                v_app[:3] = cfg.approach_speed * fdir[:3] / nf
        kvf = np.full(m, cfg.kv_impact) if phase == PHASE_IMPACT else gains.kv_f[sl]
        Fs = -kvf * (xd - v_app)
        # F*_a: the force law (task frame through the Strategy signature), eq. (48) during impact
        S = self._sel.S()[sl, sl]
        self.force_law.integrate = phase == PHASE_FORCE
        if phase == PHASE_FORCE or (phase == PHASE_FREE_MOTION and cfg.approach_speed <= 0):
            # force law (eq. 47); in free motion without an approach speed its integral is off
            st = StrategyState(t=t, x=_six(S @ e6[sl]), xd=_six(S @ xd), f=_six(S @ f6[sl]))
            ref = StrategyReference(f=_six(S @ self._f_ref[sl]))
            w, law_phase = self._force_law_step(t, st, ref, dt)
            Fa = S.T @ w[sl]
            if phase == PHASE_FORCE and self.force_law.handles_impact:
                phase = law_phase                            # impact control's own IMPACT / BLEND / FORCE
        else:
            Fa = np.zeros(m)                                  # eq. (48): F_a = Lambda Omega~ F*_s only
            if phase == PHASE_IMPACT:
                self.force_law.reset()
        Fa = limit_wrench(Fa, cfg.f_max, cfg.m_max)
        # joint-space velocity term b~ = B~[qd qd] + C~[qd^2] (eq. 39) with the current qd
        btilde = velocity_term(coeffs.Btilde, coeffs.Ctilde, qd)
        # null-space stabilisation (eqs. 63-65) and, near a singularity, the s(q) servo (sec. VIII)
        q_err = None if cfg.q_posture is None else q - cfg.q_posture
        gamma_ns = nullspace_torque(J, coeffs.Jbar, coeffs.A, qd, cfg.k_vq, cfg.k_pq, q_err)
        if coeffs.singular:
            gamma_ns = gamma_ns + self._singular.torque(q, qd, J, coeffs, e6[sl], cfg.singular_posture, cfg.k_s)
        # eq. (47) / (69) as named terms (law.TorqueTerms)
        terms = unified_torque(J, coeffs.Lambda, Omega, Omega_t, Fm, Fs, Fa, btilde, coeffs.g, gamma_ns,
                               cfg.decoupling)
        # tau = tau_task + tau_nullspace + tau_coriolis + tau_gravity, each switched by cfg.use (use_*
        # parameters; absent: on), summed left to right from 0 as TorqueTerms.total does (the same bits)
        on = cfg.use.get
        tau = 0
        if on("task", True):
            tau = tau + terms.task                # J^T [Lambda (Omega F*_m + Omega~ F*_s) + Omega~ F*_a]
        if on("nullspace", True):
            tau = tau + terms.nullspace           # [I - J^T Jbar^T] Gamma_s (eq. 63), + sec. VIII
        if on("coriolis", True):
            tau = tau + terms.coriolis            # b~ (eq. 39)
        if on("gravity", True):
            tau = tau + terms.gravity             # g
        tau = self._limit(tau, dt)
        return ServoOutput(tau=tau, terms={k: getattr(terms, k) for k in TERMS},
                           phase=phase, x=p, R=R, xd=xd6, f=f6, f_err=f_err6, hold_reason=self.retreat_reason)

    # ------------------------------------------------------------------ pieces
    def _retreat(self, t: float, p: np.ndarray, R: np.ndarray, f_dir: np.ndarray, fn: float) -> None:
        """Contact-force ceiling tripped: every axis motion-controlled (blended over ``blend_time``) toward
        a goal ``retreat_distance`` back from the surface (against the force the tool exerts)."""
        cfg = self.cfg
        self.set_task(t, TaskSelection(), self.gains, 0.0, 0.0)
        self.set_force(t, np.zeros(6))
        self.set_goal(t, p - cfg.retreat_distance * f_dir, R)
        self.ceiling_trips += 1
        self.retreat_reason = (f"contact force {fn:.1f} N above the {cfg.contact_force_max:g} N ceiling: "
                               f"retreated {cfg.retreat_distance:g} m (a new TaskSpec resumes)")

    def _force_law_step(self, t: float, st: StrategyState, ref: StrategyReference, dt: float):
        """(task-frame wrench, phase) of the force law; during a change of law, the blend of old and new."""
        if dt <= 0 and self._last_fa is not None:          # the same instant again: the same output
            return self._last_fa[2], self._last_fa[3]
        dt = max(dt, 1e-9)                                  # first call: no history yet
        out = self.force_law(st, ref, dt)
        w = out.wrench
        a = self._law.alpha(t, self.cfg.blend_time)
        if self._law.old is not None:
            if a < 1.0:                                     # the two laws' outputs, blended
                self._law.old.integrate = self.force_law.integrate
                w = lerp(self._law.old(st, ref, dt).wrench, w, a)
            else:
                self._law = Blend()                         # done: the old law is dropped
        self._last_fa = (st, ref, np.array(w, dtype=float), out.phase)
        return w, out.phase

    def _limit(self, tau: np.ndarray, dt: float) -> np.ndarray:
        cfg, n = self.cfg, self.n
        tmax = np.zeros(n) if cfg.tau_max is None else np.broadcast_to(cfg.tau_max, (n,))
        rmax = np.zeros(n) if cfg.tau_rate_max is None else np.broadcast_to(cfg.tau_rate_max, (n,))
        tau = limit_torque(tau, self._tau_prev if dt > 0 else None, tmax, rmax, dt)
        self._tau_prev = tau.copy()
        return tau

    def _hold_output(self, t, dt, q, qd, p, R, xd6, f6, f_err6, reason) -> ServoOutput:
        tau = self._limit(self.hold(q, qd), dt)
        self.force_law.reset()
        self._phases.hold()
        return ServoOutput(tau=tau, terms={"hold": tau}, phase=PHASE_FAULT, x=p, R=R, xd=xd6, f=f6,
                           f_err=f_err6, hold_reason=reason)

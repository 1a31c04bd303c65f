"""The servo level of Khatib's two-level architecture: one call per servo period (pure, no DDS).

``OpspaceServo.step(t, q, qd, coeffs, wrench)`` evaluates x, xd and J from the current joint state
(Pinocchio kinematics of the robot data), takes Lambda, Jbar, B~, C~ (and A) from the most recent
coefficients, runs the unified law eq. (47) / (69) with named, switchable torque terms, and returns
the joint torque plus everything ``/opspace/state`` reports.

Behaviour beyond the law (each documented, each tested):
- references (force, pose goal, Omega / gains of a new task spec) move from old to new over
  ``blend_time`` (no torque jump);  the commanded force also obeys ``force_rate_max``;
- impact transition, eq. (48): in force-controlled directions the arm approaches at
  ``approach_speed``; on first contact (|f| along Omega~ above ``contact_force``) pure dissipation
  F_a = Lambda Omega~ F*_s (with ``kv_impact``) for ``impact_time``, then the force law (a force law
  with ``handles_impact``, Volpe & Khosla's impact control, runs its own sequence instead);
- hybrid switching (Volpe & Khosla 1993 sec. 6.4): a TaskSpec with switch_on_force > 0 enters force
  control above it and, with switch_off_force > 0, leaves it below that (hysteresis, evaluated at
  ``switch_rate``); without, contact is entered once above ``contact_force`` (unidirectional);
- a new force law (TaskSpec.strategy) takes over bumplessly: preloaded with the old law's output and
  blended with it over ``blend_time`` (``set_force_law``);
- singular neighbourhood (sec. VIII, coefficients with rank < m): Lambda / Jbar act in the
  well-conditioned subspace; the motion along the singular direction is controlled through s(q)
  with null-space joint forces: into the singularity (s -> 0) when the goal lies on that side,
  out of it to the posture sign ``singular_posture`` (s -> +-s0) otherwise;
- hold (gravity compensation with damping) when the coefficients or the wrench are older than
  their limit, when a fault was reported, or in ``mode`` hold;
- limits: workspace box on the goal, wrench norms, joint torque and torque rate.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from opspace_controller.dynamics import LWA, Coefficients, DynamicsCoefficientsLaw, velocity_term
from opspace_controller.force_law import PIForceLaw
from opspace_controller.strategies.hybrid import HybridSwitch
from opspace_controller.law import (hold_torque, limit_torque, limit_wrench, motion_command,
                                    nullspace_torque, rate_limit, unified_torque, workspace_clip)
from opspace_controller.strategies.base import StrategyReference, StrategyState
from opspace_controller.task import TaskGains, TaskSelection, rotation_error

PHASE_FREE_MOTION, PHASE_IMPACT, PHASE_BLEND, PHASE_FORCE, PHASE_FAULT = 0, 1, 2, 3, 255
"""OpspaceState.PHASE_* (PHASE_FAULT: holding, see ``hold_reason``)."""


def _six(v: np.ndarray) -> np.ndarray:
    """v padded with zeros to 6 (task-frame vectors of the Strategy signature)."""
    if v.size == 6:
        return v
    out = np.zeros(6)
    out[:v.size] = v
    return out


class VelocityEstimator:
    """Joint velocity by encoder differencing over n samples (Volpe & Khosla 1993 eq. (27)):
    qd = [q(t) - q(t - nT)] / (nT), with the actual sample times (fewer samples at start)."""

    def __init__(self, n: int = 3):
        if n < 1:
            raise ValueError(f"velocity averaging n must be >= 1, got {n}")
        self.n = int(n)
        self._hist: deque = deque(maxlen=self.n + 1)

    def reset(self) -> None:
        self._hist.clear()

    def __call__(self, t: float, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self._hist and t <= self._hist[-1][0]:
            self._hist.clear()                              # time went back: restart
        self._hist.append((t, q.copy()))
        t0, q0 = self._hist[0]
        return np.zeros_like(q) if t == t0 else (q - q0) / (t - t0)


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
        self._gains = (gains or TaskGains()).check()
        self._gains_old, self._sel_t = self._gains, -np.inf
        self._sel = (selection or TaskSelection()).check()
        self._omegas = self._sel.omegas()
        self._omegas_old = self._omegas
        self.force_law.set_gains(self._gains.kf_p, self._gains.kf_i)
        self.force_law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))
        self._law_old, self._law_t = None, -np.inf     # the law being replaced, and when (set_force_law)
        self._last_fa: tuple | None = None              # (state, ref, wrench) of the last force-law call
        self.switch: HybridSwitch | None = None         # bidirectional hybrid switch (set_task)
        self._f_d = np.zeros(6)                     # target force (base axes)
        self._f_ref = np.zeros(6)                   # rate-limited, blended force reference
        self._goal: tuple | None = None             # (p [m], R) target
        self._goal_old: tuple | None = None
        self._goal_t = -np.inf
        self._ff = (np.zeros(6), np.zeros(6))     # desired twist / acceleration feed-forward (eq. 31)
        self._f_old, self._f_t = np.zeros(6), -np.inf
        self.phase, self._impact_t0 = PHASE_FREE_MOTION, None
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
        on, off = float(switch_on), float(switch_off)
        switch = None
        if on > 0 or off > 0:                               # ValueError unless 0 <= off < on
            switch = HybridSwitch(on if on > 0 else self.cfg.contact_force, off, bidirectional=off > 0,
                                  rate_hz=self.cfg.switch_rate)
            switch.in_force = self.switch.in_force if self.switch is not None else \
                self.phase not in (PHASE_FREE_MOTION, PHASE_FAULT)
        a = self._alpha(t, self._sel_t)
        self._omegas_old = tuple((1 - a) * o + a * n for o, n in zip(self._omegas_old, self._omegas))
        self._gains_old = self._gains_old.blend(self._gains, a)
        self._sel, self._gains, self._sel_t, self.switch = selection, gains, t, switch
        self._omegas = self._sel.omegas()
        self.force_law.set_gains(self._gains.kf_p, self._gains.kf_i)
        self.force_law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))

    def set_force_law(self, t: float, law) -> None:
        """Replace the force law at time t [s] without a torque jump: the new law is preloaded with the
        old one's last output (where it has an integrator) and both outputs are blended over
        ``blend_time`` (strategies.blend: the step added is at most the gap times dt / blend_time)."""
        law.set_gains(self._gains.kf_p, self._gains.kf_i)
        law.set_axes(~np.concatenate([self._sel.sigma_f, self._sel.sigma_tau]))
        if self._last_fa is not None and hasattr(law, "preload"):
            st, ref, w, _ = self._last_fa
            law.preload(w, st, ref)
        law.integrate = self.force_law.integrate
        self._law_old, self._law_t, self.force_law = self.force_law, t, law

    @property
    def force_controlled(self) -> bool:
        """The task spec in force (or being blended in) force-controls some direction (Omega~ != 0)."""
        return bool(np.any(self._omegas[1]))

    def set_force(self, t: float, f_base: np.ndarray) -> None:
        """Desired wrench on the environment [N, N m], base axes, about the control point."""
        f_base = np.asarray(f_base, dtype=float).reshape(6)
        self._f_old, self._f_t, self._f_d = self._f_ref.copy(), t, f_base.copy()

    def set_goal(self, t: float, p: np.ndarray, R: np.ndarray, v=None, a=None) -> None:
        """Goal pose (position [m], rotation matrix), base_link; clipped into the workspace box.  v, a:
        optional desired linear velocity [m/s] and acceleration [m/s^2] (feed-forward of eq. 31)."""
        self._ff = (np.zeros(6) if v is None else np.pad(np.asarray(v, dtype=float), (0, 3)),
                    np.zeros(6) if a is None else np.pad(np.asarray(a, dtype=float), (0, 3)))
        p = workspace_clip(np.asarray(p, dtype=float), self.cfg.workspace_lo, self.cfg.workspace_hi)
        if self._goal is not None:
            self._goal_old = self._goal_now(t)
        self._goal, self._goal_t = (p, np.asarray(R, dtype=float)), t

    @property
    def selection(self) -> TaskSelection:
        return self._sel

    @property
    def gains(self) -> TaskGains:
        return self._gains

    @property
    def force_reference(self) -> np.ndarray:
        """The force reference in use [N, N m], base axes (blended, rate limited)."""
        return self._f_ref

    @property
    def goal(self):
        return self._goal

    def _alpha(self, t: float, t0: float) -> float:
        T = self.cfg.blend_time
        return 1.0 if T <= 0 or t - t0 >= T else max(0.0, (t - t0) / T)

    def _goal_now(self, t: float) -> tuple:
        a = self._alpha(t, self._goal_t)
        if self._goal_old is None or a >= 1.0:
            return self._goal
        p0, R0 = self._goal_old
        p1, R1 = self._goal
        # interpolate the rotation on SO(3): R0 exp(a log(R0^T R1))
        R = R0 @ pin.exp3(a * pin.log3(R0.T @ R1))
        return (1 - a) * p0 + a * p1, R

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
        if self._goal is None:
            self._goal = (p.copy(), R.copy())                # hold where we start
        f6 = np.zeros(6) if f_meas is None else np.asarray(f_meas, dtype=float).reshape(6)
        fn = float(np.linalg.norm(f6[:3]))
        if cfg.contact_force_max > 0 and fn > cfg.contact_force_max and not self.retreat_reason:
            self._retreat(t, p, R, f6[:3] / fn, fn)
        # blended selection and gains (no jump on a new task spec)
        a = self._alpha(t, self._sel_t)
        if a >= 1.0:
            (Omega6, Omega_t6), gains = self._omegas, self._gains
        else:
            Omega6, Omega_t6 = ((1 - a) * o + a * nw for o, nw in zip(self._omegas_old, self._omegas))
            gains = self._gains_old.blend(self._gains, a)
        force_dirs = bool(np.trace(Omega_t6[:m, :m]) > 1e-9)
        # references: blended force, rate limited
        af = self._alpha(t, self._f_t)
        f_target = (1 - af) * self._f_old + af * self._f_d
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
        p_d, R_d = self._goal_now(t)
        e6 = np.concatenate([p - p_d, rotation_error(R, R_d)])
        # F*_m: eq. (31) or (32)-(33)
        Fm = motion_command(e6[sl], xd, gains.kp[sl], gains.kv[sl], self._ff[0][sl], self._ff[1][sl], v_max=cfg.v_max)
        # F*_s: velocity damping in force-controlled directions (eq. 46), approach speed in free motion
        phase = self._update_phase(t, Omega_t6, f6)
        v_app = np.zeros(m)
        if phase == PHASE_FREE_MOTION and cfg.approach_speed > 0:
            fdir = Omega_t @ self._f_d[sl]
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
            gamma_ns = gamma_ns + self._singular_torque(q, qd, J, coeffs, e6[sl])
        # eq. (47) / (69)
        terms = unified_torque(J, coeffs.Lambda, Omega, Omega_t, Fm, Fs, Fa, btilde, coeffs.g, gamma_ns,
                               cfg.decoupling)
        tau = terms.total(cfg.use)
        tau = self._limit(tau, dt)
        return ServoOutput(tau=tau, terms={k: getattr(terms, k) for k in ("task", "nullspace", "coriolis",
                                                                          "gravity")},
                           phase=phase, x=p, R=R, xd=xd6, f=f6, f_err=f_err6, hold_reason=self.retreat_reason)

    # ------------------------------------------------------------------ pieces
    def _retreat(self, t: float, p: np.ndarray, R: np.ndarray, f_dir: np.ndarray, fn: float) -> None:
        """Contact-force ceiling tripped: every axis motion-controlled (blended over ``blend_time``) toward
        a goal ``retreat_distance`` back from the surface (against the force the tool exerts)."""
        cfg = self.cfg
        self.set_task(t, TaskSelection(), self._gains, 0.0, 0.0)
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
        a = self._alpha(t, self._law_t)
        if self._law_old is not None:
            if a < 1.0:
                self._law_old.integrate = self.force_law.integrate
                w = (1 - a) * self._law_old(st, ref, dt).wrench + a * w
            else:
                self._law_old = None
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
        self.phase, self._impact_t0 = PHASE_FAULT, None
        return ServoOutput(tau=tau, terms={"hold": tau}, phase=PHASE_FAULT, x=p, R=R, xd=xd6, f=f6,
                           f_err=f_err6, hold_reason=reason)

    def _update_phase(self, t: float, Omega_t6: np.ndarray, f6: np.ndarray) -> int:
        """Free motion -> (eq. 48 impact transition for impact_time) -> force control, on first contact."""
        cfg = self.cfg
        if self.phase == PHASE_FAULT:
            self.phase = PHASE_FREE_MOTION
        if np.trace(Omega_t6) < 1e-9:
            self.phase = PHASE_FREE_MOTION
            return self.phase
        f_dir = float(np.linalg.norm((Omega_t6 @ f6)[:3]))
        impact_time = 0.0 if self.force_law.handles_impact else cfg.impact_time
        if self.switch is not None:                         # Volpe & Khosla sec. 6.4 hysteresis
            was = self.switch.in_force
            now = self.switch.update(t, f_dir)
            if was and not now and self.force_law.handles_impact:
                self.switch.in_force = now = True           # impact control is unidirectional (sec. 6.5)
            if was and not now:                             # below switch_off: back to free motion
                self.phase, self._impact_t0 = PHASE_FREE_MOTION, None
                self.force_law.reset()
                return self.phase
            entering = now and self.phase == PHASE_FREE_MOTION
        else:
            entering = self.phase == PHASE_FREE_MOTION and f_dir > cfg.contact_force
        if entering:
            self.phase, self._impact_t0 = (PHASE_IMPACT, t) if impact_time > 0 else (PHASE_FORCE, None)
            if self.phase == PHASE_FORCE:
                self.force_law.reset()
        if self.phase == PHASE_IMPACT and t - self._impact_t0 >= impact_time:
            self.phase = PHASE_FORCE
            self.force_law.reset()
        return self.phase

    def signed_s(self, q: np.ndarray) -> float:
        """Signed singularity measure: sigma_min(J) times sign det(J J^T-consistent square part)."""
        J = self.dyn.jacobian(q)
        sig = np.linalg.svd(J, compute_uv=False)
        sign = np.sign(np.linalg.det(J)) if J.shape[0] == J.shape[1] else 1.0
        return float(sig[-1] * (sign if sign != 0 else 1.0))

    def _singular_torque(self, q, qd, J, coeffs: Coefficients, e: np.ndarray) -> np.ndarray:
        """Sec. VIII: control the motion along the singular direction through s(q) with joint forces
        of the null space of the well-conditioned task: s -> 0 when the goal lies in the direction the
        singularity moves the end-effector, s -> posture * s0 (leaving D_s) otherwise."""
        cfg, dyn = self.cfg, self.dyn
        u = coeffs.U_singular[:, 0]
        s = self.signed_s(q)
        # gradient of s(q) by central differences of the Pinocchio Jacobian
        h, n = 1e-6, self.n
        grad = np.array([(self.signed_s(q + h * np.eye(n)[i]) - self.signed_s(q - h * np.eye(n)[i])) / (2 * h)
                         for i in range(n)])
        gn2 = float(grad @ grad)
        if gn2 < 1e-12:
            return np.zeros(n)
        # which way along u does leaving the singularity with the chosen posture move the tool?
        post = 1.0 if cfg.singular_posture >= 0 else -1.0
        step = 0.05 * post * grad / np.sqrt(gn2)
        x0 = self.kinematics(q, np.zeros(n))[0]
        x1 = self.kinematics(q + step, np.zeros(n))[0]
        d_out = float(u @ (x1 - x0)[:len(u)] if len(u) <= 3 else u[:3] @ (x1 - x0))
        e_u = -float(u @ e)                                   # u . (x_d - x)
        s_target = 1.5 * post * dyn.s0 if e_u * d_out > 0 and abs(e_u) > 1e-4 else 0.0
        kp, kv = cfg.k_s
        # s-ddot* = kp (s_t - s) - kv s-dot
        sdd = kp * (s_target - s) - kv * float(grad @ qd)
        # Gamma_0 = grad s * beta: qdd = N A^-1 Gamma_0 with N = I - Jbar J, so s-ddot = beta grad^T N A^-1 grad
        # (grad^T (A^-1 - Jbar J A^-1) grad >= 0: the A^-1-weighted part of grad s outside the task)
        Ainv_g = np.linalg.solve(coeffs.A, grad)
        den = float(grad @ Ainv_g - grad @ (coeffs.Jbar @ (J @ Ainv_g)))
        if den < 1e-9:
            return np.zeros(n)
        gamma0 = grad * (sdd / den)
        return gamma0 - J.T @ (coeffs.Jbar.T @ gamma0)

"""Semi-implicit (symplectic) Euler step of the flexible-joint arm.

State: link angles q, link speeds v (Pinocchio), motor angles theta_m and
motor speeds w_m (one rotor per joint, Pfeffer et al. 1989 eq (14)).

Why this integrator.  The shaft springs put the joint-3 mode at 257 rad/s
(eq 19) and the wrist and contact modes up to ~1.5e3 rad/s (1e6 N/m on a
~0.5 kg effective mass).  At the default 5 kHz step, omega dt <= 0.3:

- semi-implicit Euler (velocities from forces at the old positions, then
  positions from the new velocities) is stable for omega dt < 2 and, being
  symplectic for the spring part, has no secular energy drift -- the energy
  error stays bounded at O(omega dt) instead of growing, which explicit
  Euler (energy grows) or RK4 (slow numerical damping) do not give;
- it costs one articulated-body (ABA, ``pin.aba``) call per step, O(n),
  which the 5x-real-time budget (<= 40 us per step) needs;
- contact damping and the friction slope are capped at 0.5 m_min/dt
  (m_min: smallest effective mass at the tool tip, from Pinocchio's M^-1),
  so the explicit damping stays inside c dt/m < 2 at 1e6 N/m;
- Coulomb friction and stiction are stepped implicitly
  (:func:`transmission.coulomb_implicit`), so sticking is exact and
  chatter-free at any step size;
- the tool tip is tested against the surfaces at every step only while it can
  reach one within the control period (``REACH_MARGIN`` plus twice its travel at
  the period's starting speed): farther away no step could touch, so skipping the
  per-step kinematics changes no result.

The rigid variant (motor locked to the link through N) adds the rotor
inertia as Pinocchio ``armature`` (J_m N^2) and uses the same scheme.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from sim_plant.actuator_limit import delivered_torque
from sim_plant.contact import ContactEnvironment, ContactState
from sim_plant.transmission import (DriveArrays, coulomb_implicit, cogging,
                                    friction_level, motor_torque)

REACH_MARGIN = 5e-3
"""Clearance [m] beyond the tip's travel at its starting speed over one control period within which
the tip is tested for contact at every internal step.  Covering it needs a tip acceleration of
2 * 5 mm / (2 ms)^2 = 2500 m/s^2 beyond that speed: far above what the drives can give the arm
(its contact transients happen while the tip is tested)."""


class ArmCore:
    """Integrates the arm; holds only state and the step.  Not thread-safe."""

    def __init__(self, model: pin.Model, drives: DriveArrays, rigid: bool, dt: float,
                 contact: ContactEnvironment | None = None, tip_frame: int | None = None,
                 link_locked: bool = False, limits: tuple[np.ndarray, np.ndarray] | None = None):
        if dt <= 0:
            raise ValueError("integration step dt must be > 0")
        self.model = model.copy()
        self.d = drives
        self.rigid = rigid
        self.dt = dt
        self.link_locked = link_locked
        self.contact = contact if contact is not None and contact.surfaces else None
        self.tip = tip_frame
        nv = model.nv
        if rigid:
            self.model.armature = drives.im * drives.n ** 2
        else:
            self.model.armature = np.zeros(nv)
        self.data = self.model.createData()
        # diagonal inertia for the implicit friction of the rigid variant
        q_ref = pin.neutral(self.model)
        m_ref = pin.crba(self.model, self.data, q_ref)
        self.m_diag = np.diag(m_ref).copy()
        self.q = np.zeros(nv)
        self.v = np.zeros(nv)
        self.thm = np.zeros(nv)
        self.wm = np.zeros(nv)
        self.tau_del = np.zeros(nv)
        self.gamma = np.zeros(nv)
        self.contact_state = ContactState()
        self._cap = None
        self.steps = 0
        self.limits = None if limits is None else (np.asarray(limits[0], float), np.asarray(limits[1], float))
        """Joint stops (lower, upper) [rad]: the link stops there inelastically (None: no stops)."""
        self.limit_hits = np.zeros(nv, dtype=np.int64)
        """Internal steps each joint spent against a stop [-]."""

    # ------------------------------------------------------------------ state
    def set_state(self, q, v, thm, wm) -> None:
        self.q, self.v = np.array(q, float), np.array(v, float)
        self.thm, self.wm = np.array(thm, float), np.array(wm, float)
        self.gamma = self.spring_torque() if not self.rigid else np.zeros_like(self.q)
        self.contact_state = ContactState()

    def spring_torque(self) -> np.ndarray:
        """Joint torque gamma = N k_s (theta_m - N q) [N m], eq (16)."""
        d = self.d
        return d.n * d.ks * (self.thm - d.n * self.q)

    def _contact_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """J^T F of the tool-tip contact at (q, v), or None if no contact."""
        m, data = self.model, self.data
        pin.forwardKinematics(m, data, q)
        x = pin.updateFramePlacement(m, data, self.tip).translation
        if not any(s.penetration(x)[0] > 0.0 for s in self.contact.surfaces):
            self.contact_state = ContactState()
            return None
        jac = np.asarray(pin.computeFrameJacobian(m, data, q, self.tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                         ).reshape(6, -1)[:3]          # (Pinocchio returns a 1-D array when nv = 1)
        if self._cap is None:      # once per control period: M changes slowly
            minv = pin.computeMinverse(m, data, q)
            minv = np.triu(minv) + np.triu(minv, 1).T
            # trace(J M^-1 J^T) >= largest eigenvalue = 1 / m_min (conservative)
            self._cap = 0.5 / (float(np.trace(jac @ minv @ jac.T)) * self.dt)
        st = self.contact.force(x, jac @ v, damping_cap=self._cap)
        self.contact_state = st
        return jac.T @ st.force

    def _may_touch(self, q: np.ndarray, v: np.ndarray, n_steps: int) -> bool:
        """Can the tool tip reach a surface within n_steps?  Its clearance against its travel at the
        current speed, doubled, plus ``REACH_MARGIN``."""
        m, data = self.model, self.data
        pin.forwardKinematics(m, data, q, v)
        x = pin.updateFramePlacement(m, data, self.tip).translation
        speed = np.linalg.norm(pin.getFrameVelocity(m, data, self.tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear)
        reach = REACH_MARGIN + 2.0 * speed * n_steps * self.dt
        # a surface without a clearance (only a penetration) is always within reach
        return min(s.clearance(x) if hasattr(s, "clearance") else 0.0 for s in self.contact.surfaces) <= reach

    # ------------------------------------------------------------------- step
    def step(self, u_volts: np.ndarray, n_steps: int) -> None:
        """Advance n_steps internal steps with amplifier inputs held (ZOH)."""
        d, dt, m, data = self.d, self.dt, self.model, self.data
        tau_cmd = motor_torque(u_volts, d.kmga, d.u_max)
        q, v, thm, wm = self.q, self.v, self.thm, self.wm
        has_cog = bool(np.any(d.cog_a))
        self._cap = None
        touch = self.contact is not None and self._may_touch(q, v, n_steps)
        if self.contact is not None and not touch:
            self.contact_state = ContactState()        # what every step's test would have found
        for _ in range(n_steps):
            tau_c = self._contact_torque(q, v) if touch else None
            tau_del = delivered_torque(tau_cmd, wm if not self.rigid else d.n * v,
                                       d.tau_o, d.beta_o)
            if self.rigid:
                wm = d.n * v
                cog = cogging(d.n * q, d.cog_a, d.cog_n) if has_cog else 0.0
                drive = d.n * (tau_del - d.fm * wm - cog)
                tau_l = drive - d.fl * v
                if tau_c is not None:
                    tau_l = tau_l + tau_c
                a = pin.aba(m, data, q, v, tau_l)
                v_free = v + dt * a
                level = d.n * friction_level(np.abs(wm), d.fc, d.fs, d.vs)
                v_new, fric = coulomb_implicit(v, v_free, self.m_diag, dt, level)
                self.gamma = drive - fric - m.armature * (v_new - v) / dt
                v = v_new
                q = q + dt * v
                if self.limits is not None:
                    q, v = self._stop(q, v)
                wm = d.n * v
                thm = d.n * q
            else:
                tau_s = d.ks * (thm - d.n * q)
                tau_l = d.n * tau_s - d.fl * v
                if tau_c is not None:
                    tau_l = tau_l + tau_c
                if not self.link_locked:
                    a = pin.aba(m, data, q, v, tau_l)
                    v = v + dt * a
                    q = q + dt * v
                    if self.limits is not None:
                        q, v = self._stop(q, v)
                rhs = tau_del - tau_s - d.fm * wm
                if has_cog:
                    rhs = rhs - cogging(thm, d.cog_a, d.cog_n)
                w_free = wm + dt * rhs / d.im
                level = friction_level(np.abs(wm), d.fc, d.fs, d.vs)
                wm, _ = coulomb_implicit(wm, w_free, d.im, dt, level)
                thm = thm + dt * wm
        self.q, self.v, self.thm, self.wm = q, v, thm, wm
        self.tau_del = tau_del if n_steps else self.tau_del
        if not self.rigid:
            self.gamma = self.spring_torque()
        self.steps += n_steps

    def _stop(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inelastic joint stops: a link beyond its range is put back on the stop, and its speed
        into the stop is removed (the motor side of a flexible joint keeps turning: the shaft winds up)."""
        lo, hi = self.limits
        below, above = q < lo, q > hi
        if not (below.any() or above.any()):
            return q, v
        self.limit_hits += below | above
        q = np.clip(q, lo, hi)
        v = np.where(below, np.maximum(v, 0.0), np.where(above, np.minimum(v, 0.0), v))
        return q, v

    # ----------------------------------------------------------------- energy
    def energy(self) -> float:
        """Total mechanical energy [J]: link kinetic + potential (Pinocchio),
        rotor kinetic 1/2 I_m w_m^2 and shaft spring 1/2 k_s (theta_m - N q)^2
        (flexible); rigid: kinetic includes the armature."""
        m, data = self.model, self.data
        e = pin.computeKineticEnergy(m, data, self.q, self.v)
        e += pin.computePotentialEnergy(m, data, self.q)
        if not self.rigid:
            d = self.d
            e += 0.5 * float(np.sum(d.im * self.wm ** 2))
            e += 0.5 * float(np.sum(d.ks * (self.thm - d.n * self.q) ** 2))
        return float(e)

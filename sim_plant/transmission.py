"""Actuator-transmission model of one joint, Pfeffer, Khatib & Hake 1989.

Per joint (motor angle theta_m, link angle theta, motor-side shaft stiffness
k_s):

    I_m theta_m'' + f_c(theta_m, theta_m') + f_m theta_m' + k_s (theta_m - N theta) = gamma_m   (14)
    link:  ... + f_l theta' = N k_s (theta_m - N theta) = gamma                                 (15), (16)
    gamma_m = k_m g_a U                                                                         (17)

Eq (15) is the single-link case (I_3 theta_3''); in the arm the link side is
the full rigid-body dynamics M(q) q'' + b + g = gamma - f_l q' + J^T F.  The
text prints (16) as gamma_3 = -N k_s (N theta_3 - theta_m); it is the same
quantity as the spring term of (15).

Sign convention: N > 0 here; the motor coordinate is defined to turn with the
link (Corke's negative gear ratios of joints 1 and 3 only flip the motor
encoder's sign, which does not change any dynamics).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass
class JointDrive:
    """Motor, amplifier, shaft and gear of one joint (SI, motor side unless noted)."""

    motor_inertia: float
    """I_m [kg m^2], rotor inertia (Pfeffer Table II for joint 3)."""
    gear_ratio: float
    """N [-] > 0, motor angle / link angle (Table II: 53.37063 for joint 3)."""
    shaft_stiffness: float
    """k_s [N m/rad], torsional stiffness referred to the motor shaft
    (Table II: 5.57); the link sees N^2 k_s."""
    link_viscous: float
    """f_l [N m s/rad], link-side viscous friction (Table II f_3 = 14.7)."""
    motor_viscous: float
    """f_m [N m s/rad], motor-side viscous friction of eq (14)."""
    coulomb: float
    """Coulomb (kinetic) friction level of f_c [N m], motor side."""
    stiction: float
    """Breakaway (static) friction level of f_c [N m], motor side, >= coulomb."""
    stribeck_velocity: float = 5.0
    """Motor speed [rad/s] over which friction falls from stiction to Coulomb."""
    cogging_amplitude: float = 0.0
    """Gear cogging ripple amplitude [N m], motor side; 0 disables it."""
    cogging_cycles: float = 0.0
    """Ripple cycles per motor revolution [-]: ripple = A sin(n theta_m), so
    its frequency n theta_m'/(2 pi) [Hz] scales with speed."""
    torque_constant: float = 0.2793
    """k_m [N m/A], motor torque constant (Table II)."""
    amp_gain: float = 0.5
    """g_a [A/V], current-feedback amplifier gain (Table II)."""
    amp_limit: float = 10.0
    """|U| saturation of the amplifier input [V]."""
    stall_torque: float = 1.69
    """tau_o [N m], motor stall torque (Lawrence eq 2-2)."""
    back_emf: float = 0.0118
    """beta_o [N m s/rad], back-EMF constant (Lawrence eq 2-2): tau_o/beta_o
    is the no-load motor speed."""
    encoder_counts: int = 4000
    """Encoder counts per motor revolution (quadrature)."""

    def __post_init__(self):
        if self.motor_inertia <= 0 or self.gear_ratio <= 0 or self.shaft_stiffness <= 0:
            raise ValueError("motor_inertia, gear_ratio and shaft_stiffness must be > 0")
        if self.stiction < self.coulomb or self.coulomb < 0:
            raise ValueError("need 0 <= coulomb <= stiction")
        if self.stall_torque <= 0 or self.back_emf < 0 or self.encoder_counts < 1:
            raise ValueError("stall_torque > 0, back_emf >= 0, encoder_counts >= 1")

    def frictionless(self) -> "JointDrive":
        """Copy with all friction and damping off (eq (19) analysis, energy
        checks); also back_emf = 0, since beyond the no-load speed the
        Lawrence limit brakes the motor."""
        return replace(self, link_viscous=0.0, motor_viscous=0.0, coulomb=0.0,
                       stiction=0.0, cogging_amplitude=0.0, back_emf=0.0)

    def link_stiffness(self) -> float:
        """N^2 k_s [N m/rad], the stiffness the link sees with the motor locked."""
        return self.gear_ratio ** 2 * self.shaft_stiffness


def _viscous_for_damping(zeta: float, k_s: float, i_m: float) -> float:
    """f_m [N m s/rad] giving damping ratio zeta to the link-locked mode, eq (21)."""
    return 2.0 * zeta * np.sqrt(k_s * i_m)


def pfeffer_joint3(**overrides) -> JointDrive:
    """Joint 3 of the PUMA with Pfeffer et al. 1989 Table II values.

    Not in Table II, derived here:
    - f_m = 8.0e-3 N m s/rad: gives the link-locked mode omega_c = 139.1 rad/s
      the damping 0.1 implied by the constrained discrete plant of eq (22)
      (poles of z^2 - 1.8711 z + 0.94588 at T = 2 ms: |z| -> 13.9 rad/s decay,
      omega_n 139.3 rad/s, zeta 0.10).
    - stiction 1.5 N m / N: Fig. 9(a), the open loop shows no response to
      torque commands below 1.5 N m; Coulomb taken 15 % lower.
    - tau_o = 90 N m / N: "maximum motor torque, 90 N m [1]" (section II).
    """
    n, ks, im = 53.37063, 5.57, 2.88e-4
    base = JointDrive(
        motor_inertia=im, gear_ratio=n, shaft_stiffness=ks, link_viscous=14.7,
        motor_viscous=8.0e-3, coulomb=0.85 * 1.5 / n, stiction=1.5 / n,
        stribeck_velocity=5.0, torque_constant=0.2793, amp_gain=0.5,
        amp_limit=10.0, stall_torque=90.0 / n, back_emf=90.0 / n / 143.0,
        encoder_counts=4000)
    return replace(base, **overrides)


def puma560_drives() -> list[JointDrive]:
    """Default drives of the six PUMA 560 joints.

    Joint 3 is Table II (:func:`pfeffer_joint3`).  The others are plausible
    values, documented here:
    - I_m, N: Corke & Armstrong-Helouvry 1994 (|G|, J_m).
    - k_s: link-side stiffness N^2 k_s of 2.0e4 / 3.0e4 N m/rad (joints 1, 2;
      joint 3 has 1.59e4) and 600 / 500 / 300 N m/rad (wrist), which puts the
      motor-locked link modes at tens of Hz for the big joints (joint 3's
      free mode is 40.9 Hz) and ~100-200 Hz for the light wrist with tool.
    - f_m: damping 0.1 of the link-locked mode (as joint 3, eq (22)).
    - friction: Coulomb = mean |Tc| of Corke's table, stiction 1.2 x Coulomb.
    - link viscous f_l: 15, 20 N m s/rad (joints 1, 2, same order as f_3),
      0.3, 0.3, 0.2 N m s/rad (wrist).
    - amplifier / motor: joints 1-3 share Table II's motor (k_m 0.2793 N m/A);
      wrist k_m = 0.07 N m/A, tau_o = 0.4 N m, no-load speed 300 rad/s.
    """
    gear = [62.6111, 107.815, 53.7063, 76.0364, 71.923, 76.686]
    jm = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6]
    k_link = [2.0e4, 3.0e4, None, 600.0, 500.0, 300.0]
    tc = [0.415, 0.0985, None, 0.01405, 0.01188, 0.00723]
    f_link = [15.0, 20.0, None, 0.3, 0.3, 0.2]
    drives = []
    for i in range(6):
        if i == 2:
            drives.append(pfeffer_joint3())
            continue
        ks = k_link[i] / gear[i] ** 2
        wrist = i >= 3
        tau_o = 0.4 if wrist else 90.0 / 53.37063
        drives.append(JointDrive(
            motor_inertia=jm[i], gear_ratio=gear[i], shaft_stiffness=ks,
            link_viscous=f_link[i], motor_viscous=_viscous_for_damping(0.1, ks, jm[i]),
            coulomb=tc[i], stiction=1.2 * tc[i], stribeck_velocity=5.0,
            torque_constant=0.07 if wrist else 0.2793, amp_gain=0.5,
            amp_limit=10.0, stall_torque=tau_o,
            back_emf=tau_o / (300.0 if wrist else 143.0), encoder_counts=4000))
    return drives


@dataclass
class DriveArrays:
    """The JointDrive list as numpy arrays (one entry per joint), for speed."""

    im: np.ndarray
    n: np.ndarray
    ks: np.ndarray
    fl: np.ndarray
    fm: np.ndarray
    fc: np.ndarray
    fs: np.ndarray
    vs: np.ndarray
    cog_a: np.ndarray
    cog_n: np.ndarray
    kmga: np.ndarray
    u_max: np.ndarray
    tau_o: np.ndarray
    beta_o: np.ndarray
    counts: np.ndarray

    @classmethod
    def from_drives(cls, drives: list[JointDrive]) -> "DriveArrays":
        a = lambda f: np.array([f(d) for d in drives], dtype=float)
        return cls(
            im=a(lambda d: d.motor_inertia), n=a(lambda d: d.gear_ratio),
            ks=a(lambda d: d.shaft_stiffness), fl=a(lambda d: d.link_viscous),
            fm=a(lambda d: d.motor_viscous), fc=a(lambda d: d.coulomb),
            fs=a(lambda d: d.stiction), vs=a(lambda d: d.stribeck_velocity),
            cog_a=a(lambda d: d.cogging_amplitude), cog_n=a(lambda d: d.cogging_cycles),
            kmga=a(lambda d: d.torque_constant * d.amp_gain),
            u_max=a(lambda d: d.amp_limit), tau_o=a(lambda d: d.stall_torque),
            beta_o=a(lambda d: d.back_emf), counts=a(lambda d: d.encoder_counts))


def motor_torque(u_volts: np.ndarray, kmga: np.ndarray, u_max: np.ndarray) -> np.ndarray:
    """Commanded motor torque gamma_m = k_m g_a U [N m], eq (17), U saturated at +-u_max."""
    return kmga * np.clip(u_volts, -u_max, u_max)


def friction_level(speed: np.ndarray, fc: np.ndarray, fs: np.ndarray,
                   vs: np.ndarray) -> np.ndarray:
    """Magnitude of f_c at motor speed [N m]: stiction at rest decaying to
    Coulomb (Stribeck curve, exp(-(w/v_s)^2))."""
    return fc + (fs - fc) * np.exp(-(speed / vs) ** 2)


def cogging(theta_m: np.ndarray, amp: np.ndarray, cycles: np.ndarray) -> np.ndarray:
    """Gear cogging ripple A sin(n theta_m) [N m]; position-dependent, so its
    frequency in time is proportional to speed (Pfeffer et al. 1989 sec. I)."""
    return amp * np.sin(cycles * theta_m)


def coulomb_implicit(w: np.ndarray, w_free: np.ndarray, inertia: np.ndarray,
                     dt: float, level: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One implicit step of set-valued Coulomb/stiction friction.

    w_free is the speed after the step without f_c.  If friction up to
    ``level`` can stop the rotor within the step it does (stick: speed 0,
    friction = the torque that stops it); otherwise it opposes w_free with
    ``level``.  Unconditionally stable; no chatter at zero speed.
    Returns (new speed [rad/s], friction torque [N m]).
    """
    stop = inertia * w_free / dt
    stick = np.abs(stop) <= level
    fric = np.where(stick, stop, np.copysign(level, w_free))
    return w_free - dt * fric / inertia, fric

"""Actuator-transmission-load model of the PUMA joint 3 (Pfeffer, Khatib & Hake 1989, Sec. III).

Provides the Table II parameters and the continuous transfer functions of eqs (19)-(21),
from amplifier voltage U [V] to torque sensor voltage V_s [V] (eqs 17, 18) or from motor
torque gamma_m [N.m] to link torque gamma_3 [N.m].

Polynomials are numpy arrays in descending powers of s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ActuatorParams:
    """Table II of Pfeffer et al. 1989 plus the identified second-order fit of eq (20)."""

    g_a: float = 0.5
    """Amplifier gain [A/V], Table II."""
    g_s: float = 0.159
    """Joint torque sensor gain [V/(N.m)], Table II (measured, 36 % of eq 13)."""
    k_m: float = 0.2793
    """Motor torque constant [N.m/A], Table II."""
    I_m: float = 2.88e-4
    """Motor (rotor) inertia [kg.m^2], Table II."""
    I_3: float = 0.336
    """Inertia of link 3 including payload [kg.m^2], Table II."""
    N: float = 53.37063
    """Gear ratio [-], Table II (Corke's toolbox lists 53.7063; we keep the paper's value)."""
    k_s: float = 5.57
    """Shaft torsional stiffness, motor side [N.m/rad], Table II. Eq (14): I_m th_m'' = g_m - k_s(th_m - N th_3)."""
    f_3: float = 14.7
    """Joint 3 linear (viscous) friction [N.m.s/rad], Table II."""
    zeta_free: float = 0.1
    """Damping ratio of the simplified free-link model eq (20) [-], identified in the paper."""
    omega_free: float = 258.0
    """Natural frequency of eq (20) [rad/s]. The paper quotes 259.3, but its eq (22) denominator
    inverts (ZOH, T = 2 ms) to 257.97 rad/s, zeta = 0.1000; we use 258.0 so that eq (22) is reproduced."""
    zeta_constrained: float = 0.1
    """Damping ratio of the locked-link model eq (21) [-]; eq (22) denominator inverts to 0.1000."""

    def __post_init__(self) -> None:
        for name in ("g_a", "g_s", "k_m", "I_m", "I_3", "N", "k_s", "omega_free"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"ActuatorParams.{name} must be finite and > 0, got {value!r}")
        for name in ("f_3", "zeta_free", "zeta_constrained"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"ActuatorParams.{name} must be finite and >= 0, got {value!r}")

    @property
    def omega_constrained(self) -> float:
        """Locked-link resonance omega_c = sqrt(k_s / I_m) [rad/s]; 139.07 (paper: 139.1), eq (21)."""
        return float(np.sqrt(self.k_s / self.I_m))

    @property
    def volts_per_motor_torque(self) -> float:
        """Amplifier volts per motor newton-metre, 1 / (k_m g_a) [V/(N.m)], eq (17)."""
        return 1.0 / (self.k_m * self.g_a)

    @property
    def loop_gain_factor(self) -> float:
        """Gain from U [V] to V_s [V] of eqs (20)/(21): g_a k_m g_s N k_s / I_m [1/s^2]."""
        return self.g_a * self.k_m * self.g_s * self.N * self.k_s / self.I_m

    @property
    def static_volts_to_torque(self) -> float:
        """Static gain U [V] -> gamma_3 [N.m] of the physical plant, N k_m g_a [N.m/V] (eq 19 at s=0)."""
        return self.N * self.k_m * self.g_a


def full_free_torque_tf(p: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Gamma_3(s)/Gamma_m(s) for the free link, eq (19), from eqs (14)-(16) with f_c = f_m = 0.

    Zero at -f_3/I_3 = -43.75 rad/s, real pole 12.79 rad/s, complex pair 257.22 rad/s, zeta 0.06.
    """
    a = p.N * p.k_s / p.I_m
    num = np.array([a, a * p.f_3 / p.I_3])
    den = np.array(
        [
            1.0,
            p.f_3 / p.I_3,
            (p.N**2 * p.I_m + p.I_3) * p.k_s / (p.I_m * p.I_3),
            p.f_3 * p.k_s / (p.I_m * p.I_3),
        ]
    )
    return num, den


def simplified_free_torque_tf(p: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Gamma_3/Gamma_m, second-order dominant model eq (20).

    The extracted eq (20) prints the numerator as N k_s; dimensional analysis and eq (19)
    (high-frequency asymptote N k_s / (I_m s^2)) show it must be N k_s / I_m. Re-derived here.
    """
    w, z = p.omega_free, p.zeta_free
    return np.array([p.N * p.k_s / p.I_m]), np.array([1.0, 2.0 * z * w, w * w])


def constrained_torque_tf(p: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Gamma_3/Gamma_m with the link locked (I_3 -> infinity), eq (21); same 1/I_m correction as eq (20)."""
    w, z = p.omega_constrained, p.zeta_constrained
    return np.array([p.N * p.k_s / p.I_m]), np.array([1.0, 2.0 * z * w, w * w])


def volts_to_volts(p: ActuatorParams, torque_tf: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Scale a Gamma_3/Gamma_m model to V_s(s)/U(s) with eqs (17), (18): multiply by g_a k_m g_s."""
    num, den = torque_tf
    return num * (p.g_a * p.k_m * p.g_s), den.copy()


def plant_model(p: ActuatorParams, case: str, model: str = "simplified") -> tuple[np.ndarray, np.ndarray]:
    """V_s(s)/U(s) for ``case`` in {"free", "constrained"} and ``model`` in {"simplified", "full"}.

    "full" applies to the free case only (eq 19); the constrained case is eq (21) either way.
    """
    if case == "constrained":
        return volts_to_volts(p, constrained_torque_tf(p))
    if case != "free":
        raise ValueError(f"case must be 'free' or 'constrained', got {case!r}")
    if model == "simplified":
        return volts_to_volts(p, simplified_free_torque_tf(p))
    if model == "full":
        return volts_to_volts(p, full_free_torque_tf(p))
    raise ValueError(f"model must be 'simplified' or 'full', got {model!r}")

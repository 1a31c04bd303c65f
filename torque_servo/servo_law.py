"""Per-joint torque servo law (Pfeffer, Khatib & Hake 1989 Sec. IV, Fig 8 loop).

Called once per control period. Block summary (Drake-style):

- inputs: desired link torques gamma_d [N.m], measured link torques gamma_3 [N.m]
  (sensor volts / g_s, eq 18), per-joint ``constrained`` flags (JointTorqueCommand),
  optional motor velocities [rad/s] for friction compensation;
- output: amplifier commands U [V] (eq 17), saturated to +-u_max;
- state: one free and one constrained compensator per joint (eq 23 or a redesign),
  the active selection, and the whole periods of computation delay (``PeriodDelay``).

Per joint:  U = sat( U_ff + U_fc + C(z)[g_s gamma_d, g_s gamma_3] ),
  U_ff = feedforward_gain * gamma_d / (N k_m g_a)          (static inverse of eqs 17, 19)
  U_fc = friction_comp_nm / (k_m g_a) * d                  (optional Coulomb compensation)
  d = tanh(e / band) at rest, sign(motor velocity) when moving (blended below the velocity band)
where C is applied in the torque feedback path (``reference_path``) with anti-windup against
the total saturated command.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from force_graph.delay import PeriodDelay
from torque_servo.actuator_model import ActuatorParams
from torque_servo.compensator import REFERENCE_PATHS, CompensatorCoeffs, DiscreteCompensator
from torque_servo.design import PAPER_EQ23_CONSTRAINED, PAPER_EQ23_FREE


@dataclass(frozen=True)
class ServoConfig:
    """Configuration of ``TorqueServoLaw``; per-joint fields accept one value or a tuple per joint."""

    rate_hz: float = 500.0
    """Control rate [Hz]; the paper's T = 2 ms. Compensators must be designed for this rate."""
    params: ActuatorParams | tuple[ActuatorParams, ...] = ActuatorParams()
    """Actuator-transmission parameters (Table II) per joint; used for g_s, feed-forward, friction comp."""
    free: CompensatorCoeffs | tuple[CompensatorCoeffs, ...] = PAPER_EQ23_FREE
    """Compensator for a free link (eq 23 H(z), k = 5)."""
    constrained: CompensatorCoeffs | tuple[CompensatorCoeffs, ...] = PAPER_EQ23_CONSTRAINED
    """Compensator for a constrained link (eq 23 H_c(z), k_c = 5)."""
    reference_path: str = "error"
    """"error": C(z)(r - y) (paper as printed); "feedback": C(z) on y only, S(1) r (2-DOF)."""
    feedforward_gain: float = 0.0
    """Fraction [-] of the static plant inverse gamma_d / (N k_m g_a) added to U (0 = paper)."""
    u_max: float = 10.0
    """Amplifier input saturation +-u_max [V] (assumed +-10 V DAC; 5 A at g_a = 0.5 A/V)."""
    friction_comp_nm: float = 0.0
    """Coulomb friction compensation, motor side [N.m]; 0 disables it."""
    friction_comp_band: float = 0.05
    """tanh smoothing band of the torque-error direction [N.m] (used at rest / without velocity)."""
    friction_comp_velocity_band: float = 0.5
    """Motor speed [rad/s] above which the motion direction alone sets the compensation sign."""
    computation_delay_s: float = 0.0
    """Sensor-read to command delay [s] (paper: 0.4 ms). Whole periods are applied here
    (``PeriodDelay``); the fractional remainder is exposed as ``actuation_offset_s`` for the plant harness."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"ServoConfig.rate_hz must be finite and > 0, got {self.rate_hz!r}")
        if self.reference_path not in REFERENCE_PATHS:
            raise ValueError(f"ServoConfig.reference_path must be one of {REFERENCE_PATHS}")
        if not (np.isfinite(self.u_max) and self.u_max > 0):
            raise ValueError(f"ServoConfig.u_max must be finite and > 0, got {self.u_max!r}")
        for name in ("feedforward_gain", "friction_comp_nm", "computation_delay_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"ServoConfig.{name} must be finite and >= 0, got {v!r}")
        for name in ("friction_comp_band", "friction_comp_velocity_band"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"ServoConfig.{name} must be finite and > 0, got {v!r}")

    @property
    def period_s(self) -> float:
        """Control period T [s]."""
        return 1.0 / self.rate_hz


def _per_joint(value, n: int, name: str) -> tuple:
    if isinstance(value, tuple):
        if len(value) != n:
            raise ValueError(f"ServoConfig.{name}: {len(value)} entries for {n} joints")
        return value
    return (value,) * n


def validate_vector(x, n: int, name: str) -> np.ndarray:
    """Return ``x`` as a float array of length n; ValueError on wrong length or non-finite entries."""
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected {n} values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite value at index {int(np.flatnonzero(~np.isfinite(a))[0])}")
    return a


class TorqueServoLaw:
    """The joint-torque inner loop for ``n_joints`` joints; call once per period.  ``config``: one
    ``ServoConfig`` for every joint, or one per joint (each with one compensator pair and actuator;
    all sharing rate and computation delay) -- the arithmetic is elementwise either way, so joint j
    gets exactly what a one-joint law with its config gives."""

    def __init__(self, config: ServoConfig | tuple[ServoConfig, ...], n_joints: int) -> None:
        if n_joints < 1:
            raise ValueError(f"n_joints must be >= 1, got {n_joints}")
        configs = (config,) * n_joints if isinstance(config, ServoConfig) else tuple(config)
        if len(configs) != n_joints:
            raise ValueError(f"{len(configs)} ServoConfigs for {n_joints} joints")
        if len({(c.rate_hz, c.computation_delay_s) for c in configs}) != 1:
            raise ValueError("every joint's ServoConfig must share rate_hz and computation_delay_s")
        if isinstance(config, ServoConfig):    # one config: its per-joint fields hold one value or n
            pick = lambda name: _per_joint(getattr(config, name), n_joints, name)
        else:                                  # one config per joint: each field holds its joint's value
            pick = lambda name: tuple(_per_joint(getattr(c, name), 1, name)[0] for c in configs)
        self.config, self.configs, self.n = configs[0], configs, n_joints
        config = configs[0]
        self._params = pick("params")
        self._comps = [(DiscreteCompensator(f, c.reference_path), DiscreteCompensator(k, c.reference_path))
                       for f, k, c in zip(pick("free"), pick("constrained"), configs)]
        a = lambda name: np.array([getattr(c, name) for c in configs], dtype=float)
        self._u_max, self._ff_gain, self._fc_nm = a("u_max"), a("feedforward_gain"), a("friction_comp_nm")
        self._fc_band, self._fc_vband = a("friction_comp_band"), a("friction_comp_velocity_band")
        self._fc_on = self._fc_nm > 0
        self._g_s = np.array([p.g_s for p in self._params])
        self._ff = np.array([1.0 / p.static_volts_to_torque for p in self._params])
        self._v_per_nm = np.array([p.volts_per_motor_torque for p in self._params])
        self._tau_limit = 2.0 * self._u_max * np.array([p.static_volts_to_torque for p in self._params])
        """|tau_d| clip [N m]: twice the static link torque at full amplifier voltage (never reached)."""
        whole = int(np.floor(config.computation_delay_s * config.rate_hz + 1e-9))
        self.delay_periods = whole
        """Whole control periods of computation delay applied by this law [-]."""
        self.actuation_offset_s = config.computation_delay_s - whole * config.period_s
        """Fractional delay [s] the plant harness must apply (hold the previous command this long)."""
        self.reset()

    def reset(self) -> None:
        """Clear compensator states, the delay FIFO and select the free compensators."""
        for f, c in self._comps:
            f.reset()
            c.reset()
        self._active = np.zeros(self.n, dtype=bool)
        self._primed = False
        self._last_u = np.zeros(self.n)
        self._delay = PeriodDelay(self.delay_periods, np.zeros(self.n))
        self.saturated = np.zeros(self.n, dtype=bool)

    def preload(self, tau_desired, tau_measured) -> None:
        """Bumpless start: fill every compensator's history as if it had been settled at these
        desired / measured link torques [N.m] with zero output (e.g. a joint starting under gravity)."""
        tau_d = validate_vector(tau_desired, self.n, "tau_desired")
        tau_m = validate_vector(tau_measured, self.n, "tau_measured")
        for j, pair in enumerate(self._comps):
            for comp in pair:
                comp.preload(self._g_s[j] * tau_d[j], self._g_s[j] * tau_m[j], 0.0)

    @property
    def active_constrained(self) -> np.ndarray:
        """Per joint, True if the constrained compensator is active [-]."""
        return self._active.copy()

    def __call__(
        self,
        tau_desired,
        tau_measured,
        constrained=None,
        motor_velocity=None,
    ) -> np.ndarray:
        """One control period: return amplifier commands U [V], shape (n_joints,).

        tau_desired, tau_measured: link torques [N.m]; constrained: bools (default all False);
        motor_velocity: optional [rad/s], selects the friction compensation direction.
        """
        n = self.n
        tau_d = validate_vector(tau_desired, n, "tau_desired")
        tau_m = validate_vector(tau_measured, n, "tau_measured")
        if constrained is None:
            cons = np.zeros(n, dtype=bool)
        else:
            cons = np.asarray(constrained)
            if cons.shape != (n,):
                raise ValueError(f"constrained: expected {n} flags, got shape {cons.shape}")
            cons = cons.astype(bool)
        w = None if motor_velocity is None else validate_vector(motor_velocity, n, "motor_velocity")
        return self.step_validated(tau_d, tau_m, cons, w)

    def step_validated(self, tau_d: np.ndarray, tau_m: np.ndarray, cons: np.ndarray, w) -> np.ndarray:
        """``__call__`` on inputs already checked: float arrays (n,) [N.m], bool flags (n,), motor
        speeds (n,) [rad/s] or None."""
        # an absurd command (1e30 N m) saturates like any command beyond full voltage, instead of
        # cancelling to 0 V in floating point: clip at the static torque of u_max [N m]
        tau_d = np.clip(tau_d, -self._tau_limit, self._tau_limit)
        extra = self._ff_gain * self._ff * tau_d
        if self._fc_on.any():
            direction = np.tanh((tau_d - tau_m) / self._fc_band)  # breakaway toward the error
            if w is not None:
                blend = np.clip(np.abs(w) / self._fc_vband, 0.0, 1.0)
                direction = blend * np.sign(w) + (1.0 - blend) * direction  # moving: kinetic friction
            with_fc = extra + self._fc_nm * self._v_per_nm * direction
            extra = with_fc if self._fc_on.all() else np.where(self._fc_on, with_fc, extra)
        r_v, y_v = self._g_s * tau_d, self._g_s * tau_m
        u, u_max, active, last = np.empty(self.n), self._u_max, self._active, self._last_u
        for j, (free, con) in enumerate(self._comps):
            comp, e, top = (con if cons[j] else free), extra[j], u_max[j]
            if cons[j] != active[j]:
                if self._primed:  # bumpless switch; the first call starts from reset state
                    comp.preload(r_v[j], y_v[j], last[j] - e)
                active[j] = cons[j]
            lo, hi = -top - e, top - e
            v = comp.step(r_v[j], y_v[j], min(lo, hi), max(lo, hi))
            u[j] = min(max(float(v + e), -top), top)
            self.saturated[j] = comp.saturated or abs(v + e) > top
        self._last_u = u
        self._primed = True
        return self._delay(u).copy()

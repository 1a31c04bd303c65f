"""Ready-made servo configurations for the node and the experiments.

- ``paper_config``: eq (23) exactly as printed (Pfeffer et al. 1989), 500 Hz, error path.
- ``redesigned_config``: our pole-placement redesign with integral action, 2-DOF feedback path,
  static feed-forward and Coulomb compensation, per rate (500 Hz, 1 kHz, 2 kHz).
"""
from __future__ import annotations

from torque_servo.actuator_model import ActuatorParams
from torque_servo.design import PAPER_DELAY, DesignSpec, design_compensator
from torque_servo.servo_law import ServoConfig

REDESIGN_SPECS = {
    500.0: (DesignSpec(omega_n=300.0, zeta=0.6, aux_pole=0.2), DesignSpec(omega_n=300.0, zeta=0.9, aux_pole=0.2)),
    1000.0: (DesignSpec(omega_n=400.0, zeta=0.75, aux_pole=0.3), DesignSpec(omega_n=400.0, zeta=0.9, aux_pole=0.3)),
    2000.0: (DesignSpec(omega_n=500.0, zeta=0.75, aux_pole=0.4), DesignSpec(omega_n=500.0, zeta=0.9, aux_pole=0.4)),
}
"""Our redesign per rate [Hz]: (free, constrained) pole-placement targets with integral action,
designed on eqs (20)/(21) including the computation delay. At 1 kHz the halved sampling delay
affords a faster dominant pair. The 2 kHz entry was checked on the rig (10 kHz internal step)
with a 0.2 ms delay: free rise 4.9 ms, overshoot 9 %, error 0.7 %; locked error 0.3 %."""

REDESIGN_FRICTION_COMP_NM = 0.02
"""Coulomb compensation of the redesign, motor side [N.m]: ~85 % of sim_plant's joint-3 Coulomb
level (0.0239 N.m), i.e. deliberately under-compensated."""


def redesigned_config(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY,
                      specs: tuple[DesignSpec, DesignSpec] | None = None,
                      params: ActuatorParams | None = None,
                      friction_comp_nm: float = REDESIGN_FRICTION_COMP_NM) -> ServoConfig:
    """Our redesign: pole-placement compensators with integral action for both cases, in the
    feedback path (2-DOF) with full static feed-forward and Coulomb friction compensation."""
    params = params or ActuatorParams()
    if specs is None:
        if rate_hz not in REDESIGN_SPECS:
            raise ValueError(f"no redesign preset for {rate_hz} Hz (have {sorted(REDESIGN_SPECS)}); pass specs")
        specs = REDESIGN_SPECS[rate_hz]
    free_spec, cons_spec = specs
    free = design_compensator(params, "free", rate_hz, delay_s, free_spec).coeffs
    cons = design_compensator(params, "constrained", rate_hz, delay_s, cons_spec).coeffs
    return ServoConfig(rate_hz=rate_hz, params=params, free=free, constrained=cons,
                       reference_path="feedback", feedforward_gain=1.0, computation_delay_s=delay_s,
                       friction_comp_nm=friction_comp_nm)


def paper_config(delay_s: float = PAPER_DELAY) -> ServoConfig:
    """Eq (23) exactly as printed, in the error path, no feed-forward, 500 Hz."""
    return ServoConfig(computation_delay_s=delay_s)


PUMA560_JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
"""Joint names of the six-joint PUMA 560 in amplifier order."""


def puma560_configs(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY, friction: bool = True) -> tuple:
    """Per-joint ServoConfig of the flexible PUMA (torque_servo.full_arm): each joint's compensators
    designed from its own drive data and the link inertia diag M(q_home), redesign structure."""
    from torque_servo.full_arm import arm_configs  # local: full_arm imports this module

    return arm_configs(rate_hz, delay_s, friction)


def puma560_law(rate_hz: float = 500.0, delay_s: float = PAPER_DELAY, friction: bool = True):
    """The PUMA servo law (one TorqueServoLaw per joint behind the same call), 500 Hz or 1 kHz."""
    from torque_servo.full_arm import PerJointServoLaw

    return PerJointServoLaw(puma560_configs(rate_hz, delay_s, friction))

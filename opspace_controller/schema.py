"""Parameters of the opspace_controller node: declared once in ``parameters.yaml`` beside this module
(force_graph.params.load_schema), the cross-checks here; helpers that build the law's settings from them."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from force_graph.params import Check, load_schema
from opspace_controller.force_law import StrategyOptions
from opspace_controller.servo import ServoConfig
from opspace_controller.task import TaskGains

CHECKS = [Check("task_axes", lambda v: None if v.task_axes in ([0, 1, 2, 3, 4, 5], [0, 1, 2], [0, 1])
                else "one of [0..5], [0, 1, 2], [0, 1]"),
          Check("force_axes", lambda v: None if all(isinstance(a, int) and 0 <= a < 6 for a in v.force_axes)
                else "integers 0..5"),
          Check("workspace", lambda v: None if all(a < b for a, b in zip(v.workspace_lo, v.workspace_hi))
                else "workspace_lo must be below workspace_hi")]

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=CHECKS)


def servo_config(p, n: int) -> ServoConfig:
    """ServoConfig from the declared values (ValueError on wrong vector lengths)."""
    def vec(x, name):
        if x and len(x) != n:
            raise ValueError(f"parameter '{name}': expected {n} values, got {len(x)}")
        return np.array(x, dtype=float) if x else None
    return ServoConfig(
        use=dict(task=p.use_task, nullspace=p.use_nullspace, coriolis=p.use_coriolis, gravity=p.use_gravity),
        decoupling=p.decoupling, v_max=p.v_max, k_vq=p.k_vq, k_pq=p.k_pq, q_posture=vec(p.q_posture, "q_posture"),
        tau_max=vec(p.tau_max, "tau_max"), tau_rate_max=vec(p.tau_rate_max, "tau_rate_max"), f_max=p.f_max,
        m_max=p.m_max, force_rate_max=p.force_rate_max, workspace_lo=np.array(p.workspace_lo),
        workspace_hi=np.array(p.workspace_hi), blend_time=p.blend_time, coefficients_max_age=p.coefficients_max_age,
        wrench_max_age=p.wrench_max_age, hold_damping=p.hold_damping, contact_force=p.contact_force,
        impact_time=p.impact_time, kv_impact=p.kv_impact, approach_speed=p.approach_speed, i_limit=p.i_limit,
        singular_posture=p.singular_posture, switch_rate=p.switch_rate, contact_force_max=p.contact_force_max,
        retreat_distance=p.retreat_distance)


def strategy_options(p) -> StrategyOptions:
    """The Volpe & Khosla laws' settings from the declared values."""
    return StrategyOptions(explicit_force_law=p.explicit_force_law, kf_d=p.kf_d, force_filter=p.force_filter,
                           impact_kf_p=p.impact_kf_p, impact_time=p.impact_control_time,
                           impact_blend=p.impact_blend_time, contact_force=p.contact_force)


def gains(p) -> TaskGains:
    return TaskGains(kp=p.kp, kv=p.kv, kf_p=p.kf_p, kf_i=p.kf_i, kv_f=p.kv_f).check()

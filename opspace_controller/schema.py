"""Parameters of the opspace_controller node, declared once (force_graph.params)."""
from __future__ import annotations

import numpy as np

from force_graph.params import Check, ParameterDecl as P, ParameterSchema
from opspace_controller.coeff_msg import ROBOTS
from opspace_controller.force_law import EXPLICIT_FORCE_LAWS, STRATEGIES, StrategyOptions
from opspace_controller.servo import ServoConfig
from opspace_controller.task import TaskGains

_G = TaskGains()


def _six(name, default, unit, desc):
    return P(name, list(map(float, default)), unit=unit, range=(0.0, 1e6), length=6, dynamic=True,
             description=desc + " (until a TaskSpec sets it)")


SCHEMA = ParameterSchema(
    P("robot", "puma560", choices=ROBOTS, description="robot data (robot_models)"),
    P("control_frame", "tool0", description="control frame: tool0, ft_sensor or a model frame"),
    P("task_axes", [0, 1, 2, 3, 4, 5], description="task rows: all six, [0, 1, 2] (position only) or [0, 1] (planar)"),
    P("mode", "realtime", choices=("realtime", "lockstep"), description="own timer, or one command per "
      "joint_states sample (sim_plant lockstep), the law run every 1/rate"),
    P("rate", 200.0, unit="Hz", range=(10.0, 5000.0), description="servo rate (COSMOS: 200 Hz)"),
    P("coefficients_rate", 100.0, unit="Hz", range=(1.0, 1000.0), description="lockstep: the rate of "
      "dynamics_coefficients, whose message of the current grid point is waited for"),
    P("lockstep_wait", 2.0, unit="s", range=(0.0, 60.0), description="lockstep: wall time to wait for "
      "coefficients / wrench of a sample before going on with the latest (counted)"),
    P("lockstep_wrench_delay", 0.006, unit="s", range=(0.0, 0.1), description="lockstep: use the latest wrench "
      "acquired <= t_k - this, once one acquired later has arrived (deterministic)"),
    P("force_axes", [], items=int, description="base_link axes (0-2 force, 3-5 moment) force-controlled until a "
      "TaskSpec arrives ([]: pure motion)"),
    P("lockstep_wrench_from", 0.2, unit="s", range=(0.0, 60.0), description="lockstep: plant time from which "
      "wrenches are used and waited for (before: none, e.g. the sensor driver's start-up tare)"),
    P("control", "active", choices=("active", "hold"), dynamic=True, description="hold: gravity compensation "
      "with damping only"),
    P("velocity_samples", 3, range=(1, 50), description="n of Volpe & Khosla eq. (27) velocity averaging"),
    P("use_task", True, dynamic=True, description="torque term J^T F (eq. 47)"),
    P("use_nullspace", True, dynamic=True, description="torque term [I - J^T Jbar^T] Gamma_s (eq. 63)"),
    P("use_coriolis", True, dynamic=True, description="torque term B~[qdqd] + C~[qd^2] (eq. 39)"),
    P("use_gravity", True, dynamic=True, description="torque term g(q)"),
    P("decoupling", "full", choices=("full", "motion"), description="full eq. (47), or inertial decoupling of "
      "the motion part only"),
    P("v_max", 0.25, unit="m/s", range=(0.0, 10.0), description="V_max of eqs. (32)-(33); 0: eq. (31)"),
    P("k_vq", 10.0, unit="1/s", range=(0.0, 1e4), description="null-space damping k_vq (eq. 64)"),
    P("k_pq", 0.0, unit="1/s^2", range=(0.0, 1e5), description="null-space posture stiffness (toward q_posture)"),
    P("q_posture", [], unit="rad", range=(-7.0, 7.0), description="posture target ([]: none)"),
    P("tau_max", [], unit="N.m", range=(0.0, 1e4), description="joint torque limits ([]: none)"),
    P("tau_rate_max", [], unit="N.m/s", range=(0.0, 1e7), description="joint torque rate limits ([]: none)"),
    P("f_max", 100.0, unit="N", range=(0.0, 1e4), description="limit on |commanded force| (0: none)"),
    P("m_max", 10.0, unit="N.m", range=(0.0, 1e4), description="limit on |commanded moment| (0: none)"),
    P("contact_force_max", 150.0, unit="N", range=(0.0, 1e4), description="contact-force ceiling: above it a "
      "controlled retreat (every axis motion-controlled, retreat_distance off the surface) until a new TaskSpec "
      "(0: none)"),
    P("retreat_distance", 0.02, unit="m", range=(0.0, 0.5), description="how far the ceiling retreat backs off"),
    P("force_rate_max", 0.0, unit="N/s", range=(0.0, 1e7), description="force reference rate limit (0: none)"),
    P("workspace_lo", [-2.0, -2.0, -2.0], unit="m", range=(-10.0, 10.0), length=3, description="goal box, low corner"),
    P("workspace_hi", [2.0, 2.0, 2.0], unit="m", range=(-10.0, 10.0), length=3, description="goal box, high corner"),
    P("blend_time", 0.1, unit="s", range=(0.0, 10.0), dynamic=True, description="blend of new commands / task"),
    P("coefficients_max_age", 0.05, unit="s", range=(1e-4, 10.0), description="older coefficients -> hold"),
    P("wrench_max_age", 0.05, unit="s", range=(1e-4, 10.0), description="older wrench -> hold (force tasks)"),
    P("hold_damping", 20.0, unit="1/s", range=(0.0, 1e4), description="hold: damping diag(A) * this"),
    P("contact_force", 2.0, unit="N", range=(0.0, 1e3), description="first contact above this force"),
    P("impact_time", 0.05, unit="s", range=(0.0, 5.0), description="eq. (48) impact transition (0: none)"),
    P("kv_impact", 60.0, unit="1/s", range=(0.0, 1e4), description="damping during the impact transition"),
    P("approach_speed", 0.0, unit="m/s", range=(0.0, 1.0), description="free motion along the force command"),
    P("i_limit", 50.0, unit="N", range=(0.0, 1e4), description="clamp of the force integral"),
    P("strategy", 0, choices=tuple(STRATEGIES), dynamic=True, description="TaskSpec STRATEGY_* in use until a "
      "TaskSpec sets it: 0 hybrid (PI), 1 explicit force, 2 impedance, 3 position, 4 impact control"),
    P("explicit_force_law", "integral", choices=EXPLICIT_FORCE_LAWS, dynamic=True, description="the law of "
      "strategy 1 (Volpe & Khosla 1993 eqs (1)-(6))"),
    P("kf_d", 0.01, unit="s", range=(0.0, 10.0), dynamic=True, description="derivative force gain K_fd, eqs (4)-(5)"),
    P("force_filter", 10.0, unit="rad/s", range=(0.1, 1e4), dynamic=True, description="force low-pass pole a, "
      "eqs (5)-(6)"),
    P("impact_kf_p", -0.5, range=(-0.99, -0.01), dynamic=True, description="impact control: negative P gain "
      "(sec. 6.5)"),
    P("impact_control_time", 0.15, unit="s", range=(0.001, 5.0), dynamic=True, description="impact control: "
      "impact phase (Fig 15: 0.15 s)"),
    P("impact_blend_time", 0.15, unit="s", range=(0.0, 5.0), dynamic=True, description="impact control: blend to "
      "integral control (Fig 15: 0.15 s)"),
    P("switch_rate", 150.0, unit="Hz", range=(1.0, 1e4), description="hybrid switch evaluation rate (sec. 6.4: "
      "150 Hz), for TaskSpecs with switch_on_force / switch_off_force"),
    P("singular_posture", 1.0, range=(-1.0, 1.0), choices=(-1.0, 1.0), description="sign of s(q) to leave a "
      "singularity with"),
    P("singularity_threshold", 0.02, unit="m/rad", range=(0.0, 10.0), description="s0 (as dynamics_coefficients)"),
    P("tool_tip_offset", 0.10, unit="m", range=(0.0, 1.0), description="ft_sensor origin -> tool0 along z"),
    P("scheduled_commands", False, description="force, pose and task-spec commands stamped later than the latest "
      "joint state are applied at their stamp (deterministic experiments and replays); else at once"),
    P("constrained_in_contact", False, description="set JointTorqueCommand.constrained during contact"),
    _six("kp", _G.kp, "1/s^2", "motion stiffness"), _six("kv", _G.kv, "1/s", "motion damping"),
    _six("kf_p", _G.kf_p, "-", "force P gain"), _six("kf_i", _G.kf_i, "1/s", "force I gain"),
    _six("kv_f", _G.kv_f, "1/s", "damping in force directions"),
    P("diagnostics_period", 1.0, unit="s", range=(0.01, 60.0), description="/diagnostics period"),
    checks=[Check("task_axes", lambda v: None if v.task_axes in ([0, 1, 2, 3, 4, 5], [0, 1, 2], [0, 1])
                  else "one of [0..5], [0, 1, 2], [0, 1]"),
            Check("force_axes", lambda v: None if all(isinstance(a, int) and 0 <= a < 6 for a in v.force_axes)
                  else "integers 0..5"),
            Check("workspace", lambda v: None if all(a < b for a, b in zip(v.workspace_lo, v.workspace_hi))
                  else "workspace_lo must be below workspace_hi")],
)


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

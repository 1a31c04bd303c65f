"""The servo-level laws (Khatib 1987 eqs. (31)-(33), (47), (63)-(65)) and the servo's behaviour."""
import numpy as np
import pinocchio as pin
import pytest

from opspace_controller.dynamics import DynamicsCoefficientsLaw, velocity_term
from opspace_controller.force_law import PIForceLaw
from opspace_controller.law import (limit_torque, limit_wrench, motion_command, nullspace_torque,
                                    unified_torque)
from opspace_controller.servo import (PHASE_FAULT, PHASE_FORCE, PHASE_FREE_MOTION, PHASE_IMPACT, OpspaceServo,
                                      ServoConfig, VelocityEstimator)
from opspace_controller.strategies.base import StrategyReference, StrategyState
from opspace_controller.task import TaskGains, TaskSelection, rotation_error
from robot_models import planar_2link, planar_3link, puma560

RNG = np.random.default_rng(5)


def test_eq47_with_full_motion_selection_is_eq41(puma):
    q, qd = puma560().q_home + 0.1, RNG.uniform(-1, 1, 6)
    c = puma(q, qd)
    Fm, Fs, Fa = RNG.normal(size=6), RNG.normal(size=6), RNG.normal(size=6)
    b = velocity_term(c.Btilde, c.Ctilde, qd)
    terms = unified_torque(c.J, c.Lambda, np.eye(6), np.zeros((6, 6)), Fm, Fs, Fa, b, c.g)
    np.testing.assert_allclose(terms.total(), c.J.T @ c.Lambda @ Fm + b + c.g, atol=1e-10)
    # and with every direction force-controlled: J^T (Lambda F*_s + F*_a) + b~ + g
    terms = unified_torque(c.J, c.Lambda, np.zeros((6, 6)), np.eye(6), Fm, Fs, Fa, b, c.g)
    np.testing.assert_allclose(terms.total(), c.J.T @ (c.Lambda @ Fs + Fa) + b + c.g, atol=1e-10)
    # a switched-off term is left out
    np.testing.assert_allclose(terms.total({"gravity": False}), terms.total() - c.g, atol=1e-12)


def test_selection_matrices_are_complementary_projectors():
    th = 0.4
    S = np.array([[np.cos(th), np.sin(th), 0], [-np.sin(th), np.cos(th), 0], [0, 0, 1]])
    sel = TaskSelection(S, np.array([True, True, False]), np.eye(3), np.array([True, True, True])).check()
    Om, Omt = sel.omegas()
    np.testing.assert_allclose(Om + Omt, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(Om @ Om, Om, atol=1e-12)
    np.testing.assert_allclose(Om @ Omt, 0, atol=1e-12)
    with pytest.raises(ValueError, match="orthonormal"):
        TaskSelection(S * 1.1).check()
    with pytest.raises(ValueError, match="kp"):
        TaskGains(kp=np.full(6, -1.0)).check()
    with pytest.raises(ValueError, match="kv"):
        TaskGains(kv=np.full(6, np.nan)).check()


def test_velocity_limited_goal_eq32_33():
    kp, kv = np.full(6, 100.0), np.full(6, 20.0)
    F = motion_command(np.array([-1.0, 0, 0, 0, 0, 0]), np.zeros(6), kp, kv, v_max=0.2)
    np.testing.assert_allclose(F[:3], [20.0 * 0.2, 0, 0])                      # kv * V_max toward the goal
    F = motion_command(np.array([-0.001, 0, 0, 0, 0, 0]), np.zeros(6), kp, kv, v_max=0.2)
    np.testing.assert_allclose(F[0], 100.0 * 0.001)                           # small error: kp e
    F = motion_command(np.array([0.1, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0]), kp, kv)
    np.testing.assert_allclose(F[0], -100 * 0.1 - 20 * 1.0)                   # eq. (31)


def test_nullspace_torque_gives_no_task_acceleration_eq55():
    law = DynamicsCoefficientsLaw(planar_3link(), frame="ee", axes=(0, 1), tool=None)
    data = law.model.createData()
    q, qd = np.array([0.3, 0.9, -0.5]), np.array([0.5, 0.5, 0.5])
    c = law(q, qd)
    tau = nullspace_torque(c.J, c.Jbar, c.A, qd, k_vq=10.0)
    # eq. (65): Gamma_ns = Gamma_s + J^T Lambda F_rs with F_rs = k_vq xd
    np.testing.assert_allclose(tau, -10.0 * c.A @ qd + c.J.T @ c.Lambda @ (10.0 * c.J @ qd), atol=1e-9)
    a0 = pin.aba(law.model, data, q, qd, c.g)
    a1 = pin.aba(law.model, data, q, qd, c.g + tau)
    np.testing.assert_allclose(c.J @ (a1 - a0), 0.0, atol=1e-9)


def _rigid_run(robot, axes, q0, qd0, cfg, T, goal=None, tool=None, frame="ee", s0=0.02, gains=None, dt=1e-3):
    dyn = DynamicsCoefficientsLaw(robot, frame=frame, axes=axes, tool=tool, s0=s0)
    servo = OpspaceServo(dyn, cfg, gains or TaskGains(kp=np.full(6, 100.0), kv=np.full(6, 20.0)))
    data = dyn.model.createData()
    q, v = np.array(q0, float), np.array(qd0, float)
    if goal is not None:
        servo.set_goal(0.0, goal, np.eye(3))
    xs = []
    for k in range(int(round(T / dt))):
        o = servo.step(k * dt, q, v, dyn(q, v), 0.0)
        v = v + pin.aba(dyn.model, data, q, v, o.tau) * dt
        q = q + v * dt
        xs.append(o.x.copy())
    return q, v, np.array(xs)


def test_fig4_nullspace_damping_brings_the_redundant_arm_to_rest():
    r = planar_3link()
    _, v0, x0 = _rigid_run(r, (0, 1), r.q_home, [0.5] * 3, ServoConfig(k_vq=0.0, v_max=0.0), 2.0)
    _, v1, x1 = _rigid_run(r, (0, 1), r.q_home, [0.5] * 3, ServoConfig(k_vq=10.0, v_max=0.0), 2.0)
    assert np.linalg.norm(v0) > 0.05                     # without Gamma_s the joints keep moving
    assert np.linalg.norm(v1) < 1e-4                     # with it they come to rest
    assert np.abs(x1[-1] - x1[0]).max() < 0.02            # the end-effector stays at its goal


def test_fig5_into_and_out_of_the_singularity_both_postures():
    r = planar_2link()
    for post in (1.0, -1.0):
        cfg = ServoConfig(k_vq=0.0, v_max=0.0, singular_posture=post)
        dyn = DynamicsCoefficientsLaw(r, frame="ee", axes=(0, 1), tool=None, s0=0.2)
        servo = OpspaceServo(dyn, cfg, TaskGains(kp=np.full(6, 100.0), kv=np.full(6, 20.0)))
        data = dyn.model.createData()
        q, v, dt = np.array([0.3, 0.6]), np.zeros(2), 1e-3
        servo.set_goal(0.0, np.array([2.0, 0.0, 0.0]), np.eye(3))             # on the singular boundary
        for k in range(4000):
            if k == 2000:
                assert abs(q[1]) < 0.01                                         # arm stretched: in the singularity
                servo.set_goal(k * dt, np.array([1.5, 0.0, 0.0]), np.eye(3))    # back inside
            o = servo.step(k * dt, q, v, dyn(q, v), 0.0)
            assert np.all(np.isfinite(o.tau)) and np.abs(o.tau).max() < 500
            v = v + pin.aba(dyn.model, data, q, v, o.tau) * dt
            q = q + v * dt
        np.testing.assert_allclose(o.x[:2], [1.5, 0.0], atol=2e-3)
        assert np.sign(q[1]) == post           # the posture chosen: sign of s(q) = sign det J = sign sin q2


def test_hold_keeps_the_arm_still(puma):
    servo = OpspaceServo(puma, ServoConfig())
    data = puma.model.createData()
    q, v = puma560().q_home.copy(), np.zeros(6)
    for k in range(500):
        o = servo.step(k * 1e-3, q, v, None, 0.0)                               # no coefficients: hold
        assert o.phase == PHASE_FAULT and o.hold_reason == "no coefficients"
        v = v + pin.aba(puma.model, data, q, v, o.tau) * 1e-3
        q = q + v * 1e-3
    assert np.abs(q - puma560().q_home).max() < 1e-9


def test_stale_inputs_hold_and_bounded(puma):
    servo = OpspaceServo(puma, ServoConfig(coefficients_max_age=0.02, wrench_max_age=0.02))
    q = puma560().q_home
    c = puma(q)
    assert servo.step(0.0, q, np.zeros(6), c, 0.03).hold_reason.startswith("coefficients")
    sel = TaskSelection(sigma_f=np.array([True, True, False]))
    servo.set_task(0.0, sel, TaskGains())
    o = servo.step(0.001, q, np.zeros(6), c, 0.0, np.zeros(6), 0.5)
    assert o.hold_reason.startswith("wrench") and o.phase == PHASE_FAULT
    o = servo.step(0.002, q, np.zeros(6), c, 0.0, None, 0.0)
    assert o.hold_reason == "no wrench"
    servo.fault = "bad input"
    assert servo.step(0.003, q, np.zeros(6), c, 0.0, np.zeros(6), 0.0).hold_reason == "bad input"


def test_task_change_and_force_command_blend_without_torque_jump(puma):
    cfg = ServoConfig(blend_time=0.1)
    servo = OpspaceServo(puma, cfg)
    q, qd = puma560().q_home, np.zeros(6)
    c = puma(q)
    taus = [servo.step(k * 1e-3, q, qd, c, 0.0, np.zeros(6), 0.0).tau for k in range(5)]
    servo.set_task(0.005, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    servo.set_force(0.005, np.array([0, 0, -10.0, 0, 0, 0]))
    for k in range(5, 200):
        taus.append(servo.step(k * 1e-3, q, qd, c, 0.0, np.zeros(6), 0.0).tau)
    steps = np.abs(np.diff(np.array(taus), axis=0)).max()
    total = np.abs(taus[-1] - taus[0]).max()
    assert total > 1.0                                        # the command did change ...
    assert steps < total / 20                                 # ... spread over the blend, no jump


def test_impact_phase_sequence_eq48(puma):
    cfg = ServoConfig(impact_time=0.02, contact_force=2.0, blend_time=0.0)
    servo = OpspaceServo(puma, cfg)
    q = puma560().q_home
    c = puma(q)
    servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    servo.set_force(0.0, np.array([0, 0, -10.0, 0, 0, 0]))
    f_free, f_contact = np.zeros(6), np.array([0, 0, -5.0, 0, 0, 0])
    assert servo.step(0.0, q, np.zeros(6), c, 0.0, f_free, 0.0).phase == PHASE_FREE_MOTION
    o = servo.step(0.001, q, np.zeros(6), c, 0.0, f_contact, 0.0)
    assert o.phase == PHASE_IMPACT
    # during the impact transition there is no active force: at rest the task torque is zero
    np.testing.assert_allclose(o.terms["task"], 0.0, atol=1e-9)
    assert servo.step(0.010, q, np.zeros(6), c, 0.0, f_contact, 0.0).phase == PHASE_IMPACT
    o = servo.step(0.022, q, np.zeros(6), c, 0.0, f_contact, 0.0)
    assert o.phase == PHASE_FORCE and np.abs(o.terms["task"]).max() > 0.1


def test_limits():
    tau = limit_torque(np.array([10.0, -10.0]), np.array([0.0, 0.0]), np.array([5.0, 0.0]),
                       np.array([0.0, 1000.0]), 1e-3)
    np.testing.assert_allclose(tau, [5.0, -1.0])
    F = limit_wrench(np.array([30.0, 40.0, 0, 0, 0, 3.0]), 10.0, 1.0)
    np.testing.assert_allclose(F, [6.0, 8.0, 0, 0, 0, 1.0])


def test_servo_applies_torque_and_workspace_limits(puma):
    cfg = ServoConfig(tau_max=np.full(6, 5.0), workspace_lo=np.array([-1, -1, 0.3]),
                      workspace_hi=np.array([1, 1, 2.0]))
    servo = OpspaceServo(puma, cfg)
    q = puma560().q_home
    servo.set_goal(0.0, np.array([0.5, 0.0, -5.0]), np.eye(3))
    assert servo.goal[0][2] == pytest.approx(0.3)
    o = servo.step(0.0, q, np.zeros(6), puma(q), 0.0)
    assert np.abs(o.tau).max() <= 5.0 + 1e-12


def test_force_law_is_a_strategy_pi_with_feed_forward():
    law = PIForceLaw(kf_p=0.5, kf_i=10.0, i_limit=1.0)
    st, ref = StrategyState(f=np.array([0, 0, 4.0, 0, 0, 0])), StrategyReference(f=np.array([0, 0, 10.0, 0, 0, 0]))
    out = law(st, ref, 0.01)
    np.testing.assert_allclose(out.wrench[2], 10.0 + 0.5 * 6.0 + 10.0 * 6.0 * 0.01)
    for _ in range(100):
        out = law(st, ref, 0.01)
    assert out.wrench[2] == pytest.approx(10.0 + 3.0 + 1.0)                # integral clamped
    law.reset()
    assert law.integral[2] == 0.0


def test_velocity_estimator_eq27():
    est = VelocityEstimator(3)
    for k in range(6):
        v = est(k * 0.002, np.array([0.01 * k * k]))
    np.testing.assert_allclose(v, (0.25 - 0.04) / 0.006)                   # (p(t) - p(t - 3T)) / 3T
    with pytest.raises(ValueError):
        VelocityEstimator(0)


def test_rotation_error_from_quaternions():
    R = pin.exp3(np.array([0.0, 0.0, 0.3]))
    np.testing.assert_allclose(rotation_error(R, np.eye(3)), [0, 0, 0.3], atol=1e-12)
    np.testing.assert_allclose(rotation_error(np.eye(3), R), [0, 0, -0.3], atol=1e-12)


def test_puma_position_only_task_is_redundant_and_nullspace_damped():
    """m = 3 < n = 6 on the PUMA: Lambda by eq. (51), null-space damping (eq. 67) stops the self-motion
    while the tool tip holds its position."""
    dyn = DynamicsCoefficientsLaw(puma560(with_motor_inertia=False), frame="tool0", axes=(0, 1, 2))
    data = dyn.model.createData()
    out = {}
    for k_vq in (0.0, 10.0):
        servo = OpspaceServo(dyn, ServoConfig(k_vq=k_vq, v_max=0.0),
                             TaskGains(kp=np.full(6, 100.0), kv=np.full(6, 20.0)))
        q = np.array([0.0, 0.785, -3.142, 0.0, -0.785, 0.0])
        c0 = dyn(q)
        v = c0.Jbar @ np.zeros(3) + (np.eye(6) - c0.Jbar @ c0.J) @ np.full(6, 0.3)   # pure self-motion
        x0 = servo.kinematics(q, v)[0]
        for k in range(1500):
            o = servo.step(k * 1e-3, q, v, dyn(q, v), 0.0)
            v = v + pin.aba(dyn.model, data, q, v, o.tau) * 1e-3
            q = q + v * 1e-3
        out[k_vq] = (np.linalg.norm(v), np.linalg.norm(o.x - x0))
        assert c0.Lambda.shape == (3, 3)
    assert out[0.0][0] > 0.05 and out[10.0][0] < 1e-3
    assert out[10.0][1] < 1e-3 and out[0.0][1] < 5e-3

"""The servo's pieces: blend.Blend, phases.PhaseMachine, singular.SingularServo, the eq. (27) estimator,
and OpspaceServo.step's explicit sum of the named terms of eq. (47) / (69)."""
import numpy as np
import pinocchio as pin
import pytest

from opspace_controller.blend import Blend, lerp_pairs, lerp_pose, lerp_task
from opspace_controller.dynamics import DynamicsCoefficientsLaw
from opspace_controller.law import TERMS, TorqueTerms
from opspace_controller.phases import (PHASE_FAULT, PHASE_FORCE, PHASE_FREE_MOTION, PHASE_IMPACT, PhaseMachine)
from opspace_controller.servo import OpspaceServo, ServoConfig, VelocityEstimator
from opspace_controller.singular import SingularServo
from opspace_controller.strategies.velocity import NSampleVelocity
from opspace_controller.task import TaskGains, TaskSelection
from robot_models import planar_2link, puma560


# ------------------------------------------------------------------ Blend
def test_blend_weight_runs_from_0_to_1_over_the_duration():
    b = Blend(np.zeros(2), np.array([2.0, -4.0]), t0=1.0)
    assert b.alpha(0.5, 0.1) == 0.0                      # before the start: old
    assert b.alpha(1.05, 0.1) == pytest.approx(0.5)
    assert b.alpha(1.1, 0.1) == 1.0 and b.alpha(3.0, 0.1) == 1.0
    assert b.alpha(1.0, 0.0) == 1.0 and b.alpha(0.0, -1.0) == 1.0   # no duration: at once
    np.testing.assert_allclose(b.at(1.05, 0.1), [1.0, -2.0])
    assert b.at(1.2, 0.1) is b.new                        # done: the new value itself
    assert Blend(None, b.new, t0=1.0).at(1.0, 0.1) is b.new   # nothing to blend from
    np.testing.assert_array_equal(b.mixed(1.0), (1 - 1.0) * b.old + 1.0 * b.new)   # the formula at a = 1


def test_blend_mixes_pairs_poses_and_task_specs():
    o, n = (np.eye(2), np.zeros((2, 2))), (np.zeros((2, 2)), np.eye(2))
    a, b = lerp_pairs(o, n, 0.25)
    np.testing.assert_allclose(a, 0.75 * np.eye(2))
    np.testing.assert_allclose(b, 0.25 * np.eye(2))
    R1 = pin.exp3(np.array([0.0, 0.0, 0.8]))
    p, R = lerp_pose((np.zeros(3), np.eye(3)), (np.array([1.0, 0, 0]), R1), 0.5)
    np.testing.assert_allclose(p, [0.5, 0, 0])
    np.testing.assert_allclose(pin.log3(R), [0, 0, 0.4], atol=1e-12)     # halfway on SO(3)
    g0, g1 = TaskGains(kp=np.full(6, 100.0)), TaskGains(kp=np.full(6, 300.0))
    (om, omt), g = lerp_task((o, g0), (n, g1), 0.5)
    np.testing.assert_allclose(om, 0.5 * np.eye(2))
    np.testing.assert_allclose(g.kp, 200.0)


# ------------------------------------------------------------------ PhaseMachine
class _Law:
    def __init__(self, handles_impact=False):
        self.handles_impact, self.resets = handles_impact, 0

    def reset(self):
        self.resets += 1


OMEGA_T_Z = np.diag([0.0, 0, 1, 0, 0, 0])
CONTACT, FREE = np.array([0, 0, -5.0, 0, 0, 0]), np.zeros(6)


def test_phases_free_impact_force_eq48():
    pm, law = PhaseMachine(), _Law()
    assert pm.update(0.0, OMEGA_T_Z, FREE, law, 2.0, 0.02) == PHASE_FREE_MOTION
    assert pm.update(0.001, OMEGA_T_Z, CONTACT, law, 2.0, 0.02) == PHASE_IMPACT and pm.impact_t0 == 0.001
    assert pm.update(0.01, OMEGA_T_Z, CONTACT, law, 2.0, 0.02) == PHASE_IMPACT and law.resets == 0
    assert pm.update(0.021, OMEGA_T_Z, CONTACT, law, 2.0, 0.02) == PHASE_FORCE and law.resets == 1
    assert pm.update(0.03, OMEGA_T_Z, FREE, law, 2.0, 0.02) == PHASE_FORCE      # unidirectional: stays
    assert pm.update(0.04, np.zeros((6, 6)), CONTACT, law, 2.0, 0.02) == PHASE_FREE_MOTION   # no Omega~
    pm.hold()
    assert (pm.phase, pm.impact_t0) == (PHASE_FAULT, None)
    assert pm.update(0.05, OMEGA_T_Z, FREE, law, 2.0, 0.02) == PHASE_FREE_MOTION


def test_phases_impact_control_and_no_impact_time_go_straight_to_force():
    for law, impact_time in ((_Law(handles_impact=True), 0.02), (_Law(), 0.0)):
        pm = PhaseMachine()
        assert pm.update(0.0, OMEGA_T_Z, CONTACT, law, 2.0, impact_time) == PHASE_FORCE and law.resets == 1


def test_phases_hybrid_switch_hysteresis_sec_6_4():
    pm, law = PhaseMachine(), _Law()
    assert pm.new_switch(0.0, 0.0, 2.0, 150.0) is None
    with pytest.raises(ValueError):
        pm.new_switch(1.0, 2.0, 2.0, 150.0)
    pm.switch = pm.new_switch(3.0, 1.0, 2.0, float("inf"))
    assert not pm.switch.in_force and pm.switch.bidirectional
    assert pm.update(0.0, OMEGA_T_Z, np.array([0, 0, -2.5, 0, 0, 0]), law, 2.0, 0.0) == PHASE_FREE_MOTION
    assert pm.update(0.1, OMEGA_T_Z, np.array([0, 0, -3.5, 0, 0, 0]), law, 2.0, 0.0) == PHASE_FORCE
    assert pm.update(0.2, OMEGA_T_Z, np.array([0, 0, -1.5, 0, 0, 0]), law, 2.0, 0.0) == PHASE_FORCE
    assert pm.update(0.3, OMEGA_T_Z, np.array([0, 0, -0.5, 0, 0, 0]), law, 2.0, 0.0) == PHASE_FREE_MOTION
    assert law.resets == 2
    pm.phase = PHASE_FORCE
    assert pm.new_switch(3.0, 1.0, 2.0, 150.0).in_force == pm.switch.in_force   # a new switch keeps the mode
    pm.switch = None
    assert pm.new_switch(0.0, 1.0, 2.0, 150.0).in_force and pm.new_switch(0.0, 1.0, 2.0, 150.0).on == 2.0
    # impact control is unidirectional (sec. 6.5): below switch_off it stays in force control
    pm, law = PhaseMachine(), _Law(handles_impact=True)
    pm.switch = pm.new_switch(3.0, 1.0, 2.0, float("inf"))
    pm.update(0.0, OMEGA_T_Z, np.array([0, 0, -3.5, 0, 0, 0]), law, 2.0, 0.0)
    assert pm.update(0.1, OMEGA_T_Z, FREE, law, 2.0, 0.0) == PHASE_FORCE and pm.switch.in_force


# ------------------------------------------------------------------ SingularServo (sec. VIII)
@pytest.mark.parametrize("scale, posture", [(0.7, 1.0), (0.7, -1.0), (1.2, 1.0)])
def test_singular_torque_commands_s_ddot_in_the_null_space(scale, posture):
    dyn = DynamicsCoefficientsLaw(planar_2link(), frame="ee", axes=(0, 1), tool=None, s0=0.2)
    servo = OpspaceServo(dyn, ServoConfig())
    sing = SingularServo(dyn, lambda q: servo.kinematics(q, np.zeros(2))[0])
    q, qd = np.array([0.3, 0.05]), np.array([0.1, -0.2])
    c = dyn(q, qd)
    assert c.singular
    p = servo.kinematics(q, qd)[0]
    e = (p - scale * p)[:2]                                    # goal radially inside (0.7) or beyond reach
    k_s = (400.0, 40.0)
    tau = sing.torque(q, qd, c.J, c, e, posture, k_s)
    assert sing.signed_s(q) == servo.signed_s(q)
    h = 1e-6
    grad = np.array([(sing.signed_s(q + h * d) - sing.signed_s(q - h * d)) / (2 * h) for d in np.eye(2)])
    s = sing.signed_s(q)
    s_t = 1.5 * posture * dyn.s0 if scale < 1 else 0.0         # inside: leave with the posture; beyond: s -> 0
    sdd = k_s[0] * (s_t - s) - k_s[1] * grad @ qd
    # the s-acceleration the joint forces produce, grad^T A^-1 tau, is the commanded one
    assert grad @ np.linalg.solve(c.A, tau) == pytest.approx(sdd, rel=1e-9)


# ------------------------------------------------------------------ eq. (27)
def test_per_joint_velocity_is_the_scalar_estimator_joint_by_joint():
    rng = np.random.default_rng(1)
    ts = np.cumsum(rng.uniform(0.002, 0.004, 30))
    qs = rng.normal(size=(30, 3))
    per_joint = VelocityEstimator([5, 3, 1])
    scalar = [VelocityEstimator(n) for n in (5, 3, 1)]
    for t, q in zip(ts, qs):
        v = per_joint(t, q)
        for j, est in enumerate(scalar):
            assert v[j].tobytes() == est(t, q)[j].tobytes()                # the same arithmetic, bit for bit


def test_velocity_estimator_restarts_when_time_goes_back_and_checks_n():
    est = VelocityEstimator(2)
    est(1.0, [0.0])
    assert est(1.1, [1.0])[0] == pytest.approx(10.0)
    np.testing.assert_array_equal(est(0.5, [3.0]), [0.0])                  # back in time: restart
    assert est.n == 2 and isinstance(est.n, int)
    for bad in (0, 2.5, [3, 0], []):
        with pytest.raises(ValueError):
            VelocityEstimator(bad)


def test_nsample_velocity_is_the_estimator_on_a_fixed_clock():
    T = 1.0 / 300.0
    rng = np.random.default_rng(2)
    ns, est = NSampleVelocity([5, 5, 5, 3, 3, 3], T), VelocityEstimator([5, 5, 5, 3, 3, 3])
    for k in range(40):
        q = rng.normal(size=6)
        assert ns(q).tobytes() == est(k * T, q).tobytes()
    ns.reset()
    np.testing.assert_array_equal(ns(np.ones(6)), 0.0)


# ------------------------------------------------------------------ eq. (47) / (69): the sum of the named terms
@pytest.mark.parametrize("off", [(), ("task",), ("nullspace",), ("coriolis", "gravity"), TERMS])
def test_step_sums_the_switched_on_terms_as_torque_terms_total(off):
    dyn = DynamicsCoefficientsLaw(puma560(with_motor_inertia=False), frame="tool0")
    use = {k: k not in off for k in TERMS}
    servo = OpspaceServo(dyn, ServoConfig(use=dict(use)))
    servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    servo.set_force(0.0, np.array([0, 0, -10.0, 0, 0, 0]))
    q, qd = puma560().q_home + 0.1, np.full(6, 0.2)
    for k in range(3):
        o = servo.step(k * 1e-3, q, qd, dyn(q, qd), 0.0, np.array([0, 0, -3.0, 0, 0, 0]), 0.0)
        total = TorqueTerms(**o.terms).total(use)
        assert np.asarray(o.tau).tobytes() == np.broadcast_to(np.asarray(total, dtype=float), (6,)).tobytes()

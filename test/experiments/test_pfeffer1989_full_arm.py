"""Pfeffer Fig 9 / Fig 10 on the full flexible PUMA (experiments.pfeffer1989.full_arm), short runs."""
import numpy as np
import pytest

from experiments.common.metrics import RESPONSE_FRACTION, response_ratio, step_metrics
from experiments.pfeffer1989 import full_arm as xa
from torque_servo import full_arm as fa


@pytest.fixture(scope="module")
def law500():
    return xa.LawFactory(fa.arm_configs(500.0))


def test_bumpless_start_holds_gravity_without_a_kick():
    """Starting at q_home under gravity torque, the closed loop takes over without a kick; from the
    zero compensator history joint 2 (35 N m of gravity) is kicked into saturation."""
    q0 = fa.home_configuration()
    hold = lambda k, q, g: (g, q0)  # noqa: E731
    tr = xa.run_arm(xa.make_plant(), q0, 100, 0.002, fa.arm_law(500.0), hold)
    assert np.max(np.abs(tr.u[:, 1])) < 10.0
    # slow sag only: the sensor's position-dependent gain (8 % bow) biases the held torque
    assert np.max(np.abs(tr.q[:, :3] - tr.q[0, :3])) < 0.02
    cold = fa.PerJointServoLaw(fa.arm_configs(500.0), bumpless_start=False)
    tr_cold = xa.run_arm(xa.make_plant(), q0, 100, 0.002, cold, hold)
    assert np.max(np.abs(tr_cold.u[:, 1])) >= 9.99


def test_joint3_square_wave_on_the_arm_meets_fig9_thresholds(law500):
    half, amp = 0.25, 1.0  # the paper's half period: the slow link pole (f_l / I = 31 rad/s) needs it
    y, tr = xa.square_wave_run(2, amp, law500, 0.002, half_period_s=half, n_half=4)
    m = step_metrics(y, amp, half, 0.002)
    assert m.rise_s <= 0.01
    assert m.overshoot <= 0.30
    assert m.steady_state_error <= 0.02
    # the others held their gravity torque: the shoulder did not fall (it creeps up ~0.05 rad/s: the
    # sensor's 8 % gain bow reads 3 % low at q2 = 45 deg, so the servo delivers ~1 N m above g)
    assert np.max(np.abs(tr.q[:, 1] - tr.q[0, 1])) < 0.1
    assert tr.q[-1, 1] - tr.q[0, 1] > -0.01
    # open loop, the same 1 N m square wave does not get through the motor friction (Fig 9a)
    y_ol, _ = xa.square_wave_run(2, amp, None, 0.002, half_period_s=half, n_half=4)
    assert response_ratio(y_ol, amp, half, 0.002) < RESPONSE_FRACTION


def test_fig10_on_the_arm_joint3_beats_the_paper_and_the_open_loop(law500):
    with_tf, _ = xa.tracking_run(2, law500, 0.002, cycles=2)
    without, _ = xa.tracking_run(2, None, 0.002, cycles=2)
    assert with_tf.peak_error < xa.PAPER_FIG10_ERROR
    assert with_tf.peak_error < 0.5 * without.peak_error


def test_holding_the_arm_no_wrist_loop_chatters():
    """Issue 31: each joint's sensor sized to its joint (robot data) and joint 6 redesigned, the servo holds
    the arm's gravity torque at the graph's start posture with no joint at +-10 V after 0.4 s and joint 6's U
    std 1.2 V.  With Pfeffer's joint-3 sensor on every joint (the old robot data) joint 6 runs bang-bang
    (29 % of the periods at the limit, U std 7.3 V; bench/wrist_chatter.py)."""
    from robot_models import PUMA560_Q_TOOL_DOWN
    from sim_plant.plant import Plant, PlantConfig
    q0 = np.asarray(PUMA560_Q_TOOL_DOWN, dtype=float)
    tr = xa.run_arm(Plant(PlantConfig(seed=0)), q0, 600, 0.002, fa.arm_law(500.0),
                    lambda k, q, g: (g, q0), actuation_offset_s=0.0)
    u = tr.u[200:]
    assert np.max(np.abs(u)) < 9.99
    assert u[:, 5].std() < 2.5 and np.all(u[:, 3:5].std(axis=0) < 1.5)
    assert np.all(np.abs(tr.tau_meas - tr.tau_cmd)[200:, 3:].std(axis=0) < 0.03)    # N m

"""Fig 9 on the full PUMA through the graph: sim_plant (puma560) + torque_servo (robot puma560) + the
gravity square-wave commander, three processes in lockstep (experiments.pfeffer1989.fig9_arm_graph).

A short run (4 half periods of 0.25 s at 500 Hz) must meet the rig's Fig 9 targets on joint 3
(rise <= 0.01 s, overshoot <= 30 %, steady-state error <= 2 %), the other joints, commanded their
gravity torque, must hold within 0.1 rad of q_home (the sensor's gain bow lets the shoulder creep:
~0.05 rad after 1 s), and the run must equal the in-process full_arm loop with the graph's timing.
"""
import numpy as np
import pytest

from experiments.pfeffer1989.fig9_arm_graph import (AMPLITUDE, HALF_PERIOD, JOINT, PERIOD, GravitySquareWaveCommander,
                                                    arm_metrics, in_process, run_graph)
from experiments.pfeffer1989.full_arm import make_plant, run_arm
from robot_models import PUMA560_JOINTS
from torque_servo.full_arm import home_configuration

N_HALF = 4
HOLD_RAD = 0.1
"""Bound on |q - q_home| of joints 1-2 and 4-6 over the run [rad]."""


def test_arm_fig9_through_the_graph_meets_targets_and_equals_in_process(domain_id):
    tr, info = run_graph(N_HALF, domain_id=domain_id, timeout=45)
    n = N_HALF * round(HALF_PERIOD / PERIOD)
    assert tr.u.shape == (n, 6)
    m = arm_metrics(tr)
    assert m["rise_s"] <= 0.01, m
    assert m["overshoot"] <= 0.30, m
    assert m["steady_state_error"] <= 0.02, m
    assert max(m["others_drift_rad"].values()) <= HOLD_RAD, m
    # the commander sent g(q_k) + the square wave, the servo drove the joint: 3 N m swing on joint 3
    sq = tr.tau_cmd[:, JOINT] - tr.tau_gravity[:, JOINT]
    np.testing.assert_allclose(np.abs(sq), AMPLITUDE, rtol=0, atol=1e-9)
    others = [j for j in range(6) if j != JOINT]
    np.testing.assert_array_equal(tr.tau_cmd[:, others], tr.tau_gravity[:, others])
    # deterministic: the same numbers as full_arm.run_arm with sim_plant's timing (U from t_k on)
    ip = in_process(N_HALF, actuation_offset_s=0.0)
    np.testing.assert_array_equal(tr.tau_cmd, ip.tau_cmd)
    np.testing.assert_array_equal(tr.tau_meas, ip.tau_meas)
    np.testing.assert_array_equal(tr.u, ip.u)
    np.testing.assert_array_equal(tr.q, ip.q)
    assert not info["warnings"], info["warnings"][-20:]


def test_commander_gravity_offset_by_name_and_refuses_bad_samples(domain_id):
    with pytest.raises(ValueError, match="PUMA joints"):
        GravitySquareWaveCommander(["--ros-args", "-p", "joints:=[joint3]"])
    rev = list(reversed(PUMA560_JOINTS))
    node = GravitySquareWaveCommander(["--ros-args", "-p", f"joints:=[{','.join(rev)}]"])
    try:
        q = home_configuration() + np.array([0.1, -0.2, 0.3, 0.0, 0.1, 0.2])
        g = make_plant().gravity_torque(q)
        state = type("S", (), {"name": list(PUMA560_JOINTS[::-1]), "position": q[::-1].tolist()})()
        np.testing.assert_array_equal(node.offset(state), g[::-1])
        assert node.square_index == rev.index("joint3")
        with pytest.raises(ValueError):
            node.offset(type("S", (), {"name": list(PUMA560_JOINTS), "position": [np.nan] * 6})())
        with pytest.raises(ValueError, match="positions"):
            node.offset(type("S", (), {"name": ["joint1"], "position": [0.0]})())
    finally:
        node.destroy()


def test_run_arm_refuses_an_actuation_offset_outside_the_period():
    with pytest.raises(ValueError, match="actuation_offset_s"):
        run_arm(make_plant(), home_configuration(), 2, PERIOD, None, lambda k, q, g: (g, q),
                actuation_offset_s=PERIOD)

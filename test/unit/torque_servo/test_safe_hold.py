"""Safe hold (issue 17 item 2): the watchdog's safe_hold state in plant time, the blend's closed-form
end values, gamma_hold = g(q) - D q_dot against an independent oracle, the node's parameter checks,
and the arming gate."""
from collections import Counter
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from robot_models import PUMA560_QN, ToolParams, puma560
from robot_models.wrist_frames import WristFrames
from torque_servo.arming import ArmGate
from torque_servo.safe_hold import HOLD_DAMPING_RATE, GravityHold, default_damping, puma560_hold_model
from torque_servo.watchdog import GuardedServo, TorqueWatchdog, WatchdogConfig

T, RAMP, TIMEOUT = 0.002, 0.05, 3.0
G_HOLD = np.array([1.0, -2.0, 3.0])            # stand-in hold torque [N m] for the state machine


def _wd(hold=True, **kw) -> TorqueWatchdog:
    return TorqueWatchdog(WatchdogConfig(period_s=T, command_timeout_periods=TIMEOUT, sensor_timeout_s=0.01,
                                         ramp_time_s=RAMP, safe_hold=hold, state_timeout_s=0.01, **kw))


def _run(wd, k0, k1, cmd=True, sensor=True, states=True):
    out = []
    for k in range(k0, k1):
        t = k * T
        if cmd:
            wd.command_received(t)
        if sensor:
            wd.sensor_received(t)
        if states:
            wd.states_received(t)
        out.append((k, wd.update(t)))
    return out


def test_command_loss_blends_into_the_hold_in_the_stated_time_and_stays():
    wd = _wd()
    assert _run(wd, 0, 50)[-1][1].state == "ok"
    k_last = 49                                              # last command at t = 49 T
    out = dict(_run(wd, 50, 200, cmd=False))
    k_trip = k_last + int(TIMEOUT) + 1                       # first age > 3 T: 4 T after the last command
    assert all(out[k].state == "ok" and out[k].hold == 0.0 for k in range(50, k_trip))
    assert out[k_trip].state == "safe_hold" and out[k_trip].hold == 0.0 and out[k_trip].scale == 1.0
    assert out[k_trip].reason == "command stale"
    for k in range(k_trip, k_trip + 25):                     # linear: hold = (t - t_trip) / ramp_time
        assert out[k].hold == pytest.approx((k - k_trip) * T / RAMP, abs=1e-12)
    k_full = k_trip + int(round(RAMP / T))
    assert out[k_full].hold == 1.0 and out[k_full - 1].hold < 1.0
    assert (k_full - k_last) * T == pytest.approx((TIMEOUT + 1) * T + RAMP)     # the stated time
    assert all(out[k].state == "safe_hold" and out[k].hold == 1.0 and out[k].scale == 1.0
               for k in range(k_full, 200))                  # stays until a command comes


def test_fresh_command_leaves_the_hold_without_restart():
    wd = _wd()
    _run(wd, 0, 50)
    _run(wd, 50, 120, cmd=False)
    back = _run(wd, 120, 121)[0][1]
    assert back.state == "ok" and back.scale == 1.0 and back.hold == 0.0


def test_joint_states_stale_during_the_hold_ramp_to_zero():
    wd = _wd()
    _run(wd, 0, 50)
    _run(wd, 50, 100, cmd=False)                             # holding fully at k = 99
    out = dict(_run(wd, 100, 200, cmd=False, states=False))  # last joint state at 99 T
    k_ramp = 99 + int(round(0.01 / T)) + 1                   # first age > state_timeout (0.01 s)
    assert out[k_ramp - 1].state == "safe_hold"
    assert out[k_ramp].state == "ramping" and "joint states stale" in out[k_ramp].reason
    assert out[k_ramp].scale == 1.0
    k_zero = k_ramp + int(round(RAMP / T))
    assert out[k_zero].scale == 0.0 and out[k_zero].state == "stopped" and out[k_zero - 1].scale > 0.0
    assert out[k_zero - 1].scale == pytest.approx(T / RAMP)


def test_stale_joint_states_at_the_trip_or_no_hold_ramp_as_before():
    for wd, states in ((_wd(), False), (_wd(hold=False), True)):   # hold on, no joint state ever; hold off
        assert _run(wd, 0, 50, states=states)[-1][1].state == "ok"      # commands do not need joint states
        out = dict(_run(wd, 50, 150, cmd=False, states=states))
        assert all(s.state != "safe_hold" and s.hold == 0.0 for s in out.values())
        assert out[53].state == "ramping" and out[53 + 25].state == "stopped"


def test_stale_sensor_during_the_hold_ramps():
    wd = _wd()
    _run(wd, 0, 50)
    _run(wd, 50, 100, cmd=False)
    out = dict(_run(wd, 100, 160, cmd=False, sensor=False))
    first = next(k for k in sorted(out) if out[k].state != "safe_hold")
    assert out[first].state == "ramping" and out[first].sensor_stale
    assert out[159].state == "stopped"


class _EchoLaw:
    """A servo law whose output is its torque input (so the blend is seen exactly)."""

    def __init__(self):
        self.resets, self.cons = 0, None

    def reset(self):
        self.resets += 1

    def __call__(self, tau, tau_m, cons, w):
        self.cons = np.asarray(cons).copy()
        return np.asarray(tau, dtype=float).copy()


def test_guarded_servo_blend_end_values():
    law, wd = _EchoLaw(), _wd()
    q, qd = np.array([0.1, 0.2, 0.3]), np.array([0.5, -1.0, 2.0])
    hold = SimpleNamespace(calls=[])
    damping = np.array([2.0, 3.0, 4.0])

    def hold_fn(q_, qd_):
        hold.calls.append((q_.copy(), qd_.copy()))
        return G_HOLD - damping * qd_

    servo = GuardedServo(law, wd, 3, hold=hold_fn)
    tau_last, cons = np.array([10.0, 20.0, -30.0]), np.array([True, False, True])
    js = (np.zeros(3), q, qd)
    outs = []
    for k in range(0, 150):
        if k < 50:
            wd.command_received(k * T)
        wd.sensor_received(k * T)
        wd.states_received(k * T)
        outs.append(servo(k * T, tau_last, cons, np.zeros(3), js))
    gamma = G_HOLD - damping * qd
    k_trip = 49 + 4
    np.testing.assert_array_equal(outs[49], tau_last)                  # ok: the command itself
    np.testing.assert_allclose(outs[k_trip], tau_last, atol=1e-12)      # blend starts at the last command
    np.testing.assert_allclose(outs[k_trip + 10], 0.6 * tau_last + 0.4 * gamma, atol=1e-12)
    np.testing.assert_array_equal(outs[k_trip + 25], gamma)             # ends exactly on the hold
    np.testing.assert_array_equal(outs[-1], gamma)
    assert servo.state == "safe_hold" and not law.cons.any()            # free compensators in the hold
    np.testing.assert_array_equal(hold.calls[-1][1], qd)
    # joint states stop: ramp the last hold torque down to exactly 0
    for k in range(150, 200):
        wd.sensor_received(k * T)
        outs.append(servo(k * T, tau_last, cons, np.zeros(3), None))
    k_ramp = 149 + 6
    np.testing.assert_allclose(outs[k_ramp + 5], 0.8 * gamma, atol=1e-12)
    assert servo.state == "stopped" and not outs[-1].any() and law.resets >= 1


def test_guarded_servo_needs_a_hold_for_safe_hold():
    with pytest.raises(ValueError, match="GravityHold"):
        GuardedServo(_EchoLaw(), _wd(), 3)


@pytest.mark.parametrize("tool", [True, False])
def test_gravity_is_the_gradient_of_the_potential_energy(tool):
    """Oracle independent of pin.computeGeneralizedGravity: g_j = dV/dq_j by central differences of
    V(q) = sum m_i g z_com_i(q) (pin.computePotentialEnergy, a forward-kinematics path)."""
    hold = GravityHold.puma560(tool=tool, damping=np.zeros(6))
    model, data = hold.model, hold.model.createData()
    rng = np.random.default_rng(3)
    for q in [PUMA560_QN, np.array([0.0, 0.7854, -3.1416, 0.0, -0.7854, 0.0]), rng.uniform(-2, 2, 6)]:
        h, grad = 1e-6, np.zeros(6)
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            grad[j] = (pin.computePotentialEnergy(model, data, q + e)
                       - pin.computePotentialEnergy(model, data, q - e)) / (2 * h)
        np.testing.assert_allclose(hold(q, np.zeros(6)), grad, atol=1e-5)


def test_tool_adds_its_weight_moment():
    """g with the tool minus g without = the tool weight's torque m_e g_vec at its COM (l_e along sensor z):
    tau_j = (p_com - p_axis_j) x (m_e g_vec) . z_j, by finite differences of m_e g z_com(q) (WristFrames)."""
    tp = ToolParams()
    frames = WristFrames(puma560(with_motor_inertia=False))
    with_t, without = GravityHold.puma560(True, np.zeros(6)), GravityHold.puma560(False, np.zeros(6))
    q = np.array([0.3, 0.7854, -2.5, 0.4, -0.7854, 0.2])

    def v_tool(q_):
        r, p = frames.sensor_pose(q_)
        return -tp.mass * float(frames.gravity @ (p + tp.com_offset * r[:, 2]))
    h = 1e-6
    grad = np.array([(v_tool(q + h * e) - v_tool(q - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(with_t.gravity(q) - without.gravity(q), grad, atol=1e-6)
    assert abs(grad[4]) > 0.05                                  # the wrist does carry the tool


def test_default_damping_and_hold_torque():
    rotors = puma560(with_motor_inertia=True)
    m = pin.crba(rotors.model, rotors.model.createData(), PUMA560_QN)
    hold = GravityHold.puma560(tool=False)
    np.testing.assert_allclose(hold.damping, HOLD_DAMPING_RATE * np.diag(m), rtol=1e-12)
    assert np.all(hold.damping > 1.0)                           # the wrist too: rotors included
    np.testing.assert_allclose(default_damping(puma560_hold_model(False), rate=0.0), 0.0)
    qd = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -1.0])
    np.testing.assert_allclose(hold(PUMA560_QN, qd), hold.gravity(PUMA560_QN) - hold.damping * qd, rtol=1e-12)
    with pytest.raises(ValueError):
        hold(PUMA560_QN, [np.nan] * 6)
    with pytest.raises(ValueError):
        GravityHold(hold.model, [-1.0] * 6)
    with pytest.raises(ValueError):
        hold([0.0] * 5, [0.0] * 6)


@pytest.mark.parametrize("over,needle", [
    ({"stale_command_action": "gravity_hold"}, "needs robot 'puma560'"),
    ({"robot": "puma560", "joints": [f"joint{i}" for i in range(1, 7)], "hold_damping": [1.0, 2.0]},
     "hold_damping: 2 values for 6 joints"),
])
def test_parameter_checks(over, needle):
    from torque_servo.build import CHECKS
    from torque_servo.node import SCHEMA
    values = {d.name: d.default for d in SCHEMA.decls}
    values.update(over)
    errors = [e for e in (c.test(SimpleNamespace(**values)) for c in CHECKS) if e]
    assert any(needle in e for e in errors), errors


def test_auto_is_the_hold_for_the_puma_and_zero_for_the_rig():
    from torque_servo.build import safe_hold_on
    assert safe_hold_on(SimpleNamespace(stale_command_action="auto", robot="puma560"))
    assert not safe_hold_on(SimpleNamespace(stale_command_action="auto", robot="rig"))
    assert not safe_hold_on(SimpleNamespace(stale_command_action="zero", robot="puma560"))


class _Diag:
    def __init__(self):
        self.counters = Counter()

    def count(self, key, n=1):
        self.counters[key] += n


def test_arm_gate_with_a_token():
    diag, logs, changes = _Diag(), [], []
    gate = ArmGate("s3cret", diag, logs.append, lambda: changes.append(gate.armed))
    assert not gate.armed and gate.token_required
    ok, msg = gate.set_bool(True)
    assert not ok and "arm_with_token" in msg and not gate.armed
    assert gate.with_token("wrong") == (False, "refused: wrong token")
    assert gate.with_token("") == (False, "refused: wrong token")
    assert diag.counters["rejected_arm_token"] == 2 and not gate.armed
    assert len(logs) == 2 and "wrong token (2 refused so far)" in logs[-1]
    assert not any("s3cret" in line or "wrong" in line.split("token")[-1] for line in logs)   # never echoed
    assert gate.with_token("s3cret") == (True, "armed") and gate.armed and changes == [True]
    assert gate.set_bool(False) == "disarmed: 0 V" and not gate.armed
    assert gate.set_bool(True)[0] is False


def test_arm_gate_without_a_token_is_todays_arm():
    diag = _Diag()
    gate = ArmGate("", diag, lambda s: None, lambda: None)
    assert gate.armed and gate.set_bool(False) == "disarmed: 0 V" and gate.set_bool(True) == "armed"
    assert gate.with_token("anything")[0] and diag.counters["rejected_arm_token"] == 0


def test_joint_states_input_positions_optional():
    from force_graph.joints import JointOrder
    from torque_servo.build import JointStates
    diag = _Diag()
    js_in = JointStates(JointOrder(["joint1", "joint2"], diag, "rejected_states"), np.array([10.0, 20.0]), True)
    msg = SimpleNamespace(name=["joint2", "joint1"], position=[0.2, 0.1], velocity=[2.0, 1.0])
    w, q, qd = js_in.take(msg)
    np.testing.assert_array_equal(w, [10.0, 40.0])
    np.testing.assert_array_equal(q, [0.1, 0.2])
    np.testing.assert_array_equal(qd, [1.0, 2.0])
    assert JointStates.for_hold((w, q, qd))
    no_pos = js_in.take(SimpleNamespace(name=["joint1", "joint2"], position=[], velocity=[1.0, 2.0]))
    assert no_pos[1] is None and not JointStates.for_hold(no_pos) and not JointStates.for_hold(None)
    bad = js_in.take(SimpleNamespace(name=["joint1", "joint2"], position=[np.nan, 0.0], velocity=[1.0, 2.0]))
    assert bad[1] is None and sum(diag.counters.values()) >= 1                    # counted, velocity kept
    assert js_in.take(SimpleNamespace(name=["joint1"], position=[0.0], velocity=[1.0])) is None

"""torque_servo node as a real process against a probe that plays plant and commander.

Lockstep (exact, plant time): one answer per sensor sample with its stamp, refused commands never
reach the amplifier (the answers equal the pure law fed the last good command), the watchdog ramps
to exactly 0 V within its stated time.  Realtime: the watchdog trips on stopped commands and on a
stale sensor within the stated time plus scheduling slack, reported as WARN in /diagnostics.
"""
import math

import numpy as np
import pytest

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node
from torque_servo.presets import redesigned_config
from torque_servo.servo_law import TorqueServoLaw
from torque_servo.watchdog import WatchdogConfig
from fixtures.graph_probe import diagnostics as _diagnostics

T_NS = 2_000_000
JOINTS = ["joint1", "joint2"]
G_S = 0.159
RAMP = 0.02
SILENT_PERIOD_WAIT_S = 0.5
"""How long a sim-time period without a sensor sample waits for an answer that may not come [s] (an
answer later than this would count for the next period: 2 ms of sim time on the stated bound)."""


class LockstepProbe:
    """Plant + commander for a lockstep servo in ``ns``: sample k is sent after answer k-1 arrived;
    ``plan(k)`` gives (names, torques, constrained) of the command sent before sample k, or None."""

    def __init__(self, probe: Node, ns: str, plan, n: int):
        self.plan, self.n, self.sent, self.answers = plan, n, 0, []
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", f"{ns}/actuator_command",
                                  self.answers.append)
        self.cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", f"{ns}/joint_torque_command")
        self.raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", f"{ns}/joint_torque_sensors/raw")

    @staticmethod
    def tau_measured(k: int) -> np.ndarray:
        return np.array([0.3 * math.sin(0.1 * k), -0.2 + 0.01 * k])

    def pump(self) -> bool:
        if self.sent < self.n and len(self.answers) == self.sent and self.raw.matched_count and self.cmd.matched_count:
            k, step = self.sent, self.plan(self.sent)
            if step is not None:
                names, tau, cons = step
                m = self.cmd.msg_type(name=list(names), torque=list(tau), constrained=list(cons))
                ns_to_stamp(k * T_NS, m.header.stamp)
                self.cmd.publish(m)
            m = self.raw.msg_type(name=JOINTS, voltage=(G_S * self.tau_measured(k)).tolist())
            ns_to_stamp(k * T_NS, m.header.stamp)
            self.raw.publish(m)
            self.sent += 1
        return len(self.answers) >= self.n


GOOD = [([1.0, -0.5], [False, False]), ([0.5, 0.8], [True, False]), ([-1.0, 0.2], [False, True])]
BAD = [  # (names, torques, constrained, counter)
    (JOINTS, [math.nan, 0.0], [False, False], "rejected_nonfinite"),
    (JOINTS, [0.0, math.inf], [False, False], "rejected_nonfinite"),
    (JOINTS, [1.0], [False], "rejected_length"),
    (["joint1"], [1.0, 2.0], [False, False], "rejected_length"),
    (JOINTS, [1.0, 2.0], [True], "rejected_length"),
    (["joint1", "joint9"], [1.0, 2.0], [False, False], "rejected_names"),
    (["joint1", "joint1"], [1.0, 2.0], [False, False], "rejected_names"),
]
N_CMD, N_TAIL = 60, 30                                 # commanded samples, then silence


def _plan(k: int):
    """Good commands (names reversed every third), a bad one at every odd k (never 3 in a row)."""
    if k >= N_CMD:
        return None
    if k % 2 == 1:
        names, tau, cons, _ = BAD[(k // 2) % len(BAD)]
        return names, tau, cons
    tau, cons = GOOD[(k // 2) % len(GOOD)]
    if k % 3 == 0:
        return JOINTS[::-1], tau[::-1], cons[::-1]
    return JOINTS, tau, cons


def test_lockstep_stamps_bad_commands_and_watchdog_ramp(graph, domain_id):
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        lp = LockstepProbe(probe, "/ls", _plan, N_CMD + N_TAIL)
        servo = graph.start("torque_servo", namespace="/ls", params={
            "mode": "lockstep", "joints": JOINTS, "ramp_time": RAMP, "lockstep_command_wait": 0.3,
            "diagnostics_period": 0.1})
        probe.spin(until=lp.pump, timeout=40)
        graph.check_alive()
        assert lp.pump(), f"{len(lp.answers)} answers\n" + "\n".join(graph.lines[-20:])
        want = lambda: diag.get("/ls/torque_servo", {}).get("commands_published") == str(lp.n)
        probe.spin(until=want, timeout=5)
        d = diag["/ls/torque_servo"]

    # one answer per sample, stamped with the sample's stamp, in order
    assert [stamp_to_ns(a.header.stamp) for a in lp.answers] == [k * T_NS for k in range(lp.n)]
    assert [a.sequence for a in lp.answers] == list(range(lp.n))
    assert all(a.name == JOINTS for a in lp.answers)
    u = np.array([a.voltage for a in lp.answers])
    assert np.all(np.isfinite(u))

    # refused commands never reach the amplifier: the answers are the pure law fed the last good command
    law = TorqueServoLaw(redesigned_config(500.0), 2)
    tau, cons = np.zeros(2), np.zeros(2, dtype=bool)
    for k in range(N_CMD):
        if k % 2 == 0:
            tau, cons = np.array(GOOD[(k // 2) % len(GOOD)][0]), np.array(GOOD[(k // 2) % len(GOOD)][1])
        np.testing.assert_allclose(u[k], law(tau, lp.tau_measured(k), cons), rtol=1e-12, atol=1e-12)
    counts = {key: 0 for _, _, _, key in BAD}
    for k in range(1, N_CMD, 2):
        counts[BAD[(k // 2) % len(BAD)][3]] += 1
    for key, n in counts.items():
        assert int(d[key]) == n, (key, d)

    # watchdog: last command at t_c; U is exactly 0 no later than t_c + (3 + 1) T + ramp, not before 3 T
    t_c = (N_CMD - 2) * T_NS
    bound = t_c + int(4 * T_NS + RAMP * 1e9)
    zero = [k for k in range(N_CMD, lp.n) if not np.any(u[k])]
    assert zero and zero[0] * T_NS <= bound and zero == list(range(zero[0], lp.n)), zero
    assert np.all(np.abs(u[N_CMD - 2: (t_c + 3 * T_NS) // T_NS + 1]).sum(axis=1) > 0)
    assert int(d["watchdog_trips"]) == 1 and d["watchdog"] == "stopped"
    assert d["level"] == 1 and "command stale" in d["message"]          # WARN, with the reason
    assert int(d["lockstep_wait_timeouts"]) == 1                          # waited once, then degraded
    assert any("watchdog: command stale" in line for line in servo.lines)


def test_realtime_watchdog_stated_times_in_sim_time(graph, domain_id):
    """The realtime servo on sim time (a probe drives /clock one period at a time): U is exactly 0
    within the stated time after commands stop ((timeout + 1) T + ramp) and after the sensor stops
    (sensor_timeout + T + ramp), ramping (not jumping) before; it recovers on the next command."""
    rate, T = 500.0, 0.002
    cmd_timeout, sensor_timeout = 5.0, 0.02
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        got = []                                            # (probe step k when the answer came, volts)
        step = {"k": 0}
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/st/actuator_command",
                                  lambda m: got.append((step["k"], list(m.voltage))))
        cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/st/joint_torque_command")
        raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "/st/joint_torque_sensors/raw")
        clock = probe.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK)
        graph.start("torque_servo", namespace="/st", params={
            "mode": "realtime", "use_sim_time": True, "rate": rate, "ramp_time": RAMP, "diagnostics_period": 0.1,
            "command_timeout": cmd_timeout, "sensor_timeout": sensor_timeout})
        probe.spin(until=lambda: cmd.matched_count and raw.matched_count and clock.matched_count, timeout=10)

        def advance(k: int, with_cmd: bool, with_sensor: bool) -> None:
            """One period of sim time; wait for the servo's answer to it.  Without sensor samples the
            watchdog looks only every WATCHDOG_LOOK_S (every other period, and not until sensor_timeout
            after the last sample), so most periods get no answer: those waits are kept short."""
            step["k"] = k
            if with_cmd:
                m = cmd.msg_type(name=["joint3"], torque=[1.0], constrained=[True])
                ns_to_stamp(k * T_NS, m.header.stamp)
                cmd.publish(m)
            if with_sensor:
                m = raw.msg_type(name=["joint3"], voltage=[G_S * 0.5])
                ns_to_stamp(k * T_NS, m.header.stamp)
                raw.publish(m)
            c = clock.msg_type()
            ns_to_stamp(k * T_NS, c.clock)
            n = len(got)
            clock.publish(c)
            probe.spin(until=lambda: len(got) > n, timeout=2.0 if with_sensor else SILENT_PERIOD_WAIT_S)

        k = 0
        for _ in range(60):                                 # running: U != 0
            k += 1
            advance(k, True, True)
        assert got and any(got[-1][1]), got[-3:]
        k_cmd = k
        for _ in range(60):                                 # commands stop
            k += 1
            advance(k, False, True)
        zero_cmd = next(kk for kk, v in got if kk > k_cmd and not any(v))
        ramp_cmd = [v for kk, v in got if k_cmd < kk < zero_cmd]
        for _ in range(5):                                  # commands return: recovers
            k += 1
            advance(k, True, True)
        assert any(got[-1][1])
        k_sensor = k
        for _ in range(60):                                 # the sensor stops
            k += 1
            advance(k, True, False)
        zero_sensor = next(kk for kk, v in got if kk > k_sensor and not any(v))
        ramp_sensor = [v for kk, v in got if k_sensor < kk < zero_sensor]
        probe.spin(until=lambda: "sensor stale" in diag.get("/st/torque_servo", {}).get("message", ""), timeout=5)
        d = diag["/st/torque_servo"]
    stated_cmd = (cmd_timeout + 1) * T + RAMP
    stated_sensor = sensor_timeout + T + RAMP
    assert cmd_timeout * T <= (zero_cmd - k_cmd) * T <= stated_cmd + T + 1e-9, (zero_cmd - k_cmd)
    assert sensor_timeout <= (zero_sensor - k_sensor) * T <= stated_sensor + T + 1e-9, (zero_sensor - k_sensor)
    assert any(any(v) for v in ramp_cmd) and any(any(v) for v in ramp_sensor)      # ramps, no jump to 0
    assert d["level"] == 1 and int(d["watchdog_trips"]) == 2, d


@pytest.mark.timing
def test_realtime_watchdog_commands_and_sensor_stop(graph, domain_id):
    rate = 500.0
    wd = WatchdogConfig(period_s=1 / rate, command_timeout_periods=5.0, sensor_timeout_s=0.02, ramp_time_s=RAMP)
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        got = []                                            # (monotonic receive time, volts)
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/rt/actuator_command",
                                  lambda m: got.append((probe.clock.now(), list(m.voltage),
                                                        stamp_to_ns(m.header.stamp))))
        cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/rt/joint_torque_command")
        raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "/rt/joint_torque_sensors/raw")
        phase = {"cmd": True, "sensor": True, "k": 0, "t_cmd": None, "t_sensor": None}

        def tick():
            k = phase["k"] = phase["k"] + 1
            if phase["cmd"]:
                m = cmd.msg_type(name=["joint3"], torque=[1.0], constrained=[True])
                ns_to_stamp(k * T_NS, m.header.stamp)
                cmd.publish(m)
                phase["t_cmd"] = probe.clock.now()
            if phase["sensor"]:
                m = raw.msg_type(name=["joint3"], voltage=[G_S * 0.5])
                ns_to_stamp(k * T_NS, m.header.stamp)
                raw.publish(m)
                phase["t_sensor"] = probe.clock.now()
        probe.create_timer(1 / rate, tick)
        graph.start("torque_servo", namespace="/rt", params={
            "mode": "realtime", "rate": rate, "ramp_time": RAMP, "diagnostics_period": 0.2,
            "command_timeout": wd.command_timeout_periods, "sensor_timeout": wd.sensor_timeout_s})
        nonzero = lambda: len(got) > 200 and any(got[-1][1])
        probe.spin(until=nonzero, timeout=30)
        graph.check_alive()
        assert nonzero(), got[-3:]
        probe.spin(until=lambda: "/rt/torque_servo" in diag and diag["/rt/torque_servo"]["watchdog"] == "ok", timeout=5)
        d_ok = dict(diag["/rt/torque_servo"])

        def stop_and_time(key: str, stated: float) -> float:
            phase[key] = False
            probe.spin(until=lambda: not any(got[-1][1]), timeout=5)
            t_stop = phase["t_" + key]
            first_zero = next(t for t, v, _ in got if t > t_stop and not any(v))
            assert first_zero - t_stop <= stated + 0.15, (key, first_zero - t_stop)   # slack: scheduling
            assert any(any(v) for t, v, _ in got if first_zero > t > t_stop), key           # ramps, no jump
            return first_zero - t_stop

        stop_and_time("cmd", (wd.command_timeout_periods + 1) * wd.period_s + RAMP)
        probe.spin(until=lambda: diag["/rt/torque_servo"]["watchdog"] == "stopped", timeout=5)
        d_stop = dict(diag["/rt/torque_servo"])
        phase["cmd"] = True                                 # recovers on the next valid command
        probe.spin(until=lambda: any(got[-1][1]), timeout=5)
        assert any(got[-1][1])
        stop_and_time("sensor", wd.sensor_timeout_s + wd.period_s + RAMP)
        probe.spin(until=lambda: "sensor stale" in diag["/rt/torque_servo"]["message"], timeout=5)
        d_sensor = dict(diag["/rt/torque_servo"])

    assert d_ok["level"] == 0 and float(d_ok["rate_achieved_hz"]) > 0.5 * rate, d_ok
    assert float(d_ok["latency_p50_s"]) < 0.02
    assert d_stop["level"] == 1 and "command stale" in d_stop["message"], d_stop
    assert d_sensor["level"] == 1 and int(d_sensor["watchdog_trips"]) >= 2, d_sensor

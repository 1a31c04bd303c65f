"""torque_servo against hostile input (issue 10 items 4-6), real process, lockstep (exact):

- a refused command with a far-future stamp (NaN stamped 2^31-1 s, wrong length stamped 1000 s) and a
  valid command stamped 1000 s change no state: later samples still wait for their own command;
- a sensor voltage of 1e308 is refused like NaN (counted, no callback error); tau_d = 1e30 saturates
  the amplifier command at +u_max instead of cancelling to 0 V;
- a second writer on joint_torque_command is ignored and counted; the first writer drives.
"""
import math

import numpy as np

from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node
from torque_servo.presets import redesigned_config
from torque_servo.servo_law import TorqueServoLaw
from fixtures.graph_probe import diagnostics as _diagnostics

T_NS = 2_000_000
JOINTS = ["joint1", "joint2"]
G_S = 0.159
N = 30


def _tau(k: int) -> list[float]:
    return [0.5 * math.sin(0.3 * k), 0.2 + 0.01 * k]


def _tau_meas(k: int) -> np.ndarray:
    return np.array([0.1 * math.cos(0.2 * k), -0.1])


class DelayedCommandProbe:
    """Sample k first, then (``delay_s`` of probe spinning later) the command for k, then extras."""

    def __init__(self, probe: Node, ns: str, extras: dict, delay_s: float = 0.03):
        self.probe, self.extras, self.delay_s, self.answers, self.k = probe, extras, delay_s, [], 0
        self.intruder = None                               # optional: a foreign writer's send, per sample
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", f"{ns}/actuator_command", self.answers.append)
        self.cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", f"{ns}/joint_torque_command")
        self.raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", f"{ns}/joint_torque_sensors/raw")

    def command(self, stamp_ns: int, tau, names=JOINTS) -> None:
        m = self.cmd.msg_type(name=list(names), torque=list(tau), constrained=[False] * len(tau))
        ns_to_stamp(stamp_ns, m.header.stamp)
        self.cmd.publish(m)

    def run(self, n: int, timeout: float = 30.0) -> None:
        self.probe.spin(until=lambda: self.raw.matched_count and self.cmd.matched_count, timeout=10)
        for k in range(n):
            m = self.raw.msg_type(name=JOINTS, voltage=(G_S * _tau_meas(k)).tolist())
            ns_to_stamp(k * T_NS, m.header.stamp)
            self.raw.publish(m)
            self.probe.spin(timeout=self.delay_s)          # the servo must wait for command k, not answer now
            for stamp, tau, names in self.extras.get(k, ()):
                self.command(stamp, tau, names)
            if self.intruder is not None:
                self.intruder(k)
            self.command(k * T_NS, _tau(k))
            self.probe.spin(until=lambda: len(self.answers) > k, timeout=timeout)
            assert len(self.answers) > k, f"no answer for sample {k}"


def test_far_future_and_refused_commands_do_not_poison_lockstep(graph, domain_id):
    extras = {5: [((2**31 - 1) * 10**9, [math.nan, 0.0], JOINTS)],     # refused, far future
              8: [(1000 * 10**9, [1.0], JOINTS)],                      # wrong length, 1000 s
              11: [(1000 * 10**9, [3.0, 3.0], JOINTS)]}                # valid but answers no sample
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        p = DelayedCommandProbe(probe, "/d", extras)
        graph.start("torque_servo", namespace="/d", params={
            "mode": "lockstep", "joints": JOINTS, "lockstep_command_wait": 5.0, "diagnostics_period": 0.1})
        p.run(N)
        probe.spin(until=lambda: diag.get("/d/torque_servo", {}).get("commands_published") == str(N), timeout=5)
        d = diag["/d/torque_servo"]
    assert [stamp_to_ns(a.header.stamp) for a in p.answers] == [k * T_NS for k in range(N)]
    law = TorqueServoLaw(redesigned_config(500.0), 2)       # every answer used the command of its own sample
    for k, a in enumerate(p.answers):
        np.testing.assert_allclose(a.voltage, law(np.array(_tau(k)), _tau_meas(k)), rtol=1e-12, atol=1e-12)
    assert int(d["lockstep_wait_timeouts"]) == 0
    assert int(d["rejected_stamp"]) == 3, d                 # all three future stamps refused before validation


def test_absurd_values_refused_or_saturated(graph, domain_id):
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        answers = []
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/a/actuator_command", answers.append)
        cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/a/joint_torque_command")
        raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "/a/joint_torque_sensors/raw")
        servo = graph.start("torque_servo", namespace="/a", params={
            "mode": "lockstep", "joints": JOINTS, "lockstep_command_wait": 5.0, "diagnostics_period": 0.1})
        probe.spin(until=lambda: raw.matched_count and cmd.matched_count, timeout=10)

        def send(k, volts, tau):
            c = cmd.msg_type(name=JOINTS, torque=tau, constrained=[False, False])
            ns_to_stamp(k * T_NS, c.header.stamp)
            cmd.publish(c)
            m = raw.msg_type(name=JOINTS, voltage=volts)
            ns_to_stamp(k * T_NS, m.header.stamp)
            raw.publish(m)
        send(0, [1e308, 0.0], [0.0, 0.0])                  # refused sensor sample: no answer for it
        send(1, [0.0, 0.0], [1e30, -1e30])                 # absurd torque: saturates
        probe.spin(until=lambda: len(answers) >= 1 and "rejected_sensor" in diag.get("/a/torque_servo", {}),
                   timeout=10)
        probe.spin(until=lambda: diag.get("/a/torque_servo", {}).get("commands_published") == "1", timeout=5)
        d = diag["/a/torque_servo"]
    assert len(answers) == 1 and stamp_to_ns(answers[0].header.stamp) == T_NS
    u_max = redesigned_config(500.0).u_max
    assert answers[0].voltage[0] == u_max and answers[0].voltage[1] == -u_max
    assert int(d["rejected_sensor"]) == 1 and int(d["rejected_sensor_range"]) == 1
    assert int(d.get("callback_errors", 0)) == 0
    assert not any("overflow" in line.lower() or "Traceback" in line for line in servo.lines)


def test_second_writer_is_ignored_and_counted(graph, domain_id):
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe, \
            Node("intruder", domain_id=domain_id, install_signal_handlers=False) as intruder:
        diag = _diagnostics(probe)
        p = DelayedCommandProbe(probe, "/w", {})
        servo = graph.start("torque_servo", namespace="/w", params={
            "mode": "lockstep", "joints": JOINTS, "lockstep_command_wait": 5.0, "diagnostics_period": 0.1})
        probe.spin(until=lambda: p.cmd.matched_count, timeout=10)
        p.command(0, _tau(0))                              # the probe writes first: it is followed
        probe.spin(until=lambda: any("following command source" in line for line in servo.lines), timeout=10)
        bad = intruder.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/w/joint_torque_command")
        intruder.spin(until=lambda: bad.matched_count, timeout=10)

        def intrude(k):                                    # one foreign command per sample, before the probe's
            m = bad.msg_type(name=JOINTS, torque=[9.0, 9.0], constrained=[False, False])
            ns_to_stamp(k * T_NS, m.header.stamp)
            bad.publish(m)
        p.intruder = intrude
        p.run(N)
        want = lambda: int(diag.get("/w/torque_servo", {}).get("foreign_commands", 0)) == N
        probe.spin(until=want, timeout=10)
        d = diag["/w/torque_servo"]
    law = TorqueServoLaw(redesigned_config(500.0), 2)
    for k, a in enumerate(p.answers):
        np.testing.assert_allclose(a.voltage, law(np.array(_tau(k)), _tau_meas(k)), rtol=1e-12, atol=1e-12,
                                   err_msg=f"sample {k}\n" + "\n".join(servo.lines[-12:]))
    assert int(d["foreign_commands"]) == N and d["command_writers"] == "2"
    assert any("2 writers on /w/joint_torque_command" in line for line in servo.lines)

"""torque_servo node: the joint-torque inner loop of Pfeffer, Khatib & Hake 1989 (Sec. IV) on the graph.

In: joint_torque_command (gamma_d [N m], one writer), joint_torque_sensors/raw (V_s [V], gamma = V_s / g_s,
eq 18), joint_states (motor speed for friction compensation, q for the safe hold).  Out: actuator_command
(U [V], eq 17, stamped with the sensor sample it answers).  A ControlLoop triggered by each sensor sample
(realtime: at once, as an ADC's interrupt; lockstep: once its joint state and a command stamped >= t_k are
in).  The watchdog (torque_servo.watchdog), the safe hold (safe_hold), arming (arming) and the command
input (command_input) say what happens to stale, foreign or refused input: counted, never a crash.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from force_graph.authority import CommandAuthority
from force_graph.clock import stamp_to_ns
from force_graph.control_loop import ControlLoop, Side
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import load_schema
from force_graph.startup import announce
from torque_servo.build import CHECKS, SENSOR_RANGE_V, WATCHDOG_LOOK_S, JointStates, build, status, watchdog_log
from torque_servo.command_input import TorqueCommand
from torque_servo.limits import CommandLimiter
from torque_servo.ports import ActuatorOutput, arm_gate

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=CHECKS)


class TorqueServoNode(Node):
    """Joint-torque servo (Pfeffer et al. 1989): JointTorqueCommand + torque sensors -> ActuatorCommand."""

    def __init__(self, args=None):
        super().__init__("torque_servo", args=args)
        p = self.declare_parameters(SCHEMA)
        self.loop = ControlLoop(self, p.mode, self._step, trigger="sample", wait_s=p.lockstep_command_wait,
                                idle=self._silent, idle_period=max(1.0 / p.rate, WATCHDOG_LOOK_S))
        self.joints, sensor_order, state_order = (       # commands: rejected_*, sensors, states
            JointOrder(p.joints, self.diagnostics, key) for key in ("rejected", "rejected_sensor", "rejected_states"))
        b = build(p, watchdog_log(self.get_logger(), self.diagnostics, p.ramp_time))   # law, g_s, N, watchdog
        self.wd, self.servo, self.law, self.gear, self._last = b.wd, b.servo, b.law, b.gear, None
        self.command = TorqueCommand(self.loop, self.joints, CommandLimiter(p.torque_limit, p.torque_rate_limit, b.n),
                                     b.wd, self.diagnostics, self.get_logger().warn, b.future_ns)
        cmd_sub = self.loop.input("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command", self.command.take)
        self.command.admit = (authority := CommandAuthority(self, cmd_sub, p.command_source)).admit
        self.authority, self.arming = authority, arm_gate(self, p.arm_token, b.law.reset)
        self.loop.input("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw",
                        lambda m: self._on_sensor(m, sensor_order, b.g_s))
        js_in = JointStates(state_order, b.gear, b.hold is not None)   # (N q_dot, q, q_dot) per sample
        states = self.loop.input("sensor_msgs/msg/JointState", "joint_states",  # realtime: the newest, at a sample
                                 lambda m: self.js.put(stamp_to_ns(m.header.stamp), js_in.take(m)), latest=True)
        self.js = Side(self.loop, "joint_states", lambda: states.sources)
        if p.lockstep_command_wait > 0:
            self.loop.need("command", lambda s, _: self.command.seen >= s, degrade=True)
        # the writer last: a lockstep plant that sees it has (very likely) matched our readers already
        self.out = ActuatorOutput(self, self.joints.names, self.arming, self.loop)
        self.diagnostics.count("rejected_sensor", 0)
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        self.loop.start()   # realtime: the sensor watchdog's look (samples drive the law); lockstep: timeouts
        announce(self, f"mode {p.mode}, {p.rate:g} Hz, {p.robot} ({p.preset}), stale command -> {b.stale}"
                 + ("" if self.arming.armed else ", DISARMED until ~/arm_with_token"), "commands and sensor samples")

    def _on_sensor(self, msg, order: JointOrder, g_s) -> None:
        volts = order.take(msg.name, msg.voltage, limit=SENSOR_RANGE_V)
        if volts is None:
            return self.diagnostics.count("rejected_sensor")
        self.loop.sample(stamp_to_ns(msg.header.stamp), (volts / g_s, int(msg.sample_info.source_timestamp)))

    def _step(self, s: int, t: float, item) -> None:   # eq. (17) on sensor sample t_k = s [ns] at loop time t [s]
        tau_m, src = item
        self.wd.sensor_received(t)
        self._last = (s, tau_m, t)
        self.loop.idle_after(self.wd.config.sensor_timeout_s)   # the watchdog looks only at a silence
        self.out.publish(s, self._servo(s, t, tau_m), src)

    def _silent(self, t: float) -> None:
        """Realtime, no sample for sensor_timeout: the watchdog ramps."""
        if self._last is not None and t - self._last[2] > self.wd.config.sensor_timeout_s:
            self.out.publish(self._last[0], self._servo(self._last[0], t, self._last[1]), None)

    def _servo(self, s: int, t: float, tau_m) -> np.ndarray:
        js, t_js = self.js.at(s)
        if JointStates.for_hold(js):
            self.wd.states_received(t_js)
        return self.servo(t, self.command.tau_d, self.command.cons, tau_m, js)

    def _report(self) -> None:
        self.authority.check_writers()
        self.loop.report(self.out.seq)
        status(self.diagnostics, self.servo, self.out.seq, self.loop.mode, self.joints.rejected(), self.arming.armed)


def main(argv=None) -> int:
    return main_wrapper(lambda a: TorqueServoNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

"""torque_servo node: the joint-torque inner loop of Pfeffer, Khatib & Hake 1989 (Sec. IV) on the graph.

In: joint_torque_command (gamma_d [N m], one writer), joint_torque_sensors/raw (V_s [V], gamma = V_s/g_s,
eq 18), joint_states (motor speed for friction comp).  Out: actuator_command (U [V], eq 17, stamped with
the sensor sample it answers).  realtime: each sensor sample runs the law once as it arrives (the
sample is the servo's clock, as an ADC's conversion interrupt is; a timer only watches for a silent
sensor, first sensor_timeout after the last sample); lockstep: one command per sensor sample t_k
once its joint state and a command stamped >= t_k are in.  Watchdog
(times in plant time, lockstep, or the node's clock): a command older than command_timeout periods
-> robot puma560 (stale_command_action auto / gravity_hold): blend over ramp_time from the last good
command to the safe hold g(q) - D q_dot (robot data + tool, D = hold_damping) and hold it until a
fresh command arrives; if the joint states are older than joint_state_timeout too (or robot rig, or
stale_command_action zero): ramp to 0 V over ramp_time.  Sensor older than sensor_timeout -> ramp
to 0 V.  Arming: ~/arm (SetBool; disarmed -> exactly 0 V); with arm_token set the node starts
disarmed and only ~/arm_with_token (force_graph_msgs/srv/Arm) with that token arms it.  A refused
input (NaN/inf, wrong length or names, |V_s| beyond the ADC range, a foreign writer, a stamp no
sample has, a wrong token) is counted and changes no state.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from force_graph import qos
from force_graph.authority import CommandAuthority
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.control_loop import ControlLoop, Side
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import load_schema
from force_graph.services import add_arm_with_token, add_set_bool
from force_graph.startup import announce
from torque_servo.arming import ArmGate
from torque_servo.build import CHECKS, SENSOR_RANGE_V, JointStates, build, status, watchdog_log
from torque_servo.command_input import TorqueCommand
from torque_servo.limits import CommandLimiter

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=CHECKS)
WATCHDOG_LOOK_S = 0.004
"""Realtime: how often the sensor watchdog looks while the sensor is silent [s] (each sample pushes
its first look to sensor_timeout after it, >= 10 ms: no wake-up while samples flow)."""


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
        self.wd, self.servo, self.law, self.gear, self.seq, self._last = b.wd, b.servo, b.law, b.gear, 0, None
        self.command = TorqueCommand(self.loop, self.joints, CommandLimiter(p.torque_limit, p.torque_rate_limit, b.n),
                                     b.wd, self.diagnostics, self.get_logger().warn, b.future_ns)
        cmd_sub = self.loop.input("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command", self.command.take)
        self.command.admit = (authority := CommandAuthority(self, cmd_sub, p.command_source)).admit
        self.authority, self.arming = authority, ArmGate(p.arm_token, self.diagnostics, self.get_logger().warn,
                                                         b.law.reset)
        add_set_bool(self, "~/arm", self.arming.set_bool)          # std_srvs/SetBool: disarmed -> 0 V
        add_arm_with_token(self, "~/arm_with_token", self.arming.with_token)    # force_graph_msgs/srv/Arm
        self.loop.input("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw",
                        lambda m: self._on_sensor(m, sensor_order, b.g_s))
        js_in = JointStates(state_order, b.gear, b.hold is not None)   # (N q_dot, q, q_dot) per sample
        states = self.loop.input("sensor_msgs/msg/JointState", "joint_states", lambda m: self._on_states(m, js_in),
                                 latest=True)         # realtime: the newest, taken when a sample runs the law
        self.js = Side(self.loop, "joint_states", lambda: states.publisher_count)
        if p.lockstep_command_wait > 0:
            self.loop.need("command", lambda s, _: self.command.seen >= s, degrade=True)
        # the writer last: a lockstep plant that sees it has (very likely) matched our readers already
        self.pub = self.create_publisher("force_graph_msgs/msg/ActuatorCommand", "actuator_command", qos.COMMANDS)
        self.diagnostics.counters.update(dict.fromkeys(("rejected_sensor", "rejected_stamp", "clamped_torque",
                                                        "clamped_torque_rate"), 0))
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

    def _on_states(self, msg, js_in: JointStates) -> None:
        js = js_in.take(msg)
        if js is not None:
            self.js.put(stamp_to_ns(msg.header.stamp), js)

    def _step(self, s: int, t: float, item) -> None:
        """One sensor sample t_k [ns] at loop time t [s]: eq. (17) on gamma_d and gamma = V_s / g_s."""
        tau_m, src = item
        self.wd.sensor_received(t)
        self._last = (s, tau_m, t)
        self.loop.idle_after(self.wd.config.sensor_timeout_s)   # the watchdog looks only at a silence
        self._publish(s, self._servo(s, t, tau_m), src)

    def _silent(self, t: float) -> None:
        """Realtime, no sample for sensor_timeout: the watchdog ramps."""
        if self._last is not None and t - self._last[2] > self.wd.config.sensor_timeout_s:
            self._publish(self._last[0], self._servo(self._last[0], t, self._last[1]), None)

    def _servo(self, s: int, t: float, tau_m) -> np.ndarray:
        js, t_js = self.js.at(s)
        if JointStates.for_hold(js):
            self.wd.states_received(t_js)
        return self.servo(t, self.command.tau_d, self.command.cons, tau_m, js)

    def _publish(self, stamp: int, u: np.ndarray, src: int | None) -> None:
        u = u if self.arming.armed else np.zeros_like(u)      # disarmed: exactly 0 V, law reset
        msg = self.pub.msg_type(name=list(self.joints.names), voltage=u.tolist(), sequence=self.seq)
        ns_to_stamp(stamp, msg.header.stamp)
        self.pub.publish(msg)
        self.seq += 1
        self.loop.latency(src)

    def _report(self) -> None:
        self.authority.check_writers()
        self.loop.report(self.seq)
        status(self.diagnostics, self.servo, self.seq, self.loop.mode, self.joints.rejected(), self.arming.armed)


def main(argv=None) -> int:
    return main_wrapper(lambda a: TorqueServoNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

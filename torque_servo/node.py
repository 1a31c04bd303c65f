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
from force_graph.diagnostics import LoopReport
from force_graph.joints import JointOrder
from force_graph.lockstep import ByStamp, LockstepAnswers
from force_graph.node import Node, main_wrapper
from force_graph.params import load_schema
from force_graph.services import add_arm_with_token, add_set_bool
from force_graph.startup import announce
from torque_servo.arming import ArmGate
from torque_servo.command_input import TorqueCommandInput
from torque_servo.build import CHECKS, SENSOR_RANGE_V, JointStates, build, status, watchdog_log
from torque_servo.limits import CommandLimiter

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=CHECKS)
WATCHDOG_LOOK_S = 0.004
"""Realtime: how often the sensor watchdog looks while the sensor is silent [s] (each sample pushes
its first look to sensor_timeout after it, >= 10 ms: no wake-up while samples flow)."""


class TorqueServoNode(TorqueCommandInput, Node):
    """Joint-torque servo (Pfeffer et al. 1989): JointTorqueCommand + torque sensors -> ActuatorCommand."""

    def __init__(self, args=None):
        super().__init__("torque_servo", args=args)
        p = self.declare_parameters(SCHEMA)
        self.mode, rate, self.cmd_wait = p.mode, p.rate, p.lockstep_command_wait
        self.prefer_executor("waitset" if p.mode == "realtime" else "listener")   # realtime: woken per sample
        self.joints, self._sensor_order, self._state_order = (       # commands: rejected_*, sensors, states
            JointOrder(p.joints, self.diagnostics, key) for key in ("rejected", "rejected_sensor", "rejected_states"))
        b = build(p, watchdog_log(self.get_logger(), self.diagnostics, p.ramp_time))   # law, g_s, N, watchdog
        self.law, self.g_s, self.gear, self.wd, self.servo = b.law, b.g_s, b.gear, b.wd, b.servo
        self.limits = CommandLimiter(p.torque_limit, p.torque_rate_limit, b.n)      # counted below
        self.tau_d, self.cons, self._js, self._cmd_seen = np.zeros(b.n), np.zeros(b.n, dtype=bool), None, -1
        self.js_in = JointStates(self._state_order, self.gear, b.hold is not None)  # (N q_dot, q, q_dot)
        self._vel, self._sensor_stamps = ByStamp(), ByStamp()
        self.future_ns, self.seq, self.loop_report, self._last = b.future_ns, 0, LoopReport(), None
        self.lockstep = LockstepAnswers(self._answer, self.cmd_wait, self.diagnostics, self.get_logger().warn)
        inputs = qos.LOCKSTEP_INPUTS if self.mode == "lockstep" else qos.DEFAULT   # lockstep: lose no sample
        cmd_sub = self.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                           self._on_command, inputs)
        self.authority = CommandAuthority(self, cmd_sub, p.command_source)
        self.arming = ArmGate(p.arm_token, self.diagnostics, self.get_logger().warn, self.law.reset)
        add_set_bool(self, "~/arm", self.arming.set_bool)          # std_srvs/SetBool: disarmed -> 0 V
        add_arm_with_token(self, "~/arm_with_token", self.arming.with_token)    # force_graph_msgs/srv/Arm
        self.create_subscription("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw",
                                 self._on_sensor, inputs)
        # realtime: the newest joint state is taken when a sensor sample runs the law (no wake-up and no
        # decode per 500 Hz state); lockstep: every state, matched to its sample by stamp
        self.states = self.create_input("sensor_msgs/msg/JointState", "joint_states", self._on_states, inputs,
                                        polled=self.mode == "realtime")
        self.lockstep.need("joint_states", lambda s: s in self._vel or not (self.states.publisher_count or self._vel))
        if self.cmd_wait > 0:
            self.lockstep.need("command", lambda s: self._cmd_seen >= s, degrade=True)
        # the writer last: a lockstep plant that sees it has (very likely) matched our readers already
        self.pub = self.create_publisher("force_graph_msgs/msg/ActuatorCommand", "actuator_command", qos.COMMANDS)
        self.diagnostics.counters.update(dict.fromkeys(("rejected_sensor", "rejected_stamp", "clamped_torque",
                                                        "clamped_torque_rate"), 0))
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        # realtime: the sensor watchdog's look (samples drive the law); lockstep: the waits' timeouts
        self.loop = self.create_timer(max(1.0 / rate, WATCHDOG_LOOK_S) if self.mode == "realtime" else 0.005,
                                      self._tick)
        announce(self, f"mode {self.mode}, {rate:g} Hz, {p.robot} ({p.preset}), stale command -> {b.stale}"
                 + ("" if self.arming.armed else ", DISARMED until ~/arm_with_token"), "commands and sensor samples")

    def _on_sensor(self, msg) -> None:
        volts = self._sensor_order.take(msg.name, msg.voltage, limit=SENSOR_RANGE_V)
        if volts is None:
            self.diagnostics.count("rejected_sensor")
            return
        stamp, src = stamp_to_ns(msg.header.stamp), int(msg.sample_info.source_timestamp)
        if self.mode == "lockstep":
            self._sensor_stamps.newest = max(self._sensor_stamps.newest, stamp)
            self.lockstep.add(stamp, (volts / self.g_s, src))
            self.lockstep.poll()
        else:                                            # realtime: the sample triggers the law
            self.states.poll()
            now, tau_m = self.now(), volts / self.g_s
            self.wd.sensor_received(now)
            self._last = (stamp, tau_m, now)
            self.loop.next_in(self.wd.config.sensor_timeout_s)    # the watchdog looks only at a silence
            self._publish(stamp, self.servo(now, self.tau_d, self.cons, tau_m, self._js), src)

    def _on_states(self, msg) -> None:
        js = self.js_in.take(msg)
        if js is None:
            return
        if self.mode == "lockstep":
            self._vel.put(stamp_to_ns(msg.header.stamp), js)
            self.lockstep.poll()
        else:
            self._js = js
            if JointStates.for_hold(js):
                self.wd.states_received(self.now())

    def _answer(self, s: int, item) -> None:
        tau_m, src = item
        self.wd.sensor_received(s * 1e-9)
        js = self._vel.pop(s)
        if JointStates.for_hold(js):
            self.wd.states_received(s * 1e-9)
        self._publish(s, self.servo(s * 1e-9, self.tau_d, self.cons, tau_m, js), src)

    def _tick(self) -> None:
        """Realtime: the sensor watchdog (no sample for sensor_timeout: ramp).  Lockstep: answer
        samples whose wait ran out."""
        if self.mode == "lockstep":
            self.lockstep.poll(timeouts=True)
            return
        now = self.now()
        self.states.poll()                                # (no samples: nothing else takes them)
        if self._last is not None and now - self._last[2] > self.wd.config.sensor_timeout_s:
            stamp, tau_m, _ = self._last                   # no sample for sensor_timeout: the watchdog ramps
            self._publish(stamp, self.servo(now, self.tau_d, self.cons, tau_m, self._js), None)

    def _publish(self, stamp: int, u: np.ndarray, src: int | None) -> None:
        u = u if self.arming.armed else np.zeros_like(u)      # disarmed: exactly 0 V, law reset
        msg = self.pub.msg_type(name=list(self.joints.names), voltage=u.tolist(), sequence=self.seq)
        ns_to_stamp(stamp, msg.header.stamp)
        self.pub.publish(msg)
        self.seq += 1
        self.loop_report.latency(src)

    def _report(self) -> None:
        self.authority.check_writers()
        self.loop_report.report(self.diagnostics, self.seq, self.loop)
        status(self.diagnostics, self.servo, self.seq, self.mode, self.joints.rejected(), self.arming.armed)


def main(argv=None) -> int:
    return main_wrapper(lambda a: TorqueServoNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

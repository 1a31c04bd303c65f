"""sim_plant node: the simulated arm on the graph (in lockstep also the graph's clock master).

In: actuator_command (U [V], Pfeffer eq 17; one writer).  Out: joint_states, joint_torque_sensors/raw,
sim/wrench, sim/contact (sim_plant.outputs), /clock (lockstep), /diagnostics.
lockstep: publish the state at t_k = k T (sim time from 0), then /clock; step once the ActuatorCommand
stamped t_k arrives (``lockstep_timeout`` -> 0 V, counted) and applies it from t_(k+d)
(``lockstep_delay`` d, a transport delay; 0 V before); stepping starts once a controller is
matched.  realtime: a timer steps every period with the latest command; t_k is on the system
clock, so a command stamped by any node (or by hand, ``header: auto``) is judged by its age on that
clock against the newest state published (older than ``command_timeout`` -> 0 V, the amplifier's
watchdog).  When the controller's answer to the newest state is not in at the tick, the plant
waits up to ``answer_wait`` periods for it; a period stepped without it is a deadline miss
(``late_command_periods``).  Invalid or
foreign commands -> 0 V, counted; |U| beyond the rated input saturates (counted); joint stops at
the robot data's ranges.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from force_graph import qos
from force_graph.authority import CommandAuthority
from force_graph.clock import stamp_to_ns
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import Check, load_schema
from force_graph.services import add_set_bool, add_trigger
from force_graph.delay import PeriodDelay
from force_graph.startup import announce
from sim_plant.build import build_plant
from sim_plant.outputs import COUNTERS, clock_msg, report, state_messages, state_publishers
from sim_plant.realtime_node import RealtimeStepping

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=[
    Check("contact needs the arm", lambda p: p.contact_enabled and p.robot != "puma560"
          and "contact.enabled needs robot puma560")])


class SimPlantNode(RealtimeStepping, Node):
    """Flexible-joint PUMA 560 (or Pfeffer's joint-3 rig) stepped per control period."""

    def __init__(self, args=None):
        super().__init__("sim_plant", args=args)
        p = self.declare_parameters(SCHEMA)
        if self.clock.sim:
            raise ValueError("sim_plant is the clock master: use_sim_time must be false")
        self.prefer_executor_for(p.mode == "realtime")
        self.mode, self.period, self.lockstep_timeout = p.mode, p.control_period, p.lockstep_timeout
        self.start_readers = p.lockstep_start_readers
        self.plant, names, q0, self.u_max = build_plant(p)
        self.joints, self._zero = JointOrder(names, self.diagnostics), np.zeros(len(names))
        self._delay = PeriodDelay(p.lockstep_delay if p.mode == "lockstep" else 0, self._zero)  # lockstep_delay
        self.period_ns = int(round(self.period * 1e9))
        self.cmd_timeout_ns = int(round((p.command_timeout or 3 * self.period) * 1e9))
        # k: periods stepped; epoch_ns: realtime t_0 on the system clock (0 in lockstep)
        self.k, self.epoch_ns, self._latest, self._since, self._t_wall0, self._busy = 0, 0, None, None, None, 0.0
        self.pubs = state_publishers(self, arm=p.robot == "puma560", lockstep=p.mode == "lockstep")
        clock = p.publish_clock == "always" or (p.publish_clock == "auto" and self.mode == "lockstep")
        self.pub_clock = self.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK) if clock else None
        self.sub = self.create_subscription("force_graph_msgs/msg/ActuatorCommand", "actuator_command",
                                            self._on_command, qos.DEFAULT)
        self.authority = CommandAuthority(self, self.sub, p.command_source)
        self.paused, self._preload = False, p.preload_gravity
        add_set_bool(self, "~/pause", lambda on: setattr(self, "paused", on) or ("paused" if on else "running"))
        add_trigger(self, "~/reset", lambda: setattr(self, "_out", self.plant.reset(q0, preload_gravity=self._preload))
                    or "reset to q0 at rest")                      # std_srvs/Trigger
        for key in COUNTERS:
            self.diagnostics.count(key, 0)                 # listed from the start, even when zero
        self.create_timer(p.diagnostics_period, self._report)   # before start(): values fresh when published
        self.diagnostics.start(p.diagnostics_period)
        self._out = self.plant.reset(q0, preload_gravity=p.preload_gravity)
        if self.mode == "realtime":
            self.start_realtime(p.answer_wait)
        else:
            self.create_timer(min(0.01, self.lockstep_timeout / 4), self._poll)
        announce(self, f"mode {self.mode}, {p.robot}, period {self.period:g} s, " + ("sim time, /clock" if clock else
                 "system-clock stamps"), "a controller (writer on actuator_command, reader of joint_states)"
                 if self.mode == "lockstep" else "")

    def _volts(self, msg) -> np.ndarray:
        """The command as volts in plant joint order, saturated at the rated input; 0 V when invalid."""
        u = self.joints.take(msg.name, msg.voltage, clip=self.u_max)
        return self._zero if u is None else u

    def _on_command(self, msg) -> None:
        if not self.authority.admit(msg):
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self.mode == "realtime":
            self._latest = (stamp, self._volts(msg))
            self.command_arrived(stamp)
        elif self._since is None or stamp != self.k * self.period_ns:
            self.diagnostics.count("rejected_stamp")     # late (after a timeout), duplicate or foreign
        else:
            self._advance(self._volts(msg))

    def _poll(self) -> None:
        """Lockstep: start once a controller is matched; apply zero volts after a timeout."""
        if self._since is None:
            if self.pubs.js.matched_count >= self.start_readers and self.sub.publisher_count:
                self._start()
        elif time.monotonic() - self._since > self.lockstep_timeout:
            self.diagnostics.count("lockstep_timeouts")
            self._advance(self._zero)
        else:                                              # the answer to t_k steps the plant
            self.diagnostics.waiting("actuator_command", self.k * self.period_ns)

    def _start(self) -> None:
        self._t_wall0 = self._anchor = time.monotonic()
        if self.mode == "realtime":
            self.epoch_ns = time.time_ns()
        self._publish()

    def _advance(self, u: np.ndarray) -> None:
        u = self._delay(u)                                 # lockstep_delay: U of t_(k-d) drives period k
        t0 = time.perf_counter()
        if not self.paused:
            self._out = self.plant.step_control_period(u, self.period)
        self._busy += time.perf_counter() - t0
        self.k += 1
        self.diagnostics.count("steps")
        self._publish()

    def _publish(self) -> None:
        """State at t_k on every topic, then /clock = t_k (the lockstep contract order)."""
        t = self.epoch_ns + self.k * self.period_ns
        tip = self.plant.tool_tip_position() if self._out.in_contact else None
        for pub, m in state_messages(self.pubs, self.joints.names, self._out, t, tip):
            pub.publish(m)
        if self.pub_clock is not None:
            self.pub_clock.publish(clock_msg(self.pub_clock.msg_type(), t))
        self._since = time.monotonic()

    def _report(self) -> None:
        self.authority.check_writers()
        wall = time.monotonic() - self._t_wall0 if self._t_wall0 is not None else 0.0
        report(self.diagnostics, self.mode, self.k * self.period, wall, self._busy, self.joints,
               self.plant.limit_hits, getattr(self, "period_timer", None))


def main(argv=None) -> int:
    return main_wrapper(lambda a: SimPlantNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

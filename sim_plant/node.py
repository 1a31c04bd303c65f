"""sim_plant node: the simulated arm on the graph (in lockstep also the graph's clock master).

In: actuator_command (U [V], Pfeffer eq 17; one writer).  Out: joint_states, joint_torque_sensors/raw,
sim/wrench, sim/contact (sim_plant.outputs), /clock (lockstep), /diagnostics.  The mode's stepping
(sim_plant.stepping) decides when a period is stepped and with which command (lockstep: U of t_k from
t_(k+d), ``lockstep_delay``).  Invalid or foreign commands -> 0 V, counted; |U| beyond the rated input
saturates (counted); joint stops at the robot data's ranges.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from force_graph import qos
from force_graph.authority import CommandAuthority
from force_graph.clock import stamp_to_ns
from force_graph.delay import PeriodDelay
from force_graph.joints import JointOrder
from force_graph.node import Node, main_wrapper
from force_graph.params import Check, load_schema
from force_graph.services import add_set_bool, add_trigger
from force_graph.startup import announce
from sim_plant.build import build_plant
from sim_plant.outputs import COUNTERS, clock_msg, report, state_messages, state_publishers
from sim_plant.stepping import STEPPINGS, make_stepping

SCHEMA = load_schema(Path(__file__).with_name("parameters.yaml"), checks=[
    Check("contact needs the arm", lambda p: p.contact_enabled and p.robot != "puma560"
          and "contact.enabled needs robot puma560")])


class SimPlantNode(Node):
    """Flexible-joint PUMA 560 (or Pfeffer's joint-3 rig) stepped per control period."""

    def __init__(self, args=None):
        super().__init__("sim_plant", args=args)
        p = self.declare_parameters(SCHEMA)
        if self.clock.sim:
            raise ValueError("sim_plant is the clock master: use_sim_time must be false")
        lockstep = STEPPINGS[p.mode].lockstep
        self.prefer_executor(STEPPINGS[p.mode].executor)
        self.plant, names, q0, self.u_max = build_plant(p)
        self.joints, self._zero = JointOrder(names, self.diagnostics), np.zeros(len(names))
        self._delay = PeriodDelay(p.lockstep_delay if lockstep else 0, self._zero)    # lockstep_delay
        self._busy, self.paused, self._preload = 0.0, False, p.preload_gravity
        self.pubs = state_publishers(self, arm=p.robot == "puma560", lockstep=lockstep)
        clock = p.publish_clock == "always" or (p.publish_clock == "auto" and lockstep)
        self.pub_clock = self.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK) if clock else None
        self.sub = self.create_subscription("force_graph_msgs/msg/ActuatorCommand", "actuator_command",
                                            self._on_command, qos.DEFAULT)
        self.authority = CommandAuthority(self, self.sub, p.command_source)
        add_set_bool(self, "~/pause", lambda on: setattr(self, "paused", on) or ("paused" if on else "running"))
        add_trigger(self, "~/reset", lambda: setattr(self, "_out", self.plant.reset(q0, preload_gravity=self._preload))
                    or "reset to q0 at rest")                      # std_srvs/Trigger
        self.diagnostics.counters.update(dict.fromkeys(COUNTERS, 0))   # listed from the start, even when zero
        self.create_timer(p.diagnostics_period, self._report)   # before start(): values fresh when published
        self.diagnostics.start(p.diagnostics_period)
        self._out = self.plant.reset(q0, preload_gravity=p.preload_gravity)
        self.stepping = make_stepping(self, p, self._advance, self._publish, self._zero, lambda: (   # lockstep start
            self.pubs.js.matched_count >= p.lockstep_start_readers and self.sub.publisher_count > 0))
        announce(self, f"mode {p.mode}, {p.robot}, period {p.control_period:g} s, " + ("sim time, /clock" if clock
                 else "system-clock stamps"), "a controller (writer on actuator_command, reader of joint_states)"
                 if lockstep else "")

    def _on_command(self, msg) -> None:
        """The command as volts in plant joint order, saturated at the rated input; 0 V when invalid."""
        if self.authority.admit(msg):
            self.stepping.command(stamp_to_ns(msg.header.stamp), lambda: self._zero if (
                u := self.joints.take(msg.name, msg.voltage, clip=self.u_max)) is None else u)

    def _advance(self, u: np.ndarray) -> None:
        u = self._delay(u)                                 # lockstep_delay: U of t_(k-d) drives period k
        t0 = time.perf_counter()
        if not self.paused:
            self._out = self.plant.step_control_period(u, self.stepping.period)
        self._busy += time.perf_counter() - t0

    def _publish(self, t: int) -> None:
        """State at t_k = ``t`` [ns] on every topic, then /clock = t_k (the lockstep contract order)."""
        tip = self.plant.tool_tip_position() if self._out.in_contact else None
        for pub, m in state_messages(self.pubs, self.joints.names, self._out, t, tip):
            pub.publish(m)
        if self.pub_clock is not None:
            self.pub_clock.publish(clock_msg(self.pub_clock.msg_type(), t))

    def _report(self) -> None:
        self.authority.check_writers()
        st = self.stepping
        report(self.diagnostics, st.mode, st.k * st.period, time.monotonic() - st.t_wall0 if st.t_wall0 else 0.0,
               self._busy, self.joints, self.plant.limit_hits, st.timer)


def main(argv=None) -> int:
    return main_wrapper(lambda a: SimPlantNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

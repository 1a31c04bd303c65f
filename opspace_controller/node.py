"""opspace_controller node: the servo level, Khatib 1987 eq. (47) (eq. (69) redundant) on the graph.

Consumes  joint_states             sensor_msgs/JointState  q [rad]; qd by eq. (27) averaging of q
          dynamics/coefficients    force_graph_msgs/DynamicsCoefficients (the most recent; age reported)
          ft_sensor/wrench         geometry_msgs/WrenchStamped (frame honoured: ft_sensor, tool0, base_link)
          opspace/task_spec        force_graph_msgs/TaskSpec (latched): Omega / Omega~ (eqs. 1-4), gains
          opspace/force_command    geometry_msgs/WrenchStamped: wrench the tool applies to the environment
          opspace/pose_command     geometry_msgs/PoseStamped (base_link): the goal
Produces  joint_torque_command     force_graph_msgs/JointTorqueCommand (for torque_servo)
          opspace/state            force_graph_msgs/OpspaceState, one per servo period; /diagnostics
The force law F*_a is TaskSpec.strategy's (opspace_controller.force_law: 0 Khatib's PI, 1 explicit force,
2 impedance, 3 position, 4 impact control of Volpe & Khosla 1993), or the ``strategy`` parameter's until
a TaskSpec arrives; a change of law is bumpless (preload + blend over ``blend_time``).
realtime: a timer at ``rate`` runs the servo on the latest joint state.
lockstep (opspace_controller.lockstep): every joint_states sample t_k gets one JointTorqueCommand
stamped t_k -- a new one on the samples crossing the 1/rate grid, the held one in between -- once
the coefficients of t_k's coefficient grid point and (for force tasks) the wrench are in (wall
limit ``lockstep_wait``, counted).  Bad input (NaN, wrong names / lengths, non-orthonormal S,
negative gains, unknown frames) is refused and counted (rejected_*); stale coefficients or wrench
put the arm in the defined hold (gravity compensation with damping), reported in /opspace/state.
"""
from __future__ import annotations

import time
from collections import deque

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.diagnostics import LoopReport
from force_graph.node import Node, main_wrapper
from force_graph.startup import announce
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.commands import CommandInputs
from opspace_controller.inputs import by_name
from opspace_controller.lockstep import Grid, WrenchBuffer
from opspace_controller.lockstep_node import LockstepServo
from opspace_controller.schema import SCHEMA, gains, servo_config
from opspace_controller.state_msg import fill_state
from opspace_controller.servo import PHASE_FAULT, PHASE_FORCE, PHASE_IMPACT, OpspaceServo, VelocityEstimator
from opspace_controller.task import TaskSelection



class OpspaceControllerNode(CommandInputs, LockstepServo, Node):
    """Operational-space motion / force servo (Khatib 1987), commanding torque_servo."""

    def __init__(self, args=None):
        super().__init__("opspace_controller", args=args)
        p = self.p = self.declare_parameters(SCHEMA)
        self.prefer_executor_for(p.mode == "realtime")
        dyn = make_dynamics(p.robot, p.control_frame, p.task_axes, p.singularity_threshold,
                            tip_offset=p.tool_tip_offset)
        self.names, self.n, self.m = dyn.joint_names, dyn.n, dyn.m
        self._index = {x: i for i, x in enumerate(self.names)}
        self.servo = OpspaceServo(dyn, servo_config(p, self.n), gains(p))
        sig = np.array([i not in p.force_axes for i in range(6)])
        self.servo.set_task(0.0, TaskSelection(sigma_f=sig[:3], sigma_tau=sig[3:]), gains(p))
        self.vel = VelocityEstimator(p.velocity_samples)
        self.grid, self.cgrid = Grid(int(round(1e9 / p.rate))), Grid(int(round(1e9 / p.coefficients_rate)))
        self.wrenches, self.coeffs = WrenchBuffer(), {}
        self._pending, self._latest, self._tau, self._schedule = deque(), None, None, []
        self.loop_report, self._src = LoopReport(), None   # _src: DDS source time of the latest state [ns]
        self._force_task, self._strategy, self._switch = bool(p.force_axes), 0, (0.0, 0.0)
        self._force_until = -1                       # [ns] a force task blending out still uses the wrench
        if p.strategy:
            self._use_strategy(0.0, p.strategy, self.servo.selection, self.servo.gains, 0.0, 0.0, rebuild=True)
        self._wrench_from = int(round(p.lockstep_wrench_from * 1e9))
        self.pub = self.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                         qos.COMMANDS)
        self.pub_state = self.create_publisher("force_graph_msgs/msg/OpspaceState", "opspace/state")
        inputs = qos.LOCKSTEP_INPUTS if p.mode == "lockstep" else qos.DEFAULT     # lockstep: lose no sample
        self.sub_c = self.create_subscription("force_graph_msgs/msg/DynamicsCoefficients", "dynamics/coefficients",
                                              self._on_coeffs, inputs)
        self.sub_w = self.create_subscription("geometry_msgs/msg/WrenchStamped", "ft_sensor/wrench", self._on_wrench,
                                              qos.QosProfile(reliability=qos.BEST_EFFORT, depth=50))
        self.create_subscription("force_graph_msgs/msg/TaskSpec", "opspace/task_spec", self._on_task, qos.LATCHED)
        self.create_subscription("geometry_msgs/msg/WrenchStamped", "opspace/force_command", self._on_force,
                                 qos.DEFAULT)
        self.create_subscription("geometry_msgs/msg/PoseStamped", "opspace/pose_command", self._on_pose, qos.DEFAULT)
        self.create_subscription("sensor_msgs/msg/JointState", "joint_states", self._on_states, inputs)
        for k in ("nonfinite", "length", "names", "frame", "quaternion", "task_spec", "strategy", "coefficients",
                  "schedule"):
            self.diagnostics.count(f"rejected_{k}", 0)
        for k in ("lockstep_wait_timeouts", "holds", "servo_steps", "force_without_force_axes"):
            self.diagnostics.count(k, 0)
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        self.loop = self.create_timer(1.0 / p.rate if p.mode == "realtime" else 0.005, self._tick)
        self.add_on_set_parameters_callback(self._on_set)
        announce(self, f"mode {p.mode}, {p.rate:g} Hz (coefficients {p.coefficients_rate:g} Hz), {p.robot}, control "
                 f"frame {p.control_frame}, force axes {list(p.force_axes)}", "joint states and coefficients")

    def _on_states(self, msg) -> None:
        bad, q = by_name(msg.name, msg.position, self._index, self.n)
        if bad:
            return self._refuse(bad, "joint state")
        s = stamp_to_ns(msg.header.stamp)
        qd = self.vel(s * 1e-9, q)                                   # Volpe & Khosla eq. (27)
        self._latest = (s, q, qd)
        info = getattr(msg, "sample_info", None)                     # None: handed in, not received
        self._src = int(info.source_timestamp) if info is not None else None
        if self.p.mode == "lockstep":
            due = self.grid.due(s)
            self.cgrid.due(s)                                        # the coefficient grid point of t_k
            self._pending.append((s, q, qd, due, self.cgrid.latest_due, time.monotonic()))
            self._answer()

    def _tick(self) -> None:
        if self.p.mode == "lockstep":
            return self._answer(poll=True)
        if self._latest is not None and (self._tau is None or self._latest[0] != self._tau[0]):
            s, q, qd = self._latest
            self._step(s, q, qd, self._latest_coeffs(), self.wrenches.latest())
            self.loop_report.latency(self._src)              # joint state sent -> command out

    def _latest_coeffs(self):
        return (max(self.coeffs), self.coeffs[max(self.coeffs)]) if self.coeffs else None

    def _run_schedule(self, s: int) -> None:
        """Apply the scheduled commands stamped <= s [ns], each at its stamp."""
        while self._schedule and self._schedule[0][0] <= s:
            stamp, _, apply = self._schedule.pop(0)
            apply(stamp * 1e-9)

    def _step(self, s: int, q, qd, c, w) -> None:
        self._run_schedule(s)
        self.servo.fault = "control:=hold" if self.p.control == "hold" else ""
        f, w_age = None, 0.0
        if w is not None:
            bad, f = self._to_base(w[1][0], w[1][1], q)
            f, w_age = (None if bad else -f), (s - w[0]) * 1e-9       # sensor reads env -> tool: turn the sign
        o = self.servo.step(s * 1e-9, q, qd, c[1] if c else None, (s - c[0]) * 1e-9 if c else np.inf, f, w_age)
        self.diagnostics.count("servo_steps")
        if o.phase == PHASE_FAULT:
            self.diagnostics.count("holds")
            self.get_logger().warn(f"holding: {o.hold_reason}", throttle_s=1.0)
        cons = self.p.constrained_in_contact and o.phase in (PHASE_IMPACT, PHASE_FORCE)
        self._tau = (s, o.tau, cons)
        self._publish_cmd(s, o.tau, cons)
        self._publish_state(s, o, c, w_age)

    def _publish_cmd(self, s: int, tau, cons: bool) -> None:
        msg = self.pub.msg_type(name=list(self.names), torque=np.asarray(tau).tolist(),
                                constrained=[bool(cons)] * self.n)
        ns_to_stamp(s, msg.header.stamp)
        self.pub.publish(msg)

    def _publish_state(self, s: int, o, c, w_age: float) -> None:
        m = self.pub_state.msg_type()
        ns_to_stamp(s, m.header.stamp)
        fill_state(m, o, self.servo.force_reference, c, w_age, self._strategy)
        self.pub_state.publish(m)

    def _report(self) -> None:
        d = self.diagnostics
        self.loop_report.report(d, d.counters["servo_steps"], self.loop if self.p.mode == "realtime" else None)
        d.set("mode", self.p.mode)
        d.set("phase", self.servo.phase)
        d.set("contact_ceiling_trips", self.servo.ceiling_trips)
        bad = sum(v for k, v in d.counters.items() if k.startswith("rejected_"))
        hold = self.servo.phase == PHASE_FAULT
        d.status(1 if hold or bad else 0, ("holding" if hold else "ok") + f", {bad} refused inputs")


def main(argv=None) -> int:
    return main_wrapper(lambda a: OpspaceControllerNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

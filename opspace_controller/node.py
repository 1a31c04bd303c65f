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
The loop is a force_graph.control_loop.ControlLoop at ``rate``: realtime, a timer runs the servo on
the latest joint state; lockstep (opspace_controller.lockstep), every joint_states sample t_k gets one
JointTorqueCommand stamped t_k -- a new one on the samples crossing the 1/rate grid, the held one in
between -- once the coefficients of t_k's coefficient grid point and (for force tasks) the wrench
are in (wall limit ``lockstep_wait``, counted).  Bad input (NaN, wrong names / lengths, non-orthonormal S,
negative gains, unknown frames) is refused and counted (rejected_*); stale coefficients or wrench
put the arm in the defined hold (gravity compensation with damping), reported in /opspace/state.
"""
from __future__ import annotations

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.control_loop import ControlLoop
from force_graph.lockstep import Grid
from force_graph.node import Node, main_wrapper
from force_graph.startup import announce
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.commands import CommandInputs
from opspace_controller.inputs import by_name
from opspace_controller.lockstep import ServoInputs
from opspace_controller.schema import SCHEMA, gains, servo_config
from opspace_controller.state_msg import fill_state
from opspace_controller.servo import PHASE_FAULT, PHASE_FORCE, PHASE_IMPACT, OpspaceServo, VelocityEstimator
from opspace_controller.task import TaskSelection

WRENCH_HINT = ("lockstep_wrench_delay must exceed how old the sensor driver's newest wrench can be at a plant "
               "sample: its set gaps after decimation plus the 8th-transfer delay")


class OpspaceControllerNode(CommandInputs, Node):
    """Operational-space motion / force servo (Khatib 1987), commanding torque_servo."""

    def __init__(self, args=None):
        super().__init__("opspace_controller", args=args)
        p = self.p = self.declare_parameters(SCHEMA)
        self.loop = ControlLoop(self, p.mode, self._step, trigger="timer", rate=p.rate, wait_s=p.lockstep_wait,
                                hold=self._hold)
        dyn = make_dynamics(p.robot, p.control_frame, p.task_axes, p.singularity_threshold,
                            tip_offset=p.tool_tip_offset)
        self.names, self.n, self.m = dyn.joint_names, dyn.n, dyn.m
        self._index = {x: i for i, x in enumerate(self.names)}
        self.servo = OpspaceServo(dyn, servo_config(p, self.n), gains(p))
        sig = np.array([i not in p.force_axes for i in range(6)])
        self.servo.set_task(0.0, TaskSelection(sigma_f=sig[:3], sigma_tau=sig[3:]), gains(p))
        self.vel, self.cgrid = VelocityEstimator(p.velocity_samples), Grid(int(round(1e9 / p.coefficients_rate)))
        self.inputs = ServoInputs(self.loop.lockstep, int(round(p.lockstep_wrench_delay * 1e9)),
                                  int(round(p.lockstep_wrench_from * 1e9)))
        self._latest, self._tau, self._schedule, self._seq, self._task_key = None, None, [], 0, None
        self._src = None                             # DDS source time of the latest state [ns]
        self._force_task, self._strategy, self._switch = bool(p.force_axes), 0, (0.0, 0.0)
        self._force_until = -1                       # [ns] a force task blending out still uses the wrench
        if p.strategy:
            self._use_strategy(0.0, p.strategy, self.servo.selection, self.servo.gains, 0.0, 0.0, rebuild=True)
        self.pub = self.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                         qos.COMMANDS)
        self.pub_state = self.create_publisher("force_graph_msgs/msg/OpspaceState", "opspace/state")
        sub_c = self.loop.input("force_graph_msgs/msg/DynamicsCoefficients", "dynamics/coefficients", self._on_coeffs)
        sub_w = self.create_subscription("geometry_msgs/msg/WrenchStamped", "ft_sensor/wrench", self._on_wrench,
                                         qos.QosProfile(reliability=qos.BEST_EFFORT, depth=50))
        self.create_subscription("force_graph_msgs/msg/TaskSpec", "opspace/task_spec", self._on_task, qos.LATCHED)
        self.create_subscription("geometry_msgs/msg/WrenchStamped", "opspace/force_command", self._on_force,
                                 qos.DEFAULT)
        self.create_subscription("geometry_msgs/msg/PoseStamped", "opspace/pose_command", self._on_pose, qos.DEFAULT)
        self.loop.input("sensor_msgs/msg/JointState", "joint_states", self._on_states)
        self.loop.need("coefficients", lambda s, x: not sub_c.publisher_count or x[2] in self.inputs.coeffs)
        self.loop.need(f"wrench acquired after t-{p.lockstep_wrench_delay:g} s", lambda s, _: not (
            self._run_schedule(s) or ((self._force_task or s <= self._force_until) and sub_w.publisher_count
                                      and self.inputs.wrench_due(s))), hint=WRENCH_HINT)   # a spec due at s counts
        for k in ("nonfinite", "length", "names", "frame", "quaternion", "task_spec", "strategy", "coefficients",
                  "schedule"):
            self.diagnostics.count(f"rejected_{k}", 0)
        for k in ("holds", "servo_steps", "force_without_force_axes"):
            self.diagnostics.count(k, 0)
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        self.loop.start()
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
        self.cgrid.due(s)                                            # the coefficient grid point of t_k
        self.loop.sample(s, (q, qd, self.cgrid.latest_due, self._src))

    def _run_schedule(self, s: int) -> None:
        """Apply the scheduled commands stamped <= s [ns], each at its stamp."""
        while self._schedule and self._schedule[0][0] <= s:
            stamp, _, apply = self._schedule.pop(0)
            apply(stamp * 1e-9)

    def _hold(self, s: int, _item) -> None:
        """Lockstep, a sample between two grid points: the held command, stamped t_k."""
        if self._tau is not None:
            self._publish_cmd(s, self._tau[1], self._tau[2])

    def _step(self, s: int, _t: float, item) -> None:
        """Khatib 1987 eq. (47) at t_k = ``s`` [ns] on the sample's q, qd and the inputs it uses."""
        q, qd, cstamp, src = item
        self._run_schedule(s)
        self.servo.fault = "control:=hold" if self.p.control == "hold" else ""
        c, w, f, w_age = self.inputs.coefficients(cstamp), self.inputs.wrench(s), None, 0.0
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
        self.loop.latency(src)                                       # joint state sent -> command out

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
        self.loop.report(d.counters["servo_steps"])
        d.set("phase", self.servo.phase)
        d.set("contact_ceiling_trips", self.servo.ceiling_trips)
        bad = sum(v for k, v in d.counters.items() if k.startswith("rejected_"))
        hold = self.servo.phase == PHASE_FAULT
        d.status(1 if hold or bad else 0, ("holding" if hold else "ok") + f", {bad} refused inputs")


def main(argv=None) -> int:
    return main_wrapper(lambda a: OpspaceControllerNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

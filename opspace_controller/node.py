"""opspace_controller node: the servo level, Khatib 1987 eq. (47) (eq. (69) redundant) on the graph.

In: joint_states (q [rad]; qd by Volpe & Khosla eq. (27)), dynamics/coefficients, ft_sensor/wrench,
opspace/task_spec (latched: Omega, Omega~ of eqs. 1-4, gains, strategy), opspace/force_command,
opspace/pose_command.  Out: joint_torque_command (for torque_servo), opspace/state.  A ControlLoop at
``rate``: realtime, a timer on the latest joint state; lockstep, the samples crossing the 1/rate grid get
a new command once their coefficients and wrench are in (opspace_controller.lockstep), the others the
held one.  Force laws: opspace_controller.force_law, switched bumplessly; refused input is counted
(rejected_*); stale coefficients or wrench -> the defined hold, reported in /opspace/state.
"""
from __future__ import annotations

import numpy as np

from force_graph import qos
from force_graph.control_loop import ControlLoop
from force_graph.node import Node, main_wrapper
from force_graph.startup import announce
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.commands import COUNTERS, Commands, Refusals, to_base
from opspace_controller.schema import SCHEMA, gains, servo_config
from opspace_controller.phases import constrained_flags
from opspace_controller.servo import PHASE_FAULT, OpspaceServo, VelocityEstimator
from opspace_controller.servo_inputs import ServoInputs, StateInput
from opspace_controller.state_msg import OpspaceOutputs, status

class OpspaceControllerNode(Node):
    """Operational-space motion / force servo (Khatib 1987), commanding torque_servo."""

    def __init__(self, args=None):
        super().__init__("opspace_controller", args=args)
        p = self.p = self.declare_parameters(SCHEMA)
        self.loop = ControlLoop(self, p.mode, self._step, trigger="timer", rate=p.rate, wait_s=p.lockstep_wait,
                                hold=lambda s, _: self.out.hold(s))
        dyn = make_dynamics(p.robot, p.control_frame, p.task_axes, p.singularity_threshold,
                            tip_offset=p.tool_tip_offset)
        self.names, self.n, self._latest = dyn.joint_names, dyn.n, None          # _latest: (s, q, qd)
        self._locked = dyn.contact_locked & p.constrained_in_contact           # constrained flags in contact
        index = {x: i for i, x in enumerate(self.names)}
        self.servo, self.refuse = OpspaceServo(dyn, servo_config(p, self.n), gains(p)), Refusals(
            self.diagnostics, self.get_logger().warn)
        self.states = StateInput(self.names, VelocityEstimator(p.velocity_samples),
                                 int(round(1e9 / p.coefficients_rate)), self.refuse)
        self.inputs = ServoInputs(self.loop.lockstep, int(round(p.lockstep_wrench_delay * 1e9)),
                                  int(round(p.lockstep_wrench_from * 1e9)), (self.n, dyn.m, index), self.refuse,
                                  self.loop.arrived)
        self.commands = Commands(self.servo, p, self.refuse, self.diagnostics, self.get_logger().warn,
                                 lambda: self._latest)
        self.out = OpspaceOutputs(self, self.names)
        sub_c = self.loop.input("force_graph_msgs/msg/DynamicsCoefficients", "dynamics/coefficients",
                                self.inputs.on_coefficients)
        sub_w = self.create_subscription("geometry_msgs/msg/WrenchStamped", "ft_sensor/wrench", self.inputs.on_wrench,
                                         qos.QosProfile(reliability=qos.BEST_EFFORT, depth=50))
        self.create_subscription("force_graph_msgs/msg/TaskSpec", "opspace/task_spec", self.commands.on_task,
                                 qos.LATCHED)
        self.create_subscription("geometry_msgs/msg/WrenchStamped", "opspace/force_command", self.commands.on_force)
        self.create_subscription("geometry_msgs/msg/PoseStamped", "opspace/pose_command", self.commands.on_pose)
        self.loop.input("sensor_msgs/msg/JointState", "joint_states", self._on_states)
        self.inputs.declare_needs(self.loop, lambda: sub_c.sources, lambda: sub_w.sources,
                                  self.commands.uses_wrench, self.commands.run_schedule)
        for k in COUNTERS:
            self.diagnostics.count(k, 0)
        self.create_timer(p.diagnostics_period, self._report)
        self.diagnostics.start(p.diagnostics_period)
        self.loop.start()
        self.add_on_set_parameters_callback(self.commands.on_set)
        announce(self, f"mode {p.mode}, {p.rate:g} Hz (coefficients {p.coefficients_rate:g} Hz), {p.robot}, control "
                 f"frame {p.control_frame}, force axes {list(p.force_axes)}", "joint states and coefficients")

    def _on_states(self, msg) -> None:
        x = self.states.take(msg)
        if x is not None:
            self._latest = (x[0], x[1][0], x[1][1])
            self.loop.sample(*x)

    def _step(self, s: int, _t: float, item) -> None:
        """Khatib 1987 eq. (47) at t_k = ``s`` [ns] on the sample's q, qd and the inputs it uses."""
        q, qd, cstamp, src = item
        self.commands.run_schedule(s)
        self.servo.fault = "control:=hold" if self.p.control == "hold" else ""
        c = self.inputs.coefficients(cstamp)
        f, w_age = self.inputs.force(s, q, lambda frame, w, q: to_base(self.servo, frame, w, q))
        o = self.servo.step(s * 1e-9, q, qd, c[1] if c else None, (s - c[0]) * 1e-9 if c else np.inf, f, w_age)
        self.diagnostics.count("servo_steps")
        if o.phase == PHASE_FAULT:
            self.diagnostics.count("holds")
            self.get_logger().warn(f"holding: {o.hold_reason}", throttle_s=1.0)
        self.out.command(s, o.tau, constrained_flags(self._locked, o.phase))
        self.out.state(s, o, self.servo.force_reference, c, w_age, self.commands.strategy)
        self.loop.latency(src)                                       # joint state sent -> command out

    def _report(self) -> None:
        self.loop.report(self.diagnostics.counters["servo_steps"])
        status(self.diagnostics, self.servo)

def main(argv=None) -> int:
    return main_wrapper(lambda a: OpspaceControllerNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())

"""Commanders for experiments and tests: nodes that answer each joint_states sample with a torque command,
like an outer-loop controller answering the same sample (so lockstep runs are deterministic).

``square_wave_commander`` (console script): Pfeffer, Khatib & Hake 1989 Fig 9's +-A square wave.
"""
from __future__ import annotations

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import node_argv
from force_graph.node import Node, main_wrapper

PERIOD, HALF_PERIOD, AMPLITUDE = 0.002, 0.25, 1.0
"""Default control period T [s], square-wave half period [s] and amplitude [N m] (Fig 9)."""


class SquareWaveCommander(Node):
    """Answers each joint_states sample t_k with JointTorqueCommand gamma_d(t_k): +-A (Fig 9 square wave)
    on ``joint``, plus ``offset(msg)`` on every joint of ``joints`` (zero here; the arm's commander in
    ``experiments.pfeffer1989.fig9_arm_graph`` adds the gravity torque g(q) of the sample)."""

    def __init__(self, args=None, name: str = "square_wave_commander"):
        super().__init__(name, args=args)
        p = self.declare_parameter
        self.amplitude = p("amplitude", AMPLITUDE, unit="N.m", range=(0.0, 100.0), description="square-wave A")
        half = p("half_period", HALF_PERIOD, unit="s", range=(1e-3, 100.0), description="half period")
        period = p("control_period", PERIOD, unit="s", range=(1e-4, 1.0), description="plant period T")
        self.constrained = p("constrained", False, description="select the constrained compensator")
        self.joint = p("joint", "joint3", description="joint name of the square wave")
        self.joints = list(p("joints", [], description="joint names of the command ([]: joint only)")) or [self.joint]
        if self.joint not in self.joints or len(set(self.joints)) != len(self.joints):
            raise ValueError(f"parameter 'joints' must be unique names including joint {self.joint!r}, "
                             f"got {self.joints!r}")
        self.square_index = self.joints.index(self.joint)
        self.per_half = int(round(half / period))
        self.period_ns = int(round(period * 1e9))
        self.create_subscription("sensor_msgs/msg/JointState", "joint_states", self._on_state, qos.DEFAULT)
        self.pub = self.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                         qos.COMMANDS)

    def offset(self, msg) -> np.ndarray:
        """Torque [N m] added to every joint of ``joints`` for this joint_states sample (none here)."""
        return np.zeros(len(self.joints))

    def _on_state(self, msg) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        k = int(round(stamp / self.period_ns))          # same sequence as metrics.square_wave
        sign = 1.0 if (k // self.per_half) % 2 == 0 else -1.0
        try:
            tau = self.offset(msg)
        except ValueError as e:                         # bad sample (NaN, wrong names): no command for it
            self.diagnostics.count("rejected_states")
            self.get_logger().warn(f"joint_states t={stamp * 1e-9:.4f} s refused: {e}", throttle_s=1.0)
            return
        tau[self.square_index] += sign * self.amplitude
        cmd = self.pub.msg_type(name=list(self.joints), torque=tau.tolist(),
                                constrained=[self.constrained] * len(self.joints))
        ns_to_stamp(stamp, cmd.header.stamp)
        self.pub.publish(cmd)


def commander_main(argv=None) -> int:
    return main_wrapper(lambda a: SquareWaveCommander(a), argv)


def commander_argv(namespace: str, params: dict, module: str = "force_graph_bringup.commanders") -> list[str]:
    """Command line running ``module.commander_main`` in namespace ``namespace`` with ``params`` (-p)."""
    return node_argv(f"{module}:commander_main", params=params, namespace=namespace or None)


if __name__ == "__main__":
    raise SystemExit(commander_main())

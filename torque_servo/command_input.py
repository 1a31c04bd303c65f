"""torque_servo's command input (a mixin of TorqueServoNode): JointTorqueCommand -> the desired joint
torques gamma_d [N m] and constrained flags, through command authority, the joint-name order, the
torque and rate limits and the command watchdog; in lockstep also the command each sample waits for."""
from __future__ import annotations

import numpy as np

from force_graph.clock import stamp_to_ns


class TorqueCommandInput:
    """Needs from the node: authority, mode, joints, limits, wd, lockstep, diagnostics, future_ns,
    _vel, _sensor_stamps, _cmd_seen, now() and get_logger(); sets tau_d and cons."""

    def _on_command(self, msg) -> None:
        if not self.authority.admit(msg):
            return
        stamp = stamp_to_ns(msg.header.stamp)
        newest = max(self._vel.newest, self._sensor_stamps.newest)
        if self.mode == "lockstep" and stamp > newest + self.future_ns:     # answers no sample we know
            self.diagnostics.count("rejected_stamp")
            return self.get_logger().warn(f"refused a command stamped {stamp * 1e-9:.4f} s: no such sample", 1.0)
        flags = list(msg.constrained) or [False] * self.joints.n
        tau = self.joints.take(msg.name, msg.torque)
        cons = self.joints.take(msg.name, np.asarray(flags, dtype=float)) if tau is not None else None
        if tau is None or cons is None:                  # refused: the last good command stays in force
            self.get_logger().warn("refused JointTorqueCommand; last good command kept", throttle_s=1.0)
        else:
            self.tau_d, clamped, rated = self.limits(stamp * 1e-9 if self.mode == "lockstep" else self.now(), tau)
            self.diagnostics.count("clamped_torque", int(clamped.sum()))
            self.diagnostics.count("clamped_torque_rate", int(rated.sum()))
            self.cons = cons > 0.5
            self.wd.command_received(stamp * 1e-9 if self.mode == "lockstep" else self.now())
        if self.mode == "lockstep":                      # the controller answered sample <= stamp
            self._cmd_seen = max(self._cmd_seen, stamp)
            self.lockstep.arrived("command")
            self.lockstep.poll()

"""torque_servo's command input: JointTorqueCommand -> the desired joint torques gamma_d [N m] and the
constrained flags, through the joint-name order, the torque and rate limits and the command
watchdog; in lockstep also the command each sample waits for (the controller's answer to t_k is
stamped >= t_k)."""
from __future__ import annotations

import numpy as np

from force_graph.clock import stamp_to_ns


class TorqueCommand:
    """The latest good command (``tau_d``, ``cons``); ``seen``: the newest stamp a command answered [ns].
    ``admit`` (the command authority) is set once the subscription exists."""

    def __init__(self, loop, joints, limits, wd, diagnostics, log, future_ns: int):
        self.loop, self.joints, self.limits, self.wd, self.diag, self.log = loop, joints, limits, wd, diagnostics, log
        self.future_ns, self.admit, self.seen = future_ns, None, -1
        self.tau_d, self.cons = np.zeros(joints.n), np.zeros(joints.n, dtype=bool)
        for key in ("rejected_stamp", "clamped_torque", "clamped_torque_rate"):
            diagnostics.count(key, 0)

    def take(self, msg) -> None:
        if not self.admit(msg):
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.loop.plausible(stamp, self.future_ns):          # lockstep: answers no sample we know
            self.diag.count("rejected_stamp")
            return self.log(f"refused a command stamped {stamp * 1e-9:.4f} s: no such sample", 1.0)
        flags = list(msg.constrained) or [False] * self.joints.n
        tau = self.joints.take(msg.name, msg.torque)
        cons = self.joints.take(msg.name, np.asarray(flags, dtype=float)) if tau is not None else None
        if tau is None or cons is None:                  # refused: the last good command stays in force
            self.log("refused JointTorqueCommand; last good command kept", 1.0)
        else:
            t = self.loop.time(stamp)
            self.tau_d, clamped, rated = self.limits(t, tau)
            self.diag.count("clamped_torque", int(clamped.sum()))
            self.diag.count("clamped_torque_rate", int(rated.sum()))
            self.cons = cons > 0.5
            self.wd.command_received(t)
        self.seen = max(self.seen, stamp)                 # the controller answered samples <= stamp
        self.loop.arrived("command")

"""opspace_controller node, the input side: commands, task specs, coefficients, wrenches and run-time
parameters, each validated (refused inputs counted as rejected_<reason> in /diagnostics, logged at
most once per second)."""
from __future__ import annotations

import numpy as np

from force_graph.clock import stamp_to_ns
from opspace_controller.coeff_msg import from_msg
from opspace_controller.force_law import STRATEGIES, STRATEGY_POSITION, make_force_law
from opspace_controller.inputs import pose_from_msg, wrench_to_base, wrench_vector
from opspace_controller.schema import strategy_options
from opspace_controller.task import TaskGains, TaskSelection, gains_from_msg

GAIN_KEYS = ("kp", "kv", "kf_p", "kf_i", "kv_f")
MAX_SCHEDULED = 10_000
"""Pending stamped commands kept at most (scheduled_commands)."""
SCHEDULE_HORIZON_S = 600.0
"""A stamped command further ahead of the latest joint state than this [s] is refused."""
LAW_KEYS = ("strategy", "explicit_force_law", "kf_d", "force_filter", "impact_kf_p", "impact_control_time",
            "impact_blend_time")
"""Parameters that rebuild the force law (bumpless, servo.set_force_law)."""


class CommandInputs:
    """Input callbacks of OpspaceControllerNode (a mixin: uses its servo, parameters and buffers)."""

    def _on_set(self, params):
        """Run-time changes: term switches, control mode, blend time; gains blend in (set_task)."""
        g = {k: getattr(self.servo.gains, k) for k in GAIN_KEYS}
        for x in params:
            if x.name.startswith("use_"):
                self.servo.cfg.use[x.name[4:]] = bool(x.value)
            elif x.name == "blend_time":
                self.servo.cfg.blend_time = float(x.value)
            elif x.name in GAIN_KEYS:
                g[x.name] = np.asarray(x.value, dtype=float)
            setattr(self.p, x.name, x.value)
        self._task_key = None                        # a TaskSpec sent again after this applies again
        if any(x.name in GAIN_KEYS for x in params):
            self.servo.set_task(self._now(), self.servo.selection, TaskGains(**g), *self._switch)
        if any(x.name in LAW_KEYS for x in params):
            self._use_strategy(self._now(), int(self.p.strategy), self.servo.selection, self.servo.gains,
                               *self._switch, rebuild=True)

    def _use_strategy(self, t: float, strategy: int, sel: TaskSelection, g: TaskGains, on: float,
                      off: float, rebuild: bool = False) -> None:
        """From time t [s]: TaskSpec ``strategy`` with selection ``sel``, gains ``g`` and switching
        thresholds [N] (position strategy: every axis motion-controlled).  Bumpless (servo.set_force_law)."""
        if strategy == STRATEGY_POSITION:
            sel = TaskSelection(sel.S_f, np.ones(3, dtype=bool), sel.S_tau, np.ones(3, dtype=bool))
        self.servo.set_task(t, sel, g, on, off)
        if rebuild or strategy != self._strategy:
            self.servo.set_force_law(t, make_force_law(strategy, g.kf_p, g.kf_i, self.p.i_limit,
                                                       strategy_options(self.p)))
        self._strategy, self._switch = strategy, (on, off)
        force_task = not (all(sel.sigma_f) and all(sel.sigma_tau))
        if self._force_task and not force_task:       # Omega~ blends out: the wrench is used until then
            self._force_until = int(round((t + self.servo.cfg.blend_time) * 1e9))
        self._force_task = force_task

    def _apply_at(self, stamp: int, apply) -> None:
        """``apply(t)`` now, or -- with ``scheduled_commands`` and a stamp [ns] later than the latest joint
        state -- at that stamp (deterministic runs and replays; at most MAX_SCHEDULED pending, at most
        SCHEDULE_HORIZON_S ahead, else refused and counted)."""
        if not (self.p.scheduled_commands and self._latest and stamp > self._latest[0]):
            return apply(self._now())
        if len(self._schedule) >= MAX_SCHEDULED or stamp - self._latest[0] > SCHEDULE_HORIZON_S * 1e9:
            return self._refuse("schedule", f"command stamped {stamp * 1e-9:.3f} s, more than {SCHEDULE_HORIZON_S:g} s "
                                f"after the latest joint state ({self._latest[0] * 1e-9:.3f} s) or {MAX_SCHEDULED} "
                                f"pending (queue {len(self._schedule)}); stamp 0 applies a command at once")
        self._seq += 1
        self._schedule.append((stamp, self._seq, apply))
        self._schedule.sort(key=lambda x: (x[0], x[1]))

    # ------------------------------------------------------------------ inputs

    def _refuse(self, reason: str, what: str) -> None:
        self.diagnostics.count(f"rejected_{reason}")
        self.get_logger().warn(f"refused {what} ({reason})", throttle_s=1.0)

    def _on_coeffs(self, msg) -> None:
        try:
            c = from_msg(msg, self.n, self.m, self._index)
        except ValueError as exc:
            return self._refuse("coefficients", f"coefficients: {exc}")
        self.inputs.add_coefficients(stamp_to_ns(msg.header.stamp), c)
        self.loop.arrived()

    def _on_wrench(self, msg) -> None:
        w = wrench_vector(msg.wrench)
        if not np.all(np.isfinite(w)):
            return self._refuse("nonfinite", "wrench")
        if msg.header.frame_id not in ("ft_sensor", "tool0", "base_link", ""):
            return self._refuse("frame", f"wrench in frame {msg.header.frame_id!r}")
        self.inputs.wrenches.add(stamp_to_ns(msg.header.stamp), (msg.header.frame_id, w))
        self.loop.arrived()

    def _to_base(self, frame: str, w6: np.ndarray, q: np.ndarray):
        R_s, p_s = self.servo.sensor_pose(q)
        p_t, R_t, _, _ = self.servo.kinematics(q, np.zeros(self.n))
        return wrench_to_base(frame, w6, R_s, p_s, p_t, R_t)

    def _now(self) -> float:
        return self._latest[0] * 1e-9 if self._latest else 0.0

    def _on_force(self, msg) -> None:
        q = self._latest[1] if self._latest else None
        frame = msg.header.frame_id
        if q is None and frame not in ("base_link", ""):
            return self._refuse("frame", "force command before the first joint state")
        bad, f = self._to_base(frame, wrench_vector(msg.wrench), q) if q is not None else \
            wrench_to_base(frame, wrench_vector(msg.wrench), np.eye(3), np.zeros(3), np.zeros(3), np.eye(3))
        if bad:
            return self._refuse(bad, f"force command in frame {frame!r}")
        if not self.servo.force_controlled and np.any(f):          # kept: a TaskSpec may select axes later
            self.diagnostics.count("force_without_force_axes")
            self.get_logger().warn("force command while every axis is motion-controlled: no effect until "
                                   "force_axes or a TaskSpec selects force control", throttle_s=5.0)
        self._apply_at(stamp_to_ns(msg.header.stamp), lambda t: self.servo.set_force(t, f))

    def _on_pose(self, msg) -> None:
        bad, pose = pose_from_msg(msg.pose, msg.header.frame_id)
        if bad:
            return self._refuse(bad, "pose command")
        self._apply_at(stamp_to_ns(msg.header.stamp), lambda t: self.servo.set_goal(t, *pose))

    def _on_task(self, msg) -> None:
        if msg.strategy not in STRATEGIES:
            return self._refuse("strategy", f"task spec strategy {msg.strategy} (served: {sorted(STRATEGIES)})")
        try:
            if msg.header.frame_id not in ("base_link", ""):
                raise ValueError(f"frame {msg.header.frame_id!r}")
            sel, g = TaskSelection.from_msg(msg), gains_from_msg(msg)
            on, off = float(msg.switch_on_force), float(msg.switch_off_force)
            if not (np.isfinite(on) and np.isfinite(off) and on >= 0 and off >= 0 and (off < on or on == off == 0)):
                raise ValueError(f"switching thresholds need 0 <= switch_off_force < switch_on_force (or both 0), "
                                 f"got {on}, {off}")
        except ValueError as exc:
            return self._refuse("task_spec", f"task spec: {exc}")
        strategy = int(msg.strategy)
        key = (strategy, on, off, *(np.asarray(x, dtype=float).tobytes() for x in (
            sel.S_f, sel.sigma_f, sel.S_tau, sel.sigma_tau, g.kp, g.kv, g.kf_p, g.kf_i, g.kv_f)))
        if key == self._task_key:
            return                                   # the same spec again (a latched re-delivery): no new blend
        self._task_key = key

        def apply(t: float) -> None:
            self._use_strategy(t, strategy, sel, g, on, off)
            self.p.strategy = strategy
        self._apply_at(stamp_to_ns(msg.header.stamp), apply)

"""opspace_controller's commands: task specs, force and pose commands and run-time parameters, each
validated (refused inputs counted as rejected_<reason> in /diagnostics, logged at most once per
second) and applied now or -- ``scheduled_commands`` -- at their stamp."""
from __future__ import annotations

import numpy as np

from force_graph.clock import stamp_to_ns
from opspace_controller.force_law import STRATEGIES, STRATEGY_POSITION, make_force_law
from opspace_controller.inputs import pose_from_msg, wrench_to_base, wrench_vector
from opspace_controller.schema import gains, strategy_options
from opspace_controller.task import TaskGains, TaskSelection, gains_from_msg

GAIN_KEYS = ("kp", "kv", "kf_p", "kf_i", "kv_f")
MAX_SCHEDULED = 10_000
"""Pending stamped commands kept at most (scheduled_commands)."""
SCHEDULE_HORIZON_S = 600.0
"""A stamped command further ahead of the latest joint state than this [s] is refused."""
COUNTERS = ("rejected_nonfinite", "rejected_length", "rejected_names", "rejected_frame", "rejected_quaternion",
            "rejected_task_spec", "rejected_strategy", "rejected_coefficients", "rejected_schedule", "holds",
            "servo_steps", "force_without_force_axes")
"""opspace_controller's counters, listed in /diagnostics from the start."""
LAW_KEYS = ("strategy", "explicit_force_law", "kf_d", "force_filter", "impact_kf_p", "impact_control_time",
            "impact_blend_time")
"""Parameters that rebuild the force law (bumpless, servo.set_force_law)."""


class Refusals:
    """Counts a refused input as rejected_<reason> and logs it (at most once a second)."""

    def __init__(self, diagnostics, log):
        self.diag, self.log = diagnostics, log

    def __call__(self, reason: str, what: str) -> None:
        self.diag.count(f"rejected_{reason}")
        self.log(f"refused {what} ({reason})", 1.0)


def to_base(servo, frame: str, w6: np.ndarray, q: np.ndarray):
    """A wrench in ``frame`` at joint position q -> (reason or None, base axes, torque about the tip)."""
    R_s, p_s = servo.sensor_pose(q)
    p_t, R_t, _, _ = servo.kinematics(q, np.zeros(len(q)))
    return wrench_to_base(frame, w6, R_s, p_s, p_t, R_t)


class Commands:
    """The commanded task of an OpspaceServo: its strategy (``strategy``, switching thresholds
    ``switch``), whether a force task is on (``force_task``, or blending out until ``force_until``
    [ns]), and the stamped commands still to apply.  ``latest()``: the latest joint state (s, q, qd)."""

    def __init__(self, servo, p, refuse: Refusals, diagnostics, log, latest):
        self.servo, self.p, self.refuse, self.diag, self.log, self.latest = servo, p, refuse, diagnostics, log, latest
        sig = np.array([i not in p.force_axes for i in range(6)])     # the parameters' task until a TaskSpec
        servo.set_task(0.0, TaskSelection(sigma_f=sig[:3], sigma_tau=sig[3:]), gains(p))
        self.schedule, self._seq, self._task_key = [], 0, None
        self.force_task, self.strategy, self.switch, self.force_until = bool(p.force_axes), 0, (0.0, 0.0), -1
        if p.strategy:
            self.use_strategy(0.0, p.strategy, servo.selection, servo.gains, 0.0, 0.0, rebuild=True)

    def now(self) -> float:
        js = self.latest()
        return js[0] * 1e-9 if js else 0.0

    def on_set(self, params):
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
            self.servo.set_task(self.now(), self.servo.selection, TaskGains(**g), *self.switch)
        if any(x.name in LAW_KEYS for x in params):
            self.use_strategy(self.now(), int(self.p.strategy), self.servo.selection, self.servo.gains,
                              *self.switch, rebuild=True)

    def use_strategy(self, t: float, strategy: int, sel: TaskSelection, g: TaskGains, on: float,
                     off: float, rebuild: bool = False) -> None:
        """From time t [s]: TaskSpec ``strategy`` with selection ``sel``, gains ``g`` and switching
        thresholds [N] (position strategy: every axis motion-controlled).  Bumpless (servo.set_force_law)."""
        if strategy == STRATEGY_POSITION:
            sel = TaskSelection(sel.S_f, np.ones(3, dtype=bool), sel.S_tau, np.ones(3, dtype=bool))
        self.servo.set_task(t, sel, g, on, off)
        if rebuild or strategy != self.strategy:
            self.servo.set_force_law(t, make_force_law(strategy, g.kf_p, g.kf_i, self.p.i_limit,
                                                       strategy_options(self.p)))
        self.strategy, self.switch = strategy, (on, off)
        force_task = not (all(sel.sigma_f) and all(sel.sigma_tau))
        if self.force_task and not force_task:        # Omega~ blends out: the wrench is used until then
            self.force_until = int(round((t + self.servo.cfg.blend_time) * 1e9))
        self.force_task = force_task

    def uses_wrench(self, s: int) -> bool:
        """Does the step at ``s`` [ns] use the wrench (a force task, or one blending out)?"""
        return self.force_task or s <= self.force_until

    def run_schedule(self, s: int) -> None:
        """Apply the scheduled commands stamped <= s [ns], each at its stamp."""
        while self.schedule and self.schedule[0][0] <= s:
            stamp, _, apply = self.schedule.pop(0)
            apply(stamp * 1e-9)

    def _apply_at(self, stamp: int, apply) -> None:
        """``apply(t)`` now, or -- with ``scheduled_commands`` and a stamp [ns] later than the latest joint
        state -- at that stamp (deterministic runs and replays; at most MAX_SCHEDULED pending, at most
        SCHEDULE_HORIZON_S ahead, else refused and counted)."""
        js = self.latest()
        if not (self.p.scheduled_commands and js and stamp > js[0]):
            return apply(self.now())
        if len(self.schedule) >= MAX_SCHEDULED or stamp - js[0] > SCHEDULE_HORIZON_S * 1e9:
            return self.refuse("schedule", f"command stamped {stamp * 1e-9:.3f} s, more than {SCHEDULE_HORIZON_S:g} "
                               f"s after the latest joint state ({js[0] * 1e-9:.3f} s) or {MAX_SCHEDULED} "
                               f"pending (queue {len(self.schedule)}); stamp 0 applies a command at once")
        self._seq += 1
        self.schedule.append((stamp, self._seq, apply))
        self.schedule.sort(key=lambda x: (x[0], x[1]))

    def on_force(self, msg) -> None:
        js = self.latest()
        q, frame = (js[1] if js else None), msg.header.frame_id
        if q is None and frame not in ("base_link", ""):
            return self.refuse("frame", "force command before the first joint state")
        bad, f = to_base(self.servo, frame, wrench_vector(msg.wrench), q) if q is not None else \
            wrench_to_base(frame, wrench_vector(msg.wrench), np.eye(3), np.zeros(3), np.zeros(3), np.eye(3))
        if bad:
            return self.refuse(bad, f"force command in frame {frame!r}")
        if not self.servo.force_controlled and np.any(f):          # kept: a TaskSpec may select axes later
            self.diag.count("force_without_force_axes")
            self.log("force command while every axis is motion-controlled: no effect until "
                     "force_axes or a TaskSpec selects force control", 5.0)
        self._apply_at(stamp_to_ns(msg.header.stamp), lambda t: self.servo.set_force(t, f))

    def on_pose(self, msg) -> None:
        bad, pose = pose_from_msg(msg.pose, msg.header.frame_id)
        if bad:
            return self.refuse(bad, "pose command")
        self._apply_at(stamp_to_ns(msg.header.stamp), lambda t: self.servo.set_goal(t, *pose))

    def on_task(self, msg) -> None:
        if msg.strategy not in STRATEGIES:
            return self.refuse("strategy", f"task spec strategy {msg.strategy} (served: {sorted(STRATEGIES)})")
        try:
            if msg.header.frame_id not in ("base_link", ""):
                raise ValueError(f"frame {msg.header.frame_id!r}")
            sel, g = TaskSelection.from_msg(msg), gains_from_msg(msg)
            on, off = float(msg.switch_on_force), float(msg.switch_off_force)
            if not (np.isfinite(on) and np.isfinite(off) and on >= 0 and off >= 0 and (off < on or on == off == 0)):
                raise ValueError(f"switching thresholds need 0 <= switch_off_force < switch_on_force (or both 0), "
                                 f"got {on}, {off}")
        except ValueError as exc:
            return self.refuse("task_spec", f"task spec: {exc}")
        strategy = int(msg.strategy)
        key = (strategy, on, off, *(np.asarray(x, dtype=float).tobytes() for x in (
            sel.S_f, sel.sigma_f, sel.S_tau, sel.sigma_tau, g.kp, g.kv, g.kf_p, g.kf_i, g.kv_f)))
        if key == self._task_key:
            return                                   # the same spec again (a latched re-delivery): no new blend
        self._task_key = key

        def apply(t: float) -> None:
            self.use_strategy(t, strategy, sel, g, on, off)
            self.p.strategy = strategy
        self._apply_at(stamp_to_ns(msg.header.stamp), apply)

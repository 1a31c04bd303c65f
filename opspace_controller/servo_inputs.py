"""The coefficients and wrenches a servo step of opspace_controller uses: validated as they come
(refused ones counted), kept by stamp, and picked per step -- in lockstep by the deterministic rules of
opspace_controller.lockstep, in realtime the latest."""
from __future__ import annotations

import numpy as np

from force_graph.clock import stamp_to_ns
from force_graph.joints import JointOrder
from opspace_controller.coeff_msg import from_msg
from opspace_controller.inputs import wrench_vector
from force_graph.lockstep import Grid
from opspace_controller.lockstep import WrenchBuffer

LOCKSTEP_KEEP = 4096
"""Lockstep: at most this many coefficient and wrench samples kept ahead of the servo's steps (a
replay's player may run seconds ahead of a loaded controller; the ones steps passed are dropped)."""
WRENCH_HINT = "it must exceed the age of the driver's newest wrench at a plant sample: set gaps plus the 8th transfer"


class StateInput:
    """joint_states -> (t_k [ns], (q [rad], qd [rad/s] by Volpe & Khosla eq. (27), the coefficient grid
    point of t_k [ns], DDS source time [ns] or None)), or None when refused (counted)."""

    def __init__(self, names, vel, coefficient_period_ns: int, refuse):
        self.order, self.vel, self.refuse = JointOrder(names), vel, refuse
        self.cgrid = Grid(coefficient_period_ns)

    def take(self, msg):
        bad, q = self.order.check(msg.name, msg.position)
        if bad:
            return self.refuse(bad, "joint state")
        s = stamp_to_ns(msg.header.stamp)
        self.cgrid.due(s)
        info = getattr(msg, "sample_info", None)                     # None: handed in, not received
        src = None if info is None else int(info.source_timestamp)
        return s, (q, self.vel(s * 1e-9, q), self.cgrid.latest_due, src)


class ServoInputs:
    """The coefficients and wrench a servo step at t_k uses.  ``deterministic`` (lockstep): the
    coefficients stamped at t_k's coefficient grid point (``cstamp``) and the latest wrench acquired
    <= t_k - ``delay_ns``, each the latest when it is missing, no wrench before ``from_ns`` (a tare);
    otherwise (realtime) the latest of each.  Deterministic, what a step passed is dropped (never
    what a later step may use, however far ahead the inputs run), at most LOCKSTEP_KEEP kept."""

    def __init__(self, deterministic: bool, delay_ns: int, from_ns: int, dims: tuple[int, int, dict], refuse,
                 arrived, keep_coefficients: int = 8):
        self.deterministic, self.delay_ns, self.from_ns = deterministic, delay_ns, from_ns
        self.keep = LOCKSTEP_KEEP if deterministic else keep_coefficients
        self.dims, self.refuse, self.arrived = dims, refuse, arrived      # dims: (n, m, joint index by name)
        self.coeffs: dict[int, object] = {}
        self.wrenches = WrenchBuffer(LOCKSTEP_KEEP if deterministic else 512)

    def on_coefficients(self, msg) -> None:
        try:
            self.add_coefficients(stamp_to_ns(msg.header.stamp), from_msg(msg, *self.dims))
        except ValueError as exc:
            return self.refuse("coefficients", f"coefficients: {exc}")
        self.arrived()

    def on_wrench(self, msg) -> None:
        w = wrench_vector(msg.wrench)
        if not np.all(np.isfinite(w)):
            return self.refuse("nonfinite", "wrench")
        if msg.header.frame_id not in ("ft_sensor", "tool0", "base_link", ""):
            return self.refuse("frame", f"wrench in frame {msg.header.frame_id!r}")
        self.wrenches.add(stamp_to_ns(msg.header.stamp), (msg.header.frame_id, w))
        self.arrived()

    def declare_needs(self, loop, coefficient_writers, wrench_writers, uses_wrench, run_schedule) -> None:
        """Lockstep: a step at t_k waits for the coefficients of its grid point (item[2]) while they are
        published, and -- while a force task uses the wrench (``uses_wrench(s)``, after the commands
        due at s ran) and it is published -- for the wrench the deterministic pick needs."""
        loop.need("coefficients", lambda s, x: not coefficient_writers() or x[2] in self.coeffs)
        loop.need(f"wrench acquired after t-{self.delay_ns * 1e-9:g} s (lockstep_wrench_delay)", lambda s, _: not (
            run_schedule(s) or (uses_wrench(s) and wrench_writers() and self.wrench_due(s))), hint=WRENCH_HINT)

    def add_coefficients(self, stamp: int, c) -> None:
        self.coeffs[stamp] = c
        for k in sorted(self.coeffs)[:-self.keep]:
            del self.coeffs[k]

    def latest_coefficients(self):
        return (max(self.coeffs), self.coeffs[max(self.coeffs)]) if self.coeffs else None

    def coefficients(self, cstamp: int | None):
        """(stamp, coefficients) for a step whose grid point is ``cstamp`` [ns], or None."""
        if self.deterministic and cstamp is not None:
            newest = max(self.coeffs, default=None)
            for k in [k for k in self.coeffs if k < cstamp and k != newest]:
                del self.coeffs[k]                     # steps come in stamp order: no later one uses them
            if cstamp in self.coeffs:
                return cstamp, self.coeffs[cstamp]
        return self.latest_coefficients()

    def wrench_used(self, s: int) -> bool:
        return not self.deterministic or s >= self.from_ns

    def wrench_due(self, s: int) -> bool:
        """Deterministic: may a wrench the step at ``s`` uses still arrive?"""
        return self.deterministic and self.wrench_used(s) and not self.wrenches.ready(s, self.delay_ns)

    def force(self, s: int, q, to_base):
        """(F [N, N m] the tool applies to the environment, in base axes about the tip, or None; the
        wrench's age [s]) for the step at ``s`` [ns]; ``to_base(frame, w, q)`` turns a wrench to base."""
        w = self.wrench(s)
        if w is None:
            return None, 0.0
        bad, f = to_base(w[1][0], w[1][1], q)
        return (None if bad else -f), (s - w[0]) * 1e-9         # the sensor reads env -> tool: turn the sign

    def wrench(self, s: int):
        """(stamp, (frame, w)) for a step at ``s`` [ns], or None."""
        if not self.wrench_used(s):
            return None
        if self.deterministic:
            self.wrenches.forget_before(s - self.delay_ns)
        return (self.deterministic and self.wrenches.pick(s, self.delay_ns)) or self.wrenches.latest()

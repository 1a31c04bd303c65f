"""The servo's reference blends: a value moves from ``old`` to ``new`` over ``blend_time``, no torque jump.

    a(t) = min(1, max(0, (t - t0) / T))   (T <= 0: 1),      value = (1 - a) old + a new

OpspaceServo blends four things this way: the task (Omega, Omega~ of Khatib 1987 eqs. (1)-(4) and
the gains), the force reference f_d, the goal pose (position linearly, rotation on SO(3):
R0 exp(a log(R0^T R1))) and the force law (the old and the new law's outputs, set_force_law).
T is ServoConfig.blend_time read at each evaluation (a run-time parameter that may change during a
blend), so it is an argument, not a field.  (strategies.blend.Blend runs two laws; this is a value.)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import pinocchio as pin


def lerp(old, new, a: float):
    """(1 - a) old + a new."""
    return (1 - a) * old + a * new


def lerp_pairs(old: tuple, new: tuple, a: float) -> tuple:
    """``lerp`` of each element of two tuples (e.g. (Omega, Omega~))."""
    return tuple((1 - a) * o + a * n for o, n in zip(old, new))


def lerp_pose(old: tuple, new: tuple, a: float) -> tuple:
    """(p, R): position linearly, rotation on SO(3), R0 exp(a log(R0^T R1))."""
    p0, R0 = old
    p1, R1 = new
    R = R0 @ pin.exp3(a * pin.log3(R0.T @ R1))
    return (1 - a) * p0 + a * p1, R


def lerp_task(old: tuple, new: tuple, a: float) -> tuple:
    """((Omega, Omega~), TaskGains): the selection matrices by ``lerp_pairs``, the gains by TaskGains.blend."""
    return lerp_pairs(old[0], new[0], a), old[1].blend(new[1], a)


@dataclass(frozen=True)
class Blend:
    """From ``old`` (None: nothing to blend from) to ``new``, starting at ``t0`` [s], mixed by ``mix``."""

    old: Any = None
    new: Any = None
    t0: float = -np.inf
    mix: Callable[[Any, Any, float], Any] = lerp

    def alpha(self, t: float, duration: float) -> float:
        """Weight a of ``new`` at time t [s] for a blend of ``duration`` [s] (<= 0: at once)."""
        return 1.0 if duration <= 0 or t - self.t0 >= duration else max(0.0, (t - self.t0) / duration)

    def mixed(self, a: float):
        """``mix(old, new, a)``, also at a = 1 (the formula, not ``new``)."""
        return self.mix(self.old, self.new, a)

    def at(self, t: float, duration: float):
        """The value at time t: ``new`` once a reached 1 (or with no ``old``), else the mix."""
        a = self.alpha(t, duration)
        return self.new if self.old is None or a >= 1.0 else self.mixed(a)

"""Contact environment: planes and boxes touched by the tool tip.

Penalty contact at one point (the tool tip): for penetration p >= 0 along
the surface normal n and approach speed p' = -v.n,

    F_n = max(0, k p + c p')              (unilateral spring-damper)
    F_t = -mu F_n v_t / max(|v_t|, v_eps) (Coulomb, regularised below v_eps)

F = F_n n + F_t is the force the surface applies to the tool [N, world].
Default k = 1e4 N/m (issue: up to 1e6).  The regularisation speed v_eps
keeps the explicit friction damping mu F_n / v_eps stable at the 5 kHz step.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Plane:
    """Half-space surface: solid where (x - point).normal < 0."""

    point: tuple = (0.0, 0.0, 0.0)
    """A point on the surface [m], world frame."""
    normal: tuple = (0.0, 0.0, 1.0)
    """Outward normal (normalised on use), world frame."""
    stiffness: float = 1.0e4
    """Normal stiffness k [N/m] (default 1e4, up to 1e6)."""
    damping: float = 30.0
    """Normal damping c [N s/m]."""
    friction: float = 0.3
    """Coulomb coefficient mu [-]."""

    def __post_init__(self):
        n = np.asarray(self.normal, float)
        if not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
            raise ValueError("plane normal must be a finite non-zero vector")
        if self.stiffness <= 0 or self.damping < 0 or self.friction < 0:
            raise ValueError("stiffness > 0, damping >= 0, friction >= 0 required")
        self._n = n / np.linalg.norm(n)
        self._p = np.asarray(self.point, float)

    def penetration(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(depth [m], outward normal) of point x; depth <= 0 means no contact."""
        return float(-(x - self._p) @ self._n), self._n

    def clearance(self, x: np.ndarray) -> float:
        """Distance [m] of point x from the solid (<= 0 on or inside it)."""
        return float((x - self._p) @ self._n)


@dataclass
class Box:
    """Axis-aligned solid box (rotation by ``yaw`` about world z)."""

    center: tuple = (0.5, 0.0, 0.1)
    """Box centre [m], world frame."""
    half_extents: tuple = (0.1, 0.1, 0.1)
    """Half sizes along the box axes [m]."""
    yaw: float = 0.0
    """Rotation of the box about world z [rad]."""
    stiffness: float = 1.0e4
    """Normal stiffness k [N/m]."""
    damping: float = 30.0
    """Normal damping c [N s/m]."""
    friction: float = 0.3
    """Coulomb coefficient mu [-]."""

    def __post_init__(self):
        h = np.asarray(self.half_extents, float)
        if np.any(h <= 0) or self.stiffness <= 0 or self.damping < 0 or self.friction < 0:
            raise ValueError("half_extents > 0, stiffness > 0, damping, friction >= 0")
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        self._r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self._c = np.asarray(self.center, float)
        self._h = h

    def penetration(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Depth [m] below the nearest face and that face's outward normal."""
        local = self._r.T @ (x - self._c)
        gaps = self._h - np.abs(local)          # > 0 on every axis when inside
        axis = int(np.argmin(gaps))
        n_local = np.zeros(3)
        n_local[axis] = 1.0 if local[axis] >= 0 else -1.0
        depth = float(gaps[axis]) if np.all(gaps > 0) else -1.0
        return depth, self._r @ n_local

    def clearance(self, x: np.ndarray) -> float:
        """Distance [m] of point x from the box (0 on or inside it)."""
        local = self._r.T @ (x - self._c)
        return float(np.linalg.norm(np.maximum(np.abs(local) - self._h, 0.0)))


@dataclass
class ContactState:
    """Contact at the tool tip after one step."""

    in_contact: bool = False
    """True when some surface is penetrated."""
    penetration: float = 0.0
    """Deepest penetration [m]."""
    normal_force: float = 0.0
    """Sum of normal force magnitudes [N]."""
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Total force on the tool tip [N], world frame."""


@dataclass
class ContactEnvironment:
    """A set of surfaces the tool tip can touch."""

    surfaces: list = field(default_factory=list)
    """Plane and Box objects."""
    friction_speed: float = 0.02
    """v_eps [m/s], Coulomb regularisation speed."""

    def force(self, x: np.ndarray, v: np.ndarray,
              damping_cap: float = np.inf) -> ContactState:
        """Contact force on a point at x [m] moving with v [m/s] (world).

        damping_cap [N s/m]: upper bound on the normal damping and on the
        friction slope mu F_n / v_eps.  The integrator passes ~0.5 m/dt (m:
        the smallest effective mass at the point) so the explicit damping
        stays stable (c dt / m < 2) even on the light wrist at 1e6 N/m.
        """
        st = ContactState()
        for s in self.surfaces:
            depth, n = s.penetration(x)
            if depth <= 0.0:
                continue
            vn = float(v @ n)
            fn = max(0.0, s.stiffness * depth - min(s.damping, damping_cap) * vn)
            vt = v - vn * n
            speed = float(np.linalg.norm(vt))
            v_eps = max(self.friction_speed, s.friction * fn / damping_cap)
            ft = -s.friction * fn * vt / max(speed, v_eps)
            st.force = st.force + fn * n + ft
            st.in_contact = True
            st.penetration = max(st.penetration, depth)
            st.normal_force += fn
        return st

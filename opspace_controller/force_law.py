"""The active force law F*_a of the unified law (Khatib 1987 eq. (47), Fig. 3): one slot, five strategies.

The servo (``servo.OpspaceServo``) calls its force law once per period in the task frame:

    out = law(state, ref, dt)        # StrategyOutput: out.wrench [N, N m] on the force-controlled axes
    law.integrate = False            # free motion / eq (48) transition: integrators frozen at 0
    law.set_gains(kf_p, kf_i)        # a new TaskSpec's gains;  law.set_axes(mask): its force axes
    law.reset()                      # forget integrators and filters

and applies Omega~ F*_a through J^T, adding the damping Lambda Omega~ F*_s = -Lambda Omega~ k_v,f xd
of eq (46) itself -- so every strategy here runs with its own K_v = 0 (the paper's "- K_v xd_m" is
the servo's F*_s, decoupled by Lambda).  TaskSpec.strategy picks the law (``STRATEGIES``):

    0 hybrid           feed-forward + PI (Khatib 1987 Fig 3), with the servo's eq (48) impact transition
    1 explicit force   Volpe & Khosla 1993 eqs (1)-(6): ``explicit_force_law`` names the member
                       (default integral with feed-forward, their best, Fig 13)
    2 impedance        eq (22) steady-state impedance with lm = 1 + K_fp, lmk = 0: the desired force
                       is the offset of the commanded position (equal to eq (1), their ref. [35])
    3 position         no force law: every axis position-controlled by the motion law (eq (31) ~ eq (25))
    4 impact           sec. 6.5 / Fig 15: negative-gain P -> blend -> integral, its own phases
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from opspace_controller.strategies.base import StrategyOutput, StrategyReference, StrategyState
from opspace_controller.strategies.registry import make_strategy

PHASE_FORCE = 3
"""OpspaceState.PHASE_FORCE."""

STRATEGY_HYBRID, STRATEGY_EXPLICIT_FORCE, STRATEGY_IMPEDANCE, STRATEGY_POSITION, STRATEGY_IMPACT = range(5)
"""TaskSpec.STRATEGY_* values."""

EXPLICIT_FORCE_LAWS = ("integral", "proportional", "proportional_integral", "pd_unfiltered", "pd_filtered",
                       "second_order_lowpass")
"""Members of STRATEGY_EXPLICIT_FORCE (Volpe & Khosla 1993 eqs (1)-(6)), the default first."""


class PIForceLaw:
    """F*_a = f_d + k_f,p (f_d - f) + k_f,i int (f_d - f) dt, per task axis (Khatib 1987 Fig. 3).

    f_d: desired wrench the tool applies to the environment [N, N m]; f: the measured one.  The
    integral is clamped at ``i_limit`` [N, N m] (anti-windup) and only runs while ``integrate``.
    """

    name = "pi_force"
    handles_impact = False

    def __init__(self, kf_p=0.5, kf_i=20.0, i_limit: float = 50.0):
        self.kf_p = np.broadcast_to(np.asarray(kf_p, dtype=float), (6,)).copy()
        self.kf_i = np.broadcast_to(np.asarray(kf_i, dtype=float), (6,)).copy()
        if not (np.all(np.isfinite(self.kf_p)) and np.all(self.kf_p >= 0) and np.all(np.isfinite(self.kf_i))
                and np.all(self.kf_i >= 0)):
            raise ValueError("force gains must be finite and >= 0")
        if not (np.isfinite(i_limit) and i_limit >= 0):
            raise ValueError(f"i_limit must be finite and >= 0, got {i_limit}")
        self.i_limit = float(i_limit)
        self.integral = np.zeros(6)
        """Integral of the force error times k_f,i [N, N m]."""
        self.integrate = True

    def set_gains(self, kf_p, kf_i) -> None:
        self.kf_p, self.kf_i = np.asarray(kf_p, dtype=float).copy(), np.asarray(kf_i, dtype=float).copy()

    def set_axes(self, mask) -> None:
        """Force-controlled task axes (6 flags): unused, the servo masks with Omega~."""

    def reset(self) -> None:
        self.integral[:] = 0.0

    def preload(self, wrench, state: StrategyState, ref: StrategyReference) -> None:
        """Integral set so that the law outputs ``wrench`` now (bumpless take-over)."""
        e = np.asarray(ref.f, dtype=float) - np.asarray(state.f, dtype=float)
        self.integral = np.clip(np.asarray(wrench, dtype=float) - np.asarray(ref.f, dtype=float) - self.kf_p * e,
                                -self.i_limit, self.i_limit)

    def __call__(self, state: StrategyState, ref: StrategyReference, dt: float) -> StrategyOutput:
        e = np.asarray(ref.f, dtype=float) - np.asarray(state.f, dtype=float)
        if self.integrate:
            # integral term, clamped (anti-windup)
            self.integral = np.clip(self.integral + self.kf_i * e * dt, -self.i_limit, self.i_limit)
        # F*_a = f_d + k_f,p e + k_f,i int e dt
        return StrategyOutput(wrench=np.asarray(ref.f, dtype=float) + self.kf_p * e + self.integral,
                              phase=PHASE_FORCE)


@dataclass
class StrategyOptions:
    """Node parameters of the Volpe & Khosla laws that a TaskSpec does not carry (SI units)."""

    explicit_force_law: str = "integral"
    """Member of STRATEGY_EXPLICIT_FORCE (EXPLICIT_FORCE_LAWS)."""
    kf_d: float = 0.01
    """Derivative force gain K_fd of eqs (4), (5) [s] (Fig 11: 0.01)."""
    force_filter: float = 10.0
    """Force low-pass pole a of eqs (5), (6) [rad/s] (Fig 11: 10)."""
    impact_kf_p: float = -0.5
    """Negative proportional gain of the impact phase [-] (sec. 6.5)."""
    impact_time: float = 0.15
    """Impact-phase duration [s] (Fig 15: 0.15)."""
    impact_blend: float = 0.15
    """Blend from the impact law to integral control [s] (Fig 15: 0.15)."""
    contact_force: float = 2.0
    """Impact control's contact threshold [N] (sec. 6.4: 2 N)."""


class StrategyForceLaw:
    """A Volpe & Khosla 1993 law (``opspace_controller.strategies``) in the servo's force-law slot.

    The law is built with K_v = 0 (the servo's F*_s damps); TaskSpec k_f,p / k_f,i map to the
    law's K_fp / K_fi (their eqs (1)-(3)); ``integrate = False`` restarts the law every period
    (integrators and filters held at their initial state: the feed-forward f_c plus the
    proportional part remain, as for PIForceLaw).  Impact control keeps its own phase sequence
    (``handles_impact``): the servo then skips its eq (48) transition and reports the law's phase.
    """

    def __init__(self, strategy: int, kf_p, kf_i, i_limit: float, options: StrategyOptions | None = None):
        self.strategy, self.opt, self.i_limit = int(strategy), options or StrategyOptions(), float(i_limit)
        self.handles_impact = self.strategy == STRATEGY_IMPACT
        self._mask = np.array([False, False, True, False, False, False])
        self.integrate = True
        self.set_gains(kf_p, kf_i)

    @property
    def name(self) -> str:
        return self.law.name

    def _build(self):
        o, kp, ki = self.opt, self._kf_p, self._kf_i
        lim = self.i_limit if self.i_limit > 0 else np.inf
        if self.strategy == STRATEGY_EXPLICIT_FORCE:
            law = o.explicit_force_law
            gains = {"proportional": dict(k_fp=kp), "integral": dict(k_fi=ki, limit=lim),
                     "proportional_integral": dict(k_fp=kp, k_fi=ki, limit=lim, feedforward=True),
                     "pd_unfiltered": dict(k_fp=kp, k_fd=o.kf_d), "pd_filtered": dict(k_fp=kp, k_fd=o.kf_d,
                                                                                      a=o.force_filter),
                     "second_order_lowpass": dict(k=o.force_filter * ki, a=o.force_filter, feedforward=True)}
            if law not in gains:
                raise ValueError(f"explicit_force_law {law!r} is not one of {EXPLICIT_FORCE_LAWS}")
            return make_strategy(STRATEGY_EXPLICIT_FORCE, law=law, k_v=0.0, **gains[law])
        if self.strategy == STRATEGY_IMPEDANCE:
            # eq (22): lm = Lambda M^-1 = 1 + K_fp, lmc = 0 (the servo damps), lmk = 0 on force axes
            return make_strategy(STRATEGY_IMPEDANCE, lm=1.0 + kp, lmc=0.0, lmk=0.0)
        if self.strategy == STRATEGY_IMPACT:
            return make_strategy(STRATEGY_IMPACT, motion=make_strategy("cartesian_pd", k_p=0.0, k_v=0.0),
                                 force_axes=self._mask, contact_force=o.contact_force, t_impact=o.impact_time,
                                 t_blend=o.impact_blend, k_fp_impact=o.impact_kf_p, k_fi=ki, k_v=0.0)
        raise ValueError(f"strategy {self.strategy} has no force law here")

    def set_gains(self, kf_p, kf_i) -> None:
        """New K_fp, K_fi (6 each): the law is rebuilt, its integral carried over (no jump)."""
        self._kf_p = np.broadcast_to(np.asarray(kf_p, dtype=float), (6,)).copy()
        self._kf_i = np.broadcast_to(np.asarray(kf_i, dtype=float), (6,)).copy()
        old = getattr(self, "law", None)
        self.law = self._build()
        if old is not None and hasattr(old, "integral") and hasattr(self.law, "integral"):
            self.law.integral = old.integral.copy()

    def set_axes(self, mask) -> None:
        """Force-controlled task axes (6 flags; impact control detects contact on them)."""
        mask = np.asarray(mask, dtype=bool).reshape(6)
        if not np.array_equal(mask, self._mask):
            self._mask = mask.copy()
            if self.handles_impact:
                self.law = self._build()

    def reset(self) -> None:
        self.law.reset()

    def preload(self, wrench, state, ref) -> None:
        fn = getattr(self.law, "preload", None)
        self.law.reset()
        if fn is not None:
            fn(np.asarray(wrench, dtype=float), state, ref)

    def __call__(self, state: StrategyState, ref: StrategyReference, dt: float) -> StrategyOutput:
        if not self.integrate:
            self.law.reset()
        out = self.law(state, ref, dt)
        return StrategyOutput(wrench=out.wrench, phase=out.phase if self.handles_impact else PHASE_FORCE)


def make_force_law(strategy: int, kf_p, kf_i, i_limit: float, options: StrategyOptions | None = None):
    """The force law of TaskSpec ``strategy`` (ValueError for ids without one: see STRATEGIES)."""
    if strategy == STRATEGY_HYBRID:
        return PIForceLaw(kf_p, kf_i, i_limit)
    return StrategyForceLaw(strategy, kf_p, kf_i, i_limit, options)


STRATEGIES = {STRATEGY_HYBRID: "hybrid (Khatib 1987 eq. (47), PI force law)",
              STRATEGY_EXPLICIT_FORCE: "explicit force (Volpe & Khosla 1993 eqs (1)-(6))",
              STRATEGY_IMPEDANCE: "impedance, steady state (Volpe & Khosla 1993 eq (22))",
              STRATEGY_POSITION: "position (every axis motion-controlled)",
              STRATEGY_IMPACT: "impact control (Volpe & Khosla 1993 sec. 6.5, Fig 15)"}
"""TaskSpec.strategy ids served by opspace_controller -> what each runs."""

"""The servo's phases and their transitions (OpspaceState.PHASE_*).

    free motion --contact--> impact (eq. (48) for impact_time) --> force control
        ^                                                             |
        +------- below switch_off (hybrid switching, bidirectional) --+
    any --hold (stale input, fault, mode hold)--> fault --next controlled step--> free motion, as above

Contact: |f| along Omega~ above ``contact_force`` (then Khatib 1987 eq. (48), F_a = Lambda Omega~ F*_s,
for ``impact_time``), or a HybridSwitch's hysteresis evaluated at its own rate (Volpe & Khosla 1993
sec. 6.4).  A force law with ``handles_impact`` (Volpe & Khosla's impact control, sec. 6.5) skips
eq. (48), keeps force control once entered (unidirectional) and reports its own IMPACT / BLEND / FORCE.
Entering force control resets the force law.
"""
from __future__ import annotations

import numpy as np

from opspace_controller.strategies.hybrid import HybridSwitch

PHASE_FREE_MOTION, PHASE_IMPACT, PHASE_BLEND, PHASE_FORCE, PHASE_FAULT = 0, 1, 2, 3, 255
"""OpspaceState.PHASE_* (PHASE_FAULT: holding, see ``hold_reason``)."""


def constrained_flags(contact_locked: np.ndarray, phase: int) -> np.ndarray:
    """JointTorqueCommand.constrained per joint: the joints a tip contact locks (robot data, masked by
    ``constrained_in_contact``) in the force phase only -- in the impact phase the tip still bounces and
    the locked-link compensators cost the integral law 8 more bounces at 0.5 m/s (issue 31)."""
    return contact_locked & (phase == PHASE_FORCE)


class PhaseMachine:
    """``phase``, the start of the impact transition ``impact_t0`` [s] and the hybrid ``switch``."""

    def __init__(self):
        self.phase, self.impact_t0 = PHASE_FREE_MOTION, None
        self.switch: HybridSwitch | None = None       # bidirectional hybrid switch (new_switch)

    def new_switch(self, on: float, off: float, contact_force: float, rate_hz: float) -> HybridSwitch | None:
        """The HybridSwitch for thresholds on / off [N] (None when both are 0: contact above
        ``contact_force``, unidirectional), starting in force mode when the current phase is controlled
        in force.  Not installed: the caller assigns ``switch``.  ValueError unless 0 <= off < on."""
        if not (on > 0 or off > 0):
            return None
        switch = HybridSwitch(on if on > 0 else contact_force, off, bidirectional=off > 0, rate_hz=rate_hz)
        switch.in_force = self.switch.in_force if self.switch is not None else \
            self.phase not in (PHASE_FREE_MOTION, PHASE_FAULT)
        return switch

    def hold(self) -> None:
        """The servo holds: fault phase, no impact transition running."""
        self.phase, self.impact_t0 = PHASE_FAULT, None

    def update(self, t: float, Omega_t6: np.ndarray, f6: np.ndarray, law, contact_force: float,
               impact_time: float) -> int:
        """The phase at time t [s] for Omega~ (6 x 6), the measured wrench f6 and the force law ``law``
        (reset on entering force control)."""
        if self.phase == PHASE_FAULT:
            self.phase = PHASE_FREE_MOTION
        if np.trace(Omega_t6) < 1e-9:
            self.phase = PHASE_FREE_MOTION
            return self.phase
        f_dir = float(np.linalg.norm((Omega_t6 @ f6)[:3]))
        impact_time = 0.0 if law.handles_impact else impact_time
        if self.switch is not None:                         # Volpe & Khosla sec. 6.4 hysteresis
            was = self.switch.in_force
            now = self.switch.update(t, f_dir)
            if was and not now and law.handles_impact:
                self.switch.in_force = now = True           # impact control is unidirectional (sec. 6.5)
            if was and not now:                             # below switch_off: back to free motion
                self.phase, self.impact_t0 = PHASE_FREE_MOTION, None
                law.reset()
                return self.phase
            entering = now and self.phase == PHASE_FREE_MOTION
        else:
            entering = self.phase == PHASE_FREE_MOTION and f_dir > contact_force
        if entering:
            self.phase, self.impact_t0 = (PHASE_IMPACT, t) if impact_time > 0 else (PHASE_FORCE, None)
            if self.phase == PHASE_FORCE:
                law.reset()
        if self.phase == PHASE_IMPACT and t - self.impact_t0 >= impact_time:  # eq. (48) for impact_time
            self.phase = PHASE_FORCE
            law.reset()
        return self.phase

"""Actuator torque/speed limit, Lawrence 1988 eq (2-2).

A DC motor behind a current amplifier delivers the commanded torque tau
only inside the band |tau + beta_o w| < tau_o; outside it the delivered
torque slides along the constraint lines:

    tau' = tau_a + beta_o w            (2-1)
    tau' = clip(tau + beta_o w, -tau_o, tau_o)   (2-2)

so tau_a = clip(tau + beta_o w, -tau_o, tau_o) - beta_o w.
"""
from __future__ import annotations

import numpy as np


def delivered_torque(tau_cmd: np.ndarray, speed: np.ndarray, tau_o: np.ndarray,
                     beta_o: np.ndarray) -> np.ndarray:
    """Delivered motor torque tau_a [N m] for command tau_cmd [N m] at motor
    speed [rad/s], stall torque tau_o [N m], back-EMF beta_o [N m s/rad];
    Lawrence eqs (2-1), (2-2)."""
    bw = beta_o * speed
    return np.minimum(np.maximum(tau_cmd + bw, -tau_o), tau_o) - bw   # clip, faster

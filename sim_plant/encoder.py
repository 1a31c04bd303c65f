"""Incremental motor encoder: quantisation of the motor angle."""
from __future__ import annotations

import numpy as np


def quantise_angle(theta_m: np.ndarray, counts_per_rev: np.ndarray) -> np.ndarray:
    """Motor angle [rad] as read by an encoder of ``counts_per_rev`` counts
    per revolution: floor to the last whole count (an incremental counter)."""
    lsb = 2.0 * np.pi / counts_per_rev
    return np.floor(theta_m / lsb) * lsb

"""Joint torque sensor data (Pfeffer, Khatib & Hake 1989 sec. II, Table II), sized per joint.

Read by the simulator (``sim_plant.torque_sensor`` models the sensor with these numbers) and
by the torque servo (eq (18): gamma = V_s / g_s).

Sizing model (strain-gauge sensor): a joint's sensor is Pfeffer's joint-3 sensor with a flexure
sized to the joint.  The bridge, amplifier and ADC are the same, so every figure in volts stays:
the +-10 V range, the 2 mV noise, the 28.6 mV hysteresis loop (0.29 % of full scale) and the
relative gain variation.  Only the gain g_s = adc_range / full_scale changes, so noise and
hysteresis in N m scale with the full scale.  The full scale is the joint's peak torque
(motor stall torque x gear ratio) times Pfeffer's ratio for joint 3: 62.9 N m of 90 N m
(``FULL_SCALE_OF_PEAK``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robot_models.drives import pfeffer_joint3


@dataclass
class TorqueSensorParams:
    """Parameters of one joint torque sensor + its ADC channel."""

    gain: float = 0.159
    """g_s [V/(N m)], nominal sensitivity (Pfeffer Table II: 1.59e-1)."""
    hysteresis: float = 0.18
    """Total width of the hysteresis loop [N m] (section II: 28 mV = 0.18 N m)."""
    gain_variation: float = 0.08
    """Peak-to-peak relative gain change over ``variation_span`` [-] (8 %)."""
    variation_span: float = np.deg2rad(270.0)
    """Joint travel [rad] over which ``gain_variation`` occurs (270 deg)."""
    noise_std: float = 2.0e-3
    """Output noise, standard deviation [V] (~0.013 N m)."""
    adc_bits: int = 12
    """ADC resolution [bits]; 0 disables quantisation."""
    adc_range: float = 10.0
    """ADC full scale +-adc_range [V]; output saturates there."""

    def __post_init__(self):
        if self.gain <= 0 or self.hysteresis < 0 or self.noise_std < 0:
            raise ValueError("gain > 0, hysteresis >= 0, noise_std >= 0 required")
        if self.adc_bits < 0 or self.adc_range <= 0 or self.variation_span <= 0:
            raise ValueError("adc_bits >= 0, adc_range > 0, variation_span > 0 required")

    @property
    def full_scale(self) -> float:
        """Torque at the ADC limit, adc_range / g_s [N m] (Table II: 62.9 N m)."""
        return self.adc_range / self.gain

    def scaled(self, factor: float) -> "TorqueSensorParams":
        """The same electronics on a flexure ``factor`` times as strong [-]: full scale and the
        hysteresis width [N m] times ``factor``, the gain divided by it; volts unchanged."""
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"factor must be finite and > 0, got {factor!r}")
        return replace(self, gain=self.gain / factor, hysteresis=self.hysteresis * factor)

    @classmethod
    def ideal(cls) -> "TorqueSensorParams":
        """Noise-free, hysteresis-free, linear, unquantised sensor."""
        return cls(hysteresis=0.0, gain_variation=0.0, noise_std=0.0, adc_bits=0)


def peak_torque(drive) -> float:
    """Peak link-side torque of a joint's drive, stall torque x gear ratio [N m] (PUMA joint 3:
    "maximum motor torque, 90 N m", Pfeffer sec. II)."""
    return float(drive.stall_torque * drive.gear_ratio)


def sized_torque_sensors(drives, reference: TorqueSensorParams | None = None,
                         reference_drive=None) -> list[TorqueSensorParams]:
    """One sensor per drive: ``reference`` (Table II) scaled by peak_torque(drive) /
    peak_torque(reference_drive) (module docstring).  ``reference_drive`` defaults to Pfeffer's joint
    3, whose own sensor is then exactly ``reference``."""
    reference = reference if reference is not None else TorqueSensorParams()
    peak_ref = peak_torque(reference_drive if reference_drive is not None else pfeffer_joint3())
    return [reference.scaled(peak_torque(d) / peak_ref) for d in drives]


FULL_SCALE_OF_PEAK = TorqueSensorParams().full_scale / peak_torque(pfeffer_joint3())
"""Pfeffer's joint 3: sensor full scale 62.9 N m over the 90 N m peak motor torque [-] (0.70)."""

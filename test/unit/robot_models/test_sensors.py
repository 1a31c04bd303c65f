"""Joint torque sensors sized to their joints (robot_models.sensors, issue 31)."""
import numpy as np
import pytest

from robot_models import (FULL_SCALE_OF_PEAK, TorqueSensorParams, peak_torque, pfeffer_joint3, puma560_drives,
                          sized_torque_sensors)


def test_joint3_keeps_table_ii_and_every_figure_in_volts_stays():
    ref = TorqueSensorParams()
    sized = sized_torque_sensors(puma560_drives())
    assert sized[2] == ref                                        # Pfeffer's own sensor, bit for bit
    for s in sized:
        assert (s.noise_std, s.adc_range, s.adc_bits, s.gain_variation) == (
            ref.noise_std, ref.adc_range, ref.adc_bits, ref.gain_variation)
        assert s.hysteresis * s.gain == pytest.approx(ref.hysteresis * ref.gain, rel=1e-12)   # 28.6 mV loop
        assert s.hysteresis / s.full_scale == pytest.approx(0.18 / 62.89, rel=1e-3)        # 0.29 % FS


def test_full_scale_follows_each_joints_peak_torque():
    drives = puma560_drives()
    fs = np.array([s.full_scale for s in sized_torque_sensors(drives)])
    peaks = np.array([peak_torque(d) for d in drives])
    assert fs == pytest.approx(FULL_SCALE_OF_PEAK * peaks, rel=1e-12)
    assert FULL_SCALE_OF_PEAK == pytest.approx(62.89 / 90.0, rel=1e-3)
    assert fs[1] > 120.0 and np.all(fs[3:] < 25.0)                 # the shoulder's 182 N m, the wrist's ~30 N m
    # the wrist's noise and hysteresis in N m are a third of joint 3's
    assert np.all(np.array([s.noise_std / s.gain for s in sized_torque_sensors(drives)[3:]]) < 0.005)


def test_scaled_refuses_a_bad_factor():
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError):
            TorqueSensorParams().scaled(bad)
    assert sized_torque_sensors([pfeffer_joint3()] * 2) == [TorqueSensorParams()] * 2

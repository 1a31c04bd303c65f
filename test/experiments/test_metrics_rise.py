"""experiments.common.metrics.rise_time: the 10-90 % rise of a sampled step, crossings interpolated."""
import numpy as np
import pytest

from experiments.common.metrics import rise_time


def test_a_ramp_sampled_at_5_ms_gives_its_exact_rise():
    t = np.arange(0.0, 0.1, 0.005)                                   # 200 Hz samples
    y = -10.0 - 10.0 * np.clip((t - 0.010) / 0.0217, 0.0, 1.0)      # -10 -> -20 N in 21.7 ms, linear
    assert rise_time(t, y, -10.0, -20.0) == pytest.approx(0.8 * 0.0217, abs=1e-12)
    # counted in whole samples the same record reads 15 ms (3 periods): the old figure's 5 ms grain
    a = (y + 10.0) / -10.0
    assert t[np.argmax(a >= 0.9)] - t[np.argmax(a >= 0.1)] == pytest.approx(0.015)


def test_never_reaching_90_percent_is_nan_and_a_first_sample_above_10_percent_counts_from_it():
    t = np.linspace(0.0, 1.0, 11)
    assert np.isnan(rise_time(t, 0.5 * t, 0.0, 1.0))
    assert rise_time(t, np.minimum(0.2 + t, 1.0), 0.0, 1.0) == pytest.approx(0.7)

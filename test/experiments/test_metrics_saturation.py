"""experiments.common.metrics.saturation: the share of amplifier commands at the limit and their spread,
the chatter figure of the demo summary (issue 31)."""
import numpy as np

from experiments.common.metrics import saturation


def test_share_at_the_limit_per_joint_and_std():
    u = np.array([[10.0, 0.0, -10.0], [-9.995, 1.0, 9.0], [3.0, -1.0, -10.0], [-10.0, 0.0, 10.0]])
    share, std = saturation(u, [10.0, 10.0, 10.0])
    np.testing.assert_array_equal(share, [0.75, 0.0, 0.75])          # 9.995 V is within 1e-3 of 10 V
    np.testing.assert_allclose(std, u.std(axis=0))
    share, _ = saturation(u, [10.0, 1.0, 20.0])                       # per-joint limits
    np.testing.assert_array_equal(share, [0.75, 0.5, 0.0])


def test_no_samples_is_nan_not_zero():
    share, std = saturation(np.zeros((0, 6)), 10.0)
    assert share.shape == (6,) and np.isnan(share).all() and np.isnan(std).all()

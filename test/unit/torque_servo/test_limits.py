"""Safety limits on the commanded joint torque (torque_servo.limits): clip and rate limit, flagged."""
import numpy as np
import pytest

from torque_servo.limits import CommandLimiter


def test_clip_and_rate_limit_in_closed_form():
    lim = CommandLimiter([10.0, 5.0], [100.0, 1000.0], 2)
    tau, c, r = lim(0.0, [20.0, -2.0])                 # first command: clipped only
    np.testing.assert_array_equal(tau, [10.0, -2.0])
    assert c.tolist() == [True, False] and not r.any()
    tau, c, r = lim(0.01, [-10.0, 3.0])                # 10 ms: at most 1 N m / 10 N m of change
    np.testing.assert_allclose(tau, [9.0, 3.0])
    assert r.tolist() == [True, False] and not c.any()
    tau, _, r = lim(0.01, [0.0, 0.0])                  # same instant: no change allowed
    np.testing.assert_allclose(tau, [9.0, 3.0])
    assert r.all()


def test_no_limits_pass_the_command_through():
    lim = CommandLimiter([], [], 3)
    x = np.array([1e3, -1e3, 0.5])
    for t in (0.0, 0.001):
        tau, c, r = lim(t, x)
        np.testing.assert_array_equal(tau, x)
        assert not c.any() and not r.any()


@pytest.mark.parametrize("bad", [[1.0], [0.0, 1.0], [float("nan"), 1.0], [-1.0, 2.0]])
def test_bad_limits_are_refused(bad):
    with pytest.raises(ValueError):
        CommandLimiter(bad, [], 2)

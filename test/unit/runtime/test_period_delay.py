"""force_graph.delay.PeriodDelay: n whole periods late, ``initial`` before, pass-through at n = 0."""
import pytest

from force_graph.delay import PeriodDelay


@pytest.mark.parametrize("n", [0, 1, 3])
def test_a_value_comes_out_n_calls_later(n):
    d = PeriodDelay(n, "init")
    out = [d(k) for k in range(8)]
    assert out == ["init"] * n + list(range(8 - n))
    d.reset()
    assert [d(k) for k in range(n + 1)] == ["init"] * n + [0]


@pytest.mark.parametrize("n", [-1, 1.5])
def test_only_whole_non_negative_periods(n):
    with pytest.raises(ValueError, match="whole number"):
        PeriodDelay(n, 0.0)

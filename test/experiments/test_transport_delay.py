"""The realtime graph's transport delay on the two-level controller (experiments.khatib1987.inprocess).

In realtime the plant applies the torque servo's answer to sample t_k from t_k when it came within
the period, or a period late when it did not (a loaded machine).  With the paper's design delay
(0.4 ms) one period of transport delay puts the shoulder into a saturated limit cycle; designed
for half a period more (torque_servo ``transport_delay``, what `fgraph up` sets in realtime), the
arm holds still with 0 and with 1 period of delay.
"""
import numpy as np
import pytest

from experiments.khatib1987 import inprocess as ip
from robot_models import PUMA560_Q_TOOL_DOWN as Q_START

HALF_PERIOD = 0.5 * ip.PERIOD


def _shoulder_torque_spread(transport_periods: int, design_s: float) -> np.ndarray:
    """Std of the opspace servo's joint torque commands 1-3 [N m] over the second half of 1.2 s of
    holding the start pose (no force task, no contact)."""
    run = ip.run(lambda t: 0.0, 1.2, q0=np.array(Q_START), contact=False, z_force=False,
                 transport_periods=transport_periods, transport_design_s=design_s)
    return run.tau[len(run.tau) // 2:, :3].std(axis=0)


@pytest.mark.parametrize("transport", [0, 1])
def test_designed_for_half_a_period_more_the_arm_holds_with_0_and_1_period_of_delay(transport):
    spread = _shoulder_torque_spread(transport, HALF_PERIOD)
    assert spread.max() < 1.0, spread


def test_the_paper_design_limit_cycles_with_one_period_of_transport_delay():
    assert _shoulder_torque_spread(0, 0.0).max() < 1.0          # lockstep timing: still
    spread = _shoulder_torque_spread(1, 0.0)
    assert spread[0] > 10.0, spread                             # joint 1 hunts at tens of N m

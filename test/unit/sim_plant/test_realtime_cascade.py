"""A realtime plant that once runs long must not be left a period behind for good.

With each period costing 0.7 T, two periods stepped in one tick run past the next deadline.  When
the period timer skipped a passed deadline, a single 1.5 T hiccup made the next tick step two
periods, which ran past the next deadline, which was skipped again ... -- a cascade of double steps,
each one a deadline miss (seen in the graph: runs of 10 misses in a row).  The plant's next tick is
when its next period falls due, at once if that has passed: it is back on its grid within a few
periods."""
import time

import pytest

from sim_plant.node import SimPlantNode

T = 0.02                               # control period [s]: sleeps of 0.7 T are far above the timer's jitter


@pytest.mark.timing      # wall-clock: sleeps against the period timer (beside a busy process: 50 late of 60)
def test_one_long_step_does_not_leave_the_plant_a_period_behind(domain_id):
    node = SimPlantNode(["--ros-args", "-p", "mode:=realtime", "-p", f"control_period:={T}",
                         "-p", "answer_wait:=0.0", "-p", "robot:=rig_free"])
    try:
        step, hiccup, st = node.plant.step_control_period, {"at": 20}, node.stepping

        def slow_step(u, period):                 # every period costs 0.7 T, period 20 another 1.5 T
            time.sleep(0.7 * T + (1.5 * T if st.k == hiccup["at"] else 0.0))
            return step(u, period)
        node.plant.step_control_period = slow_step
        node.spin(until=lambda: st.k >= hiccup["at"] - 1, timeout=10)
        before = node.diagnostics.counters["overruns"]
        node.spin(until=lambda: st.k >= hiccup["at"] + 60, timeout=10)
        late_periods = node.diagnostics.counters["overruns"] - before
        behind = (time.monotonic() - st.anchor) / T - st.k
    finally:
        node.destroy()
    assert late_periods <= 6, late_periods        # the hiccup's own; a cascade: about one per period
    assert behind < 1.0, behind                   # back on its grid

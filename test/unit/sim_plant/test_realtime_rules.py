"""The realtime plant's pure stepping rules (sim_plant.build): catch-up, the amplifier watchdog and
the deadline-miss count."""
from sim_plant.build import catch_up, command_fresh, deadline_misses

T_NS = 2_000_000                      # 500 Hz control period [ns]
TIMEOUT_NS = 3 * T_NS                 # the node's default command_timeout: 3 periods


def test_a_catch_up_burst_holds_the_command_of_the_newest_published_state():
    """After a 50 ms stall the plant steps 25 periods in one tick; a controller that answered the
    newest published state t_k cannot have answered t_k+1.. (never published in between), so its
    command is fresh for the whole burst.  Judging each period of the burst by its own time (the
    rule before) zeroed 22 of them: the arm lost its torque at every stall of a loaded machine."""
    k, epoch = 100, 0
    lag, late, dropped = catch_up(elapsed_s=(k + 25) * 0.002 + 1e-4, period_s=0.002, k=k, max_catchup=25)
    assert (lag, late, dropped) == (25, 24, 0)
    latest = (epoch + k * T_NS, [1.0])                       # the answer to the newest published state
    assert command_fresh(latest, epoch + k * T_NS, TIMEOUT_NS)
    per_period_rule = sum(abs(epoch + (k + i) * T_NS - latest[0]) <= TIMEOUT_NS for i in range(lag))
    assert per_period_rule == 4                               # what the per-period rule kept: 4 of 25


def test_a_dead_controller_times_out_and_a_future_stamp_is_not_fresh():
    assert not command_fresh(None, 10 * T_NS, TIMEOUT_NS)                         # no command yet
    assert command_fresh((7 * T_NS, [0.0]), 10 * T_NS, TIMEOUT_NS)                # 3 periods old: fresh
    assert not command_fresh((7 * T_NS - 1, [0.0]), 10 * T_NS, TIMEOUT_NS)       # older: 0 V
    assert not command_fresh((14 * T_NS, [0.0]), 10 * T_NS, TIMEOUT_NS)          # far ahead of the plant


def test_deadline_misses_are_the_periods_stepped_without_the_answer_to_their_own_state():
    t_ref = 10 * T_NS                                          # the newest state published
    assert deadline_misses((t_ref, [0.0]), t_ref, 1) == 0      # answered in time
    assert deadline_misses((t_ref - T_NS, [0.0]), t_ref, 1) == 1   # the previous answer held: a miss
    assert deadline_misses(None, t_ref, 1) == 1                # nobody answers
    assert deadline_misses((t_ref, [0.0]), t_ref, 3) == 2      # a burst: only the first was published
    assert deadline_misses((t_ref + 5 * T_NS, [0.0]), t_ref, 1) == 0   # stamped later (by hand): current
    assert deadline_misses((t_ref, [0.0]), t_ref, 0) == 0      # nothing stepped

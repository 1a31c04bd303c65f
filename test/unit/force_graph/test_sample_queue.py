"""force_graph.lockstep.SampleQueue: a realtime digital loop steps once per sample, in order."""
from force_graph.diagnostics import Diagnostics
from force_graph.lockstep import SampleQueue


def _queue(backlog=8):
    d = Diagnostics(node=None)
    return SampleQueue(d, backlog=backlog), d.counters


def test_every_sample_is_taken_once_in_order_and_an_empty_tick_is_idle():
    q, counts = _queue()
    for k in range(3):
        q.put(k)
    assert q.take_all() == [0, 1, 2]
    assert q.take_all() == []                      # no sample is used twice (the old rule reused the last)
    assert counts["idle_ticks"] == 1 and counts["missed_samples"] == 0
    q.put(3)
    assert q.take_all() == [3]


def test_more_than_the_backlog_between_two_ticks_drops_the_oldest_and_counts_them():
    q, counts = _queue(backlog=4)
    for k in range(10):
        q.put(k)
    assert q.take_all() == [6, 7, 8, 9]
    assert counts["missed_samples"] == 6

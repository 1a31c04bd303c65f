"""force_graph.control_loop.ControlLoop, the one execution-mode mechanism of the controller nodes
(issue 28): lockstep answers every sample once, oldest first, when its inputs are in, so the steps
are a function of the samples only -- not of the order inputs arrive in; realtime steps at once
(sample trigger) or on the newest sample at the timer (timer trigger)."""
import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from force_graph.control_loop import ControlLoop, Side
from force_graph.node import Node

T = 2_000_000  # sample period [ns]


@pytest.fixture
def node(domain_id):
    n = Node("control_loop_test", domain_id=domain_id, install_signal_handlers=False)
    yield n
    n.destroy()


class Steps:
    def __init__(self):
        self.steps, self.holds = [], []

    def step(self, s, t, item):
        self.steps.append((s, t, item))

    def hold(self, s, item):
        self.holds.append(s)


def _lockstep_side_loop(node, wait_s=10.0, publishers=1):
    rec = Steps()
    loop = ControlLoop(node, "lockstep", lambda s, t, x: rec.step(s, t, (x, side.at(s)[0])), trigger="sample",
                       wait_s=wait_s)
    side = Side(loop, "joint_states", lambda: publishers)
    return loop, side, rec


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.permutations([True] * 6 + [False] * 6))
def test_lockstep_steps_do_not_depend_on_how_the_inputs_interleave(node, takes):
    """Samples come in stamp order (one plant, reliable), and so do the joint states; how the two
    streams interleave is up to the processes: the steps must not depend on it."""
    loop, side, rec = _lockstep_side_loop(node)
    k_sample = k_side = 0
    for sample in takes:
        if sample:
            loop.sample(k_sample * T, f"u{k_sample}")
            k_sample += 1
        else:
            side.put(k_side * T, f"q{k_side}")
            k_side += 1
    assert rec.steps == [(k * T, k * T * 1e-9, (f"u{k}", f"q{k}")) for k in range(6)]


def test_lockstep_waits_for_a_side_input_only_while_someone_publishes_it(node):
    loop, side, rec = _lockstep_side_loop(node, publishers=0)
    loop.sample(0, "u0")                                  # nobody publishes joint states: not waited for
    assert rec.steps == [(0, 0.0, ("u0", None))]


def test_lockstep_duplicate_samples_are_dropped_and_counted(node):
    loop, side, rec = _lockstep_side_loop(node)
    before = node.diagnostics.counters["duplicate_samples"]
    side.put(0, "q0")
    loop.sample(0, "u0")
    loop.sample(0, "again")
    assert [s for s, _, _ in rec.steps] == [0]
    assert node.diagnostics.counters["duplicate_samples"] == before + 1


def test_lockstep_a_sample_that_waited_too_long_is_answered_and_counted(node):
    loop, side, rec = _lockstep_side_loop(node, wait_s=0.05)
    before = node.diagnostics.counters["lockstep_wait_timeouts"]
    loop.sample(0, "u0")                                  # its joint state never comes
    assert rec.steps == []
    deadline = time.monotonic() + 5.0
    while not rec.steps and time.monotonic() < deadline:
        loop.answers.poll(timeouts=True)
    assert rec.steps == [(0, 0.0, ("u0", None))]
    assert node.diagnostics.counters["lockstep_wait_timeouts"] == before + 1


def test_lockstep_timer_loop_steps_its_grid_and_holds_in_between(node):
    rec = Steps()
    loop = ControlLoop(node, "lockstep", rec.step, trigger="timer", rate=200.0, hold=rec.hold)   # 5 ms grid
    for k in range(8):
        loop.sample(k * T, k)
    assert [s // T for s, _, _ in rec.steps] == [0, 3, 5]        # floor(t_k / 5 ms) moved
    assert [s // T for s in rec.holds] == [1, 2, 4, 6, 7]


def test_realtime_sample_loop_steps_at_once_on_the_node_clock(node):
    rec = Steps()
    loop = ControlLoop(node, "realtime", rec.step, trigger="sample")
    t0 = node.now()
    loop.sample(5 * T, "u")
    (s, t, item), = rec.steps
    assert (s, item) == (5 * T, "u") and t0 <= t <= node.now()


def test_realtime_timer_loop_steps_the_newest_sample_once(node):
    rec = Steps()
    loop = ControlLoop(node, "realtime", rec.step, trigger="timer", rate=100.0)
    loop.tick()
    loop.sample(0, "a")
    loop.sample(T, "b")
    loop.tick()
    loop.tick()                                           # nothing new: no second step
    assert [(s, x) for s, _, x in rec.steps] == [(T, "b")]
    rep = ControlLoop(node, "realtime", rec.step, trigger="timer", rate=100.0, repeat=True)
    rep.sample(2 * T, "c")
    rep.tick()
    rep.tick()
    assert [x for _, _, x in rec.steps] == ["b", "c", "c"]


def test_bad_mode_or_trigger_is_refused(node):
    with pytest.raises(ValueError, match="mode"):
        ControlLoop(node, "turbo", lambda *a: None)
    with pytest.raises(ValueError, match="trigger"):
        ControlLoop(node, "realtime", lambda *a: None, trigger="timer")      # a timer needs a rate

"""JointOrder over a stream of messages: its cached permutation (kept while the names repeat) must
give what reordering each message from scratch gives, whatever the sequence of names."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from force_graph.joints import JointOrder

NAMES = ["a", "b", "c"]


def _reference(names, values, limit):
    """Each message judged alone, by the definitions in joints.py's docstring."""
    if len(values) != 3 or (names and len(names) != 3):
        return "length", None
    if not all(math.isfinite(x) for x in values):
        return "nonfinite", None
    if limit is not None and any(abs(x) > limit for x in values):
        return "range", None
    if names:
        if set(names) != set(NAMES) or len(set(names)) != 3:
            return "names", None
        return None, [values[names.index(n)] for n in NAMES]
    return None, list(values)


_message = st.tuples(
    st.sampled_from([[], ["a", "b", "c"], ["c", "a", "b"], ["b", "a", "c"], ["a", "a", "b"], ["a", "b", "x"],
                     ["a", "b"]]),
    st.lists(st.one_of(st.floats(-10, 10), st.sampled_from([math.nan, math.inf, 1e9])), min_size=2, max_size=4),
    st.sampled_from([None, 5.0]))


@settings(max_examples=60, deadline=None, database=None)
@given(stream=st.lists(_message, min_size=1, max_size=12))
def test_a_stream_of_messages_is_judged_as_each_alone(stream):
    order = JointOrder(NAMES)
    for names, values, limit in stream:
        reason, v = order.check(names, values, limit)
        want_reason, want = _reference(names, values, limit)
        assert reason == want_reason, (names, values, limit)
        if want is not None:
            assert v.tolist() == want


def test_the_permutation_follows_a_change_of_names():
    order = JointOrder(NAMES)
    assert order.check(["c", "a", "b"], [3.0, 1.0, 2.0])[1].tolist() == [1.0, 2.0, 3.0]
    assert order.check(["c", "a", "b"], [6.0, 4.0, 5.0])[1].tolist() == [4.0, 5.0, 6.0]   # cached
    assert order.check(["b", "c", "a"], [2.0, 3.0, 1.0])[1].tolist() == [1.0, 2.0, 3.0]   # changed
    assert order.check(["a", "b", "c"], np.array([1.0, 2.0, 3.0]))[1].tolist() == [1.0, 2.0, 3.0]
    assert order.check(["a", "b", "b"], [1.0, 2.0, 3.0])[0] == "names"


def test_select_picks_our_joints_out_of_a_larger_message():
    order = JointOrder(["a", "b", "c"])
    assert order.select(["x", "c", "a", "b"], [9.0, 3.0, 1.0, 2.0])[1].tolist() == [1.0, 2.0, 3.0]
    assert order.select([], [1.0, 2.0, 3.0])[1].tolist() == [1.0, 2.0, 3.0]         # no names: our order
    assert order.select(["a", "b"], [1.0, 2.0]) == ("names", None)                   # c missing
    assert order.select(["a", "a", "b", "c"], [1.0, 1.0, 2.0, 3.0]) == ("names", None)
    assert order.select(["a", "b", "c"], [1.0, 2.0]) == ("length", None)
    assert order.select([], [1.0, 2.0]) == ("length", None)
    assert order.select(["x", "a", "b", "c"], [np.nan, 1.0, 2.0, 3.0])[1].tolist() == [1.0, 2.0, 3.0]  # not ours
    assert order.select(["a", "b", "c"], [1.0, np.inf, 3.0]) == ("nonfinite", None)

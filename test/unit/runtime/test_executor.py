"""The node executor, both kinds (``waitset`` and ``listener``, the default), in one process over
real DDS on a test-unique domain: callbacks never concurrent and on the spinning thread, timers
drift-free (exactly once per period on a stepped sim clock; on the period grid on the wall clock),
shutdown wakes a blocked spin, queued work (deadline callbacks, ``deliver``) runs on the executor.
No wall-clock rates or latencies are asserted; every wait is on a condition with a timeout."""

import threading
import time

import pytest

from force_graph import node as node_mod, qos
from force_graph.clock import NS, ns_to_stamp
from force_graph.node import ENV_EXECUTOR, Node

EXECUTORS = ["waitset", "listener", "paced"]
WRENCH = "geometry_msgs/msg/WrenchStamped"


def _wait(node_or_none, predicate, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        if node_or_none is not None:
            node_or_none.spin_once(0.01)
        else:
            threading.Event().wait(0.005)
    return True


class _Spinner:
    """Spin ``node`` on ``threads`` threads until stopped (the executor must still serialise)."""

    def __init__(self, node, threads=1):
        self.node = node
        self.threads = [threading.Thread(target=node.spin, daemon=True) for _ in range(threads)]
        self.idents = set()

    def __enter__(self):
        for t in self.threads:
            t.start()
        self.idents = {t.ident for t in self.threads}
        return self

    def __exit__(self, *exc):
        self.node.shutdown()
        for t in self.threads:
            t.join(10)
        assert not any(t.is_alive() for t in self.threads)


def test_executor_choice_is_validated_and_env_selects(domain_id, monkeypatch):
    with pytest.raises(ValueError, match="executor"):
        Node("bad_exec", domain_id=domain_id, executor="threads", install_signal_handlers=False)
    monkeypatch.setenv(ENV_EXECUTOR, "listener")
    with Node("env_exec", domain_id=domain_id, install_signal_handlers=False) as n:
        assert n.executor == "listener"
    monkeypatch.delenv(ENV_EXECUTOR)
    monkeypatch.setattr(node_mod, "_process_default", "listener")
    with Node("default_exec", domain_id=domain_id, install_signal_handlers=False) as n:
        assert n.executor == "listener"  # a Node inside another program
    seen = []

    def build(argv):
        n = Node("proc_exec", domain_id=domain_id, args=argv, install_signal_handlers=False)
        seen.append(n.executor)
        return n
    assert node_mod.main_wrapper(build, ["--help"]) == 0
    assert seen == ["listener"]  # a node process too (bursts into KEEP_LAST readers: see main_wrapper)


@pytest.mark.parametrize("executor", EXECUTORS)
def test_callbacks_never_concurrent_and_on_the_spinning_threads(domain_id, executor):
    """Two flooded topics and a 2 ms timer, the node spun from two threads at once: at most one
    callback is ever running, and every callback runs on a spinning thread (no listener thread)."""
    n_each = 400
    with Node("conc_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("conc_sub", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        state = {"active": 0, "max_active": 0, "threads": set(), "a": 0, "b": 0, "timer": 0}
        lock = threading.Lock()

        def body(key):
            with lock:
                state["active"] += 1
                state["max_active"] = max(state["max_active"], state["active"])
                state["threads"].add(threading.get_ident())
            x = 0
            for i in range(200):  # some work with the GIL released and re-taken in between
                x += i
            with lock:
                state[key] += 1
                state["active"] -= 1
        keep_all = qos.DEFAULT.replace(history=qos.KEEP_ALL)
        node.create_subscription(WRENCH, "/exec/a", lambda m: body("a"), keep_all)
        node.create_subscription(WRENCH, "/exec/b", lambda m: body("b"), keep_all)
        node.create_timer(0.002, lambda: body("timer"))
        pa = pub_node.create_publisher(WRENCH, "/exec/a", keep_all)
        pb = pub_node.create_publisher(WRENCH, "/exec/b", keep_all)
        assert _wait(None, lambda: pa.matched_count and pb.matched_count)
        with _Spinner(node, threads=2) as sp:
            msg = pa.msg_type()
            for _ in range(n_each):
                pa.publish(msg)
                pb.publish(msg)
            assert _wait(None, lambda: state["a"] == n_each and state["b"] == n_each and state["timer"] >= 5)
            idents = sp.idents
        assert state["max_active"] == 1
        assert state["threads"] <= idents


@pytest.mark.parametrize("executor", EXECUTORS)
def test_sim_time_timer_fires_once_per_period_without_drift(domain_id, executor):
    """/clock stepped by 3 ms, timer period 10 ms: the k-th firing serves deadline t0 + k * 10 ms
    (a timer re-armed from its firing time would fall behind: 15, 27, 39 ms ... instead of 15, 24, 33)."""
    with Node("clock_src", domain_id=domain_id, install_signal_handlers=False) as src, \
            Node("sim_timer", domain_id=domain_id, executor=executor, install_signal_handlers=False,
                 parameter_overrides={"use_sim_time": True}) as node:
        clock_pub = src.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK)
        fired_at = []
        tm = node.create_timer(0.010, lambda: fired_at.append(node.now_ns()))
        assert _wait(None, lambda: clock_pub.matched_count)
        step, msg = 3_000_000, clock_pub.msg_type()
        period = 10_000_000
        with _Spinner(node):
            ns_to_stamp(step, msg.clock)  # the timer arms at the first /clock the executor sees
            assert _wait(None, lambda: (clock_pub.publish(msg), tm._next is not None)[1], 10)
            first = tm._next
            assert first == step + period
            for k in range(2, 61):  # sim time 6 ms ... 180 ms
                ns_to_stamp(k * step, msg.clock)
                assert _wait(None, lambda: (clock_pub.publish(msg), node.now_ns() == k * step)[1], 10)
                t = k * step
                expected = 0 if t < first else (t - first) // period + 1
                assert _wait(None, lambda: len(fired_at) == expected, 10), (k, fired_at)
        deadlines = [first + period * i for i in range(len(fired_at))]
        assert len(fired_at) == 17  # deadlines 13, 23, ... 173 ms
        assert all(d <= f < d + step for f, d in zip(fired_at, deadlines))
        assert tm.stats.overruns == 0


@pytest.mark.parametrize("executor", EXECUTORS)
def test_wall_timer_stays_on_its_period_grid(domain_id, executor):
    """A 5 ms timer whose callback works 0-3 ms: every firing starts at or after a deadline of the
    grid d0 + k * period, and fired + skipped ticks account for every grid deadline before it."""
    with Node("wall_timer", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        period = 5_000_000
        seen = []
        tm = None

        def cb():
            seen.append((time.monotonic_ns(), tm._next, tm.stats.overruns))
            busy_until = time.monotonic_ns() + (len(seen) % 4) * 1_000_000
            while time.monotonic_ns() < busy_until:
                pass
        tm = node.create_timer(period / NS, cb)
        d0 = tm._next
        node.spin(until=lambda: len(seen) >= 60, timeout=30)
        assert len(seen) >= 60
        for i, (start, deadline, skipped) in enumerate(seen):
            assert start >= deadline
            # the i-th firing serves grid deadline number i + (ticks skipped so far): no slip
            assert deadline - d0 == (i + skipped) * period


@pytest.mark.parametrize("executor", EXECUTORS)
def test_shutdown_wakes_a_blocked_spin(domain_id, executor):
    """spin() with nothing to do and no timeout returns once another thread calls shutdown()."""
    with Node("idle", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        node.spin_once(0)  # activate (parameter services) before blocking
        t = threading.Thread(target=node.spin_once, args=(None,), daemon=True)
        t.start()
        assert not _wait(None, lambda: not t.is_alive(), 0.3)  # blocked: nothing to do
        node.shutdown()
        t.join(5)
        assert not t.is_alive()
        t2 = threading.Thread(target=node.spin, daemon=True)
        t2.start()
        t2.join(5)  # already shut down: returns at once
        assert not t2.is_alive()


@pytest.mark.parametrize("executor", EXECUTORS)
def test_queued_work_runs_on_the_executor(domain_id, executor):
    """deliver() from another thread and a QoS deadline callback both run on the spinning thread."""
    with Node("q_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("q_sub", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        got, missed, threads = [], [], set()
        profile = qos.watchdog(qos.DEFAULT, 0.02)

        def on_msg(m):
            threads.add(threading.get_ident())
            got.append(m.wrench.force.z)
        sub = node.create_subscription(WRENCH, "/exec/q", on_msg, profile,
                                       on_deadline_missed=lambda n: (threads.add(threading.get_ident()),
                                                                     missed.append(n)))
        pub = pub_node.create_publisher(WRENCH, "/exec/q", profile)
        assert _wait(None, lambda: pub.matched_count)
        from force_graph import cdr
        msg = pub.msg_type()
        msg.wrench.force.z = 7.0
        with _Spinner(node) as sp:
            threading.Thread(target=sub.deliver, args=(cdr.serialize(msg), None)).start()
            assert _wait(None, lambda: got == [7.0])
            pub.publish(msg)  # one real sample, then silence: the deadline passes
            assert _wait(None, lambda: len(got) == 2 and missed)
            assert threads <= sp.idents


def test_prefer_executor_moves_a_listener_node_to_paced_losing_nothing(domain_id, monkeypatch):
    """A node built on the listener that prefers "paced" (what realtime nodes do) keeps the
    samples its listener queued before the first spin and takes the later ones from the wait-set,
    in order; an explicit choice (executor= or $FG_EXECUTOR) is never overridden."""
    monkeypatch.delenv(ENV_EXECUTOR, raising=False)
    keep_all = qos.DEFAULT.replace(history=qos.KEEP_ALL)
    with Node("pref_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("pref_sub", domain_id=domain_id, install_signal_handlers=False) as node:
        got = []
        node.create_subscription(WRENCH, "/exec/pref", lambda m: got.append(int(m.wrench.force.x)), keep_all)
        pub = pub_node.create_publisher(WRENCH, "/exec/pref", keep_all)
        assert _wait(None, lambda: pub.matched_count)
        msg = pub.msg_type()
        for k in range(50):  # before the switch: taken by the listener, queued
            msg.wrench.force.x = float(k)
            pub.publish(msg)
        assert _wait(None, lambda: len(node._queue) == 50)
        assert node.executor == "listener"
        node.prefer_executor("paced")
        node.create_timer(0.002, lambda: None)  # paced: samples are taken when a timer falls due
        assert node.executor == "paced" and node._ws > 0
        for k in range(50, 100):
            msg.wrench.force.x = float(k)
            pub.publish(msg)
        assert _wait(node, lambda: len(got) == 100)
        assert got == list(range(100))
        with pytest.raises(RuntimeError, match="before the first spin"):
            node._executor_chosen = False
            node.executor = "listener"
            node.prefer_executor("waitset")
    with Node("pref_explicit", domain_id=domain_id, executor="listener", install_signal_handlers=False) as n:
        n.prefer_executor("waitset")
        assert n.executor == "listener"
    monkeypatch.setenv(ENV_EXECUTOR, "listener")
    with Node("pref_env", domain_id=domain_id, install_signal_handlers=False) as n:
        n.prefer_executor("waitset")
        assert n.executor == "listener"
    with Node("pref_bad", domain_id=domain_id, install_signal_handlers=False) as n, \
            pytest.raises(ValueError, match="executor"):
        n.prefer_executor("threads")


@pytest.mark.parametrize("executor", EXECUTORS)
def test_polled_subscription_gives_the_newest_sample_and_runs_no_callback(domain_id, executor):
    with Node("poll_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("poll_sub", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        with pytest.raises(ValueError, match="polled"):
            node.create_subscription(WRENCH, "/exec/poll", lambda m: None, polled=True)
        with pytest.raises(ValueError, match="polled"):
            node.create_subscription(WRENCH, "/exec/poll", None)
        sub = node.create_subscription(WRENCH, "/exec/poll", None, qos.DEFAULT.replace(depth=1), polled=True)
        pub = pub_node.create_publisher(WRENCH, "/exec/poll")
        assert _wait(None, lambda: pub.matched_count)
        assert sub.take_latest() is None
        msg = pub.msg_type()
        for k in range(5):
            msg.wrench.force.x = float(k)
            pub.publish(msg)
        newest = []
        assert _wait(node, lambda: (newest.append(sub.take_latest()), newest[-1] is not None
                                    and newest[-1].wrench.force.x == 4.0)[1])
        assert not node._queue and sub.take_latest() is None  # nothing queued for the executor, all taken


@pytest.mark.parametrize("polled,history", [(True, False), (True, True), (False, False)])
def test_an_input_is_polled_or_called_back_with_one_callback(domain_id, polled, history):
    """``create_input``: polled, ``poll()`` hands the callback the newest sample (or, with history,
    each one in order) and nothing runs between polls; not polled, the callback runs per sample and
    ``poll()`` hands nothing more."""
    with Node("in_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("in_sub", domain_id=domain_id, install_signal_handlers=False) as node:
        got = []
        sub = node.create_input(WRENCH, "/exec/input", lambda m: got.append(m.wrench.force.x),
                                qos.DEFAULT.replace(depth=10), polled=polled, history=history)
        assert sub.polled == polled and sub.qos.depth == (1 if polled and not history else 10)
        pub = pub_node.create_publisher(WRENCH, "/exec/input")
        assert _wait(None, lambda: pub.matched_count)
        msg = pub.msg_type()
        for k in range(5):
            msg.wrench.force.x = float(k)
            pub.publish(msg)
        if not polled:
            assert _wait(node, lambda: len(got) == 5) and sub.poll() == 0 and got == [0.0, 1.0, 2.0, 3.0, 4.0]
            return
        seen = []
        assert _wait(node, lambda: (seen.append(sub.poll()), got and got[-1] == 4.0)[1])
        if history:
            assert got == [0.0, 1.0, 2.0, 3.0, 4.0]
        else:
            assert len(got) == sum(seen) and got == sorted(got)      # only newest samples, never one twice
        node.spin_once(0.05)
        assert sub.poll() == 0 and not node._queue                   # all taken; nothing ran between polls


@pytest.mark.parametrize("executor", ["paced", "waitset"])
def test_paced_takes_samples_only_when_a_timer_falls_due(domain_id, executor):
    """"paced": a sample published just after a 0.3 s timer fired waits for its next firing (the
    callback runs when the timer is due, right before it); "waitset" runs it as it arrives."""
    with Node("pace_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node, \
            Node("pace_sub", domain_id=domain_id, executor=executor, install_signal_handlers=False) as node:
        events, due_at_sample = [], []
        tm = node.create_timer(0.3, lambda: events.append("timer"))

        def on_sample(m):
            events.append("sample")
            due_at_sample.append(tm.time_until_due() <= 0)
        node.create_subscription(WRENCH, "/exec/pace", on_sample)
        pub = pub_node.create_publisher(WRENCH, "/exec/pace")
        assert _wait(None, lambda: pub.matched_count)
        with _Spinner(node):
            for k in range(3):
                n_timer = events.count("timer")
                assert _wait(None, lambda: events.count("timer") > n_timer)  # just fired
                pub.publish(pub.msg_type())
                assert _wait(None, lambda: events.count("sample") == k + 1)
        if executor == "paced":
            assert due_at_sample == [True] * 3
            assert all(events[i + 1] == "timer" for i, e in enumerate(events[:-1]) if e == "sample")
        else:
            assert due_at_sample == [False] * 3



def test_a_writer_gone_with_samples_still_queued_leaves_sources(domain_id):
    """A lockstep input asks "may a sample still come?" as ``Subscription.sources``: matched writers
    plus samples received and not yet called back.  A player that published and exited leaves its
    last samples in the listener's queue: until they are handed over, the input still has sources
    (answering "no writer" then had stepped a sample without the coefficients queued behind it)."""
    with Node("src_sub", domain_id=domain_id, executor="listener", install_signal_handlers=False) as node:
        got = []
        sub = node.create_subscription(WRENCH, "/exec/src", lambda m: got.append(m.wrench.force.z), qos.LOCKSTEP_INPUTS)
        assert sub.sources == 0
        with Node("src_pub", domain_id=domain_id, install_signal_handlers=False) as pub_node:
            pub = pub_node.create_publisher(WRENCH, "/exec/src", qos.LOCKSTEP_INPUTS)
            assert _wait(None, lambda: pub.matched_count and sub.publisher_count)
            msg = pub.msg_type()
            for k in range(5):
                msg.wrench.force.z = float(k)
                pub.publish(msg)
            assert pub.wait_for_acks(10.0)
            assert _wait(None, lambda: sub.sources == 1 + 5)    # the writer and five queued samples
        assert _wait(None, lambda: sub.publisher_count == 0)
        assert sub.sources == 5 and got == []                   # the writer went; its samples did not
        assert _wait(node, lambda: len(got) == 5) and sub.sources == 0 and got == [0.0, 1.0, 2.0, 3.0, 4.0]

"""pytest plugin: launch-free integration tests of a force_graph graph (``docs/testing.md``).

Installed with the package (entry point ``pytest11``), so any test in any folder has the fixtures:

- ``domain_id``: a DDS domain id unique to the test, set as ``ROS_DOMAIN_ID`` for it and its children;
  ``module_domain_id`` for a module's shared runs (not set in the environment);
- ``graph``: a :class:`TestGraph` on that domain: ``start(executable, params=, namespace=, remaps=)``
  starts a node as its own process, ``up(preset, mode)`` the whole graph as ``fgraph up`` does,
  ``wait_for_topic`` / ``wait_for_nodes`` until matched; every process it started is stopped at the
  end, and on a failed test the nodes' last log lines are printed with the failure;
- ``probe``: a :class:`Probe` node on the same domain: ``publish(topic, msg)``, ``wait_for(topic,
  predicate, timeout)`` (the message), ``collect(topic, seconds)``, and ``run_for(seconds)`` of plant
  time in a lockstep graph (``plant_time()``: the latest ``/clock``).

The project's loopback-only DDS configuration is applied to the test process and every child
(``force_graph.dds_config``): nothing a test starts talks beyond this machine.  Under pytest-xdist
(``-n N``) each worker draws its domain ids from its own share of 1..200, and a worker's tests that
take no fixture run on a domain of their own (201 + worker) instead of 0.
"""
from __future__ import annotations

import itertools
import os
import time
from typing import Any, Callable

import pytest

from . import dds_config, plugins

DOMAIN_IDS = 200
"""Test domains are 1..DOMAIN_IDS, shared out among the xdist workers; 201.. are the workers' own."""
MAX_DOMAIN_ID = 232
"""The largest DDS domain id of the default port mapping."""
_ids = None
LOG_LINES_ON_FAILURE = 30


def xdist_worker() -> tuple[int, int]:
    """(index, count) of this pytest-xdist worker; (0, 1) in a run without workers."""
    name = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1))
    index = int(name[2:]) if name.startswith("gw") and name[2:].isdigit() else 0
    return index % count, count


def _reserve(domain: int) -> bool:
    return dds_config.reserve_domain(domain)


def release_domain_id(domain: int) -> None:
    """Give a reserved domain back (the process's exit does it too)."""
    dds_config.release_domain(domain)


def next_domain_id() -> int:
    """The next free domain of this worker's share (ids ``1 + index + count * j``, from a pid-dependent
    start), reserved machine-wide until ``release_domain_id`` or the process's exit: two workers of
    one run never collide, nor do two concurrent runs."""
    global _ids
    index, count = xdist_worker()
    share = DOMAIN_IDS // count
    if _ids is None:
        _ids = itertools.count(os.getpid() % share)
    for _ in range(share):
        domain = 1 + index + count * (next(_ids) % share)
        if _reserve(domain):
            return domain
    raise RuntimeError(f"no free test domain among {share} ids: held here or by other test runs on this machine")


def pytest_configure(config) -> None:
    dds_config.ensure_config()       # this process and every child: the loopback-only configuration
    index, count = xdist_worker()
    if count > 1 and dds_config.ENV_DOMAIN not in os.environ:
        # a worker's fixture-less tests: a domain of its own (not the shared 0), free machine-wide
        own = next((d for d in range(DOMAIN_IDS + 1, MAX_DOMAIN_ID + 1) if _reserve(d)), DOMAIN_IDS + 1 + index)
        os.environ[dds_config.ENV_DOMAIN] = str(own)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, f"_fg_rep_{rep.when}", rep)      # read by ``graph``'s teardown


@pytest.fixture
def domain_id(monkeypatch):
    """A DDS domain id unique to this test (on this machine), exported as ROS_DOMAIN_ID while it runs."""
    value = next_domain_id()
    monkeypatch.setenv(dds_config.ENV_DOMAIN, str(value))
    yield value
    release_domain_id(value)


@pytest.fixture(scope="module")
def module_domain_id():
    """A domain id for a module's shared graph runs (passed explicitly; the environment is not changed)."""
    value = next_domain_id()
    yield value
    release_domain_id(value)


class TestGraph:
    """``force_graph.launch.Graph`` plus the whole-graph bring-up; its log lines in ``lines``."""

    __test__ = False                  # not a test class

    def __init__(self, domain_id: int):
        from .launch import Graph
        self.lines: list[str] = []
        self._g = Graph(domain_id, log=self._keep)

    def _keep(self, name: str, line: str) -> None:
        self.lines.append(f"[{name}] {line}")

    @property
    def log(self) -> Callable[[str, str], None]:
        """The ``(name, line)`` callback the processes' output goes to (for another Graph beside it)."""
        return self._keep

    def __getattr__(self, name: str):  # start, start_command, wait_for_topic, wait_for_nodes, stop, ...
        return getattr(self._g, name)

    def up(self, preset: str = "paper", mode: str = "lockstep", config=None, timeout: float = 60.0) -> dict:
        """The whole graph as ``fgraph up --preset P --mode M [--config C]`` starts it (the plant last,
        stepping at once in lockstep); returns the parameters each node was given."""
        bringup = plugins.load(plugins.BRINGUP, "graph")      # force_graph_bringup.up, above the runtime
        params = bringup.graph_parameters(preset, config, mode)
        bringup.start_nodes(self._g, params, timeout=timeout)
        bringup.wait_up(self._g, timeout=timeout)
        return params

    def output(self, name: str | None = None) -> str:
        """The log lines of the node started as ``name`` (all nodes: None)."""
        return "\n".join(line for line in self.lines if name is None or line.startswith(f"[{name}]"))


@pytest.fixture
def graph(domain_id, request):
    """Node processes on the test's domain, stopped at the end of the test."""
    g = TestGraph(domain_id)
    try:
        yield g
    finally:
        g.stop_all()
        rep = getattr(request.node, "_fg_rep_call", None)
        if rep is not None and rep.failed and g.lines:
            print(f"\n--- last {LOG_LINES_ON_FAILURE} log lines of the graph ---\n"
                  + "\n".join(g.lines[-LOG_LINES_ON_FAILURE:]))


def _resolve(topic: str) -> str:
    from . import names
    return names.resolve(topic)


class Probe:
    """A node of the test's own: publishes commands, waits for and collects messages.

    Topics are subscribed on first use with a profile that matches their publishers (best effort if
    any is, transient local if all are) and a deep history; every message received from then on is
    kept.  ``wait_for`` looks at each kept message once, in arrival order."""

    def __init__(self, domain_id: int):
        from .graph import GraphObserver
        from .node import Node
        self.node = Node(f"test_probe_{os.getpid()}", domain_id=domain_id, install_signal_handlers=False)
        self.observer = GraphObserver(domain_id)
        self._subs: dict[str, Any] = {}
        self._pubs: dict[str, Any] = {}
        self._received: dict[str, list] = {}
        self._seen: dict[str, int] = {}
        self._clock_ns: int | None = None

    def close(self) -> None:
        self.observer.close()
        self.node.destroy()

    # ----- types and subscriptions ---------------------------------------------------------------
    def _type_of(self, topic: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while True:
            types = {ep.type for ep in self.observer.publishers(topic)} | {
                ep.type for ep in self.observer.subscribers(topic)}
            if len(types) == 1:
                return types.pop()
            if len(types) > 1:
                raise AssertionError(f"{topic} carries several types {sorted(types)}: pass type=")
            if time.monotonic() > deadline:
                raise AssertionError(f"no endpoint on {topic} after {timeout:g} s (give its type= to wait "
                                     f"for a publisher that is not up yet); topics: {sorted(self.observer.topics())}")
            self.node.spin_once(0.02)

    def subscribe(self, topic: str, type: str | None = None, qos=None, timeout: float = 10.0) -> None:
        """Start keeping ``topic``'s messages now (``wait_for`` and ``collect`` do it on first use)."""
        from . import qos as qos_mod
        topic = _resolve(topic)
        if topic in self._subs:
            return
        msg_type = type or self._type_of(topic, timeout)
        profile = qos or (self.observer.adapted_qos(topic) if self.observer.publishers(topic) else
                          qos_mod.QosProfile(reliability=qos_mod.BEST_EFFORT)).replace(depth=1000)
        self._received[topic], self._seen[topic] = [], 0
        self._subs[topic] = self.node.create_subscription(msg_type, topic, self._received[topic].append, profile)

    # ----- publish -------------------------------------------------------------------------------
    def publish(self, topic: str, msg, type: str | None = None, qos=None, subscribers: int = 1,
                timeout: float = 30.0) -> None:
        """Publish ``msg`` (a message, or a dict in ``fgraph topic pub``'s YAML shape with ``type``)
        once ``subscribers`` readers have matched (AssertionError after ``timeout`` s: a node started
        just before may still be importing its law on a loaded machine)."""
        from . import qos as qos_mod
        from .convert import from_dict
        topic = _resolve(topic)
        if isinstance(msg, dict):
            if type is None:
                type = self._type_of(topic, timeout)
            msg = from_dict(type, msg, now_ns=self._clock_ns if self._clock_ns is not None else None)
        pub = self._pubs.get(topic)
        if pub is None:
            pub = self._pubs[topic] = self.node.create_publisher(msg.__class__, topic, qos or qos_mod.DEFAULT)
        if not self.node_spin(lambda: pub.matched_count >= subscribers, timeout):
            raise AssertionError(f"{pub.matched_count} of {subscribers} subscriber(s) matched {topic} "
                                 f"after {timeout:g} s")
        pub.publish(msg)

    # ----- wait and collect ----------------------------------------------------------------------
    def node_spin(self, until: Callable[[], bool], timeout: float) -> bool:
        """Spin the probe until ``until()`` or ``timeout`` s; whether it came true."""
        self.node.spin(until=until, timeout=timeout)
        return bool(until())

    def wait_for(self, topic: str, predicate: Callable[[Any], bool] | None = None, timeout: float = 10.0,
                 type: str | None = None):
        """The first message on ``topic`` (not looked at by an earlier ``wait_for``) for which
        ``predicate(msg)`` is true; AssertionError after ``timeout`` s, with what did arrive."""
        topic = _resolve(topic)
        self.subscribe(topic, type, timeout=timeout)
        got, found = self._received[topic], []

        def look() -> bool:
            while self._seen[topic] < len(got):
                msg = got[self._seen[topic]]
                self._seen[topic] += 1
                if predicate is None or predicate(msg):
                    found.append(msg)
                    return True
            return False
        if not self.node_spin(lambda: bool(found) or look(), timeout):
            last = got[-1] if got else None
            raise AssertionError(f"no message on {topic} {'' if predicate is None else 'satisfying the predicate '}"
                                 f"within {timeout:g} s ({len(got)} received; the last: {last})")
        return found[0]

    def messages(self, topic: str) -> list:
        """Every message kept on ``topic`` since it was subscribed (``subscribe``, or a first use)."""
        return list(self._received[_resolve(topic)])

    def collect(self, topic: str, seconds: float, type: str | None = None) -> list:
        """Every message on ``topic`` over the next ``seconds`` of wall time."""
        topic = _resolve(topic)
        self.subscribe(topic, type)
        start = len(self._received[topic])
        self.node.spin(timeout=seconds)
        return list(self._received[topic][start:])

    # ----- lockstep ------------------------------------------------------------------------------
    def plant_time(self) -> float:
        """The latest ``/clock`` [s] (a lockstep graph's plant time; 0 before the first)."""
        self._watch_clock()
        self.node.spin_once(0)
        return (self._clock_ns or 0) * 1e-9

    def _watch_clock(self) -> None:
        if "/clock" not in self._subs:
            from . import qos as qos_mod
            from .clock import stamp_to_ns
            self._subs["/clock"] = self.node.create_subscription(
                "rosgraph_msgs/msg/Clock", "/clock",
                lambda m: setattr(self, "_clock_ns", stamp_to_ns(m.clock)), qos_mod.CLOCK)

    def run_for(self, seconds: float, timeout: float = 120.0) -> float:
        """Let a lockstep graph run ``seconds`` of plant time from now; returns the plant time [s].
        AssertionError if it does not get there within ``timeout`` s of wall time (a stalled graph:
        the nodes' /diagnostics say what they wait for, ``waiting_for``)."""
        self._watch_clock()
        self.node.spin(until=lambda: self._clock_ns is not None, timeout=min(timeout, 30.0))
        if self._clock_ns is None:
            raise AssertionError("no /clock on the graph: is a lockstep sim_plant running?")
        end = self._clock_ns + int(round(seconds * 1e9))
        if not self.node_spin(lambda: self._clock_ns >= end, timeout):
            raise AssertionError(f"plant time {self._clock_ns * 1e-9:.4f} s after {timeout:g} s of wall time, "
                                 f"short of {end * 1e-9:.4f} s")
        return self._clock_ns * 1e-9


@pytest.fixture
def probe(domain_id):
    """A probe node on the test's domain."""
    p = Probe(domain_id)
    try:
        yield p
    finally:
        p.close()

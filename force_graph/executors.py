"""The node executors: how a node's spinning thread waits for work and runs it.

- ``"waitset"`` (as rclpy's executor with rcl_wait): ``spin``/``spin_once`` block in one DDS
  wait-set holding every subscription's read condition and a guard condition (shutdown,
  queued work, ``/clock``), with the next wall-clock timer deadline as the timeout; the
  spinning thread itself takes, decodes and dispatches the samples, so a sample costs one
  wake-up and no thread hop.  Samples wait in the reader's history until taken: a KEEP_LAST
  reader that is not spun loses the oldest, as in ROS 2.
- ``"listener"``: Cyclone's listener thread takes each sample, deserialises it and queues
  the callback; the spinning thread runs the queue (two wake-ups per sample).
- ``"paced"``: the wait-set executor, but its blocking wait is for the next timer (and queued
  work) only: the samples that arrived meanwhile are taken, in order, just before a due timer
  runs.  For a node whose work is a periodic loop on the latest inputs (every realtime node
  here): one wake-up per period instead of one per sample.  A node without timers waits for
  samples as with ``"waitset"``.

Either way due timers and callbacks run one at a time on the spinning thread (under the node's
``_exec_lock``), so a node's callbacks never run concurrently.  A ``Node`` holds one executor
(``create(name, node)``) and shares with it the queue (``_queue``, ``_cond``), the timers and the
shutdown event.
"""

from __future__ import annotations

import abc
import ctypes
import sys
from typing import TYPE_CHECKING, Callable

from . import dds_config

dds_config.ensure_config()

from cyclonedds.internal import load_cyclonedds  # noqa: E402  (after the config is applied)

from .endpoints import _ANY  # noqa: E402

if TYPE_CHECKING:
    from .endpoints import Subscription
    from .node import Node

EXECUTORS = ("waitset", "listener", "paced")
WAITSET_EXECUTORS = ("waitset", "paced")
ENV_EXECUTOR = "FG_EXECUTOR"
_DDS_INFINITY = 2**63 - 1
_PR_SET_TIMERSLACK = 29


def _reduce_timer_slack(slack_ns: int = 1000) -> None:
    """Linux coalesces a sleeping thread's wake-ups within its timer slack (default 50 us);
    1 us halves the median timer jitter of a 1 kHz loop (bench/dds_latency.py reports it)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None).prctl(_PR_SET_TIMERSLACK, slack_ns, 0, 0, 0)
        except (OSError, AttributeError):
            pass


_reduce_timer_slack()


class _DdsC:
    """The C calls of the wait-set executor, on a CDLL handle of our own (the argtypes set
    here never touch the function objects cyclonedds-python configured on its handle)."""

    def __init__(self):
        lib = ctypes.CDLL(load_cyclonedds()._name)
        ent, ret = ctypes.c_int32, ctypes.c_int32

        def fn(name, restype, *argtypes):
            f = getattr(lib, name)
            f.restype, f.argtypes = restype, list(argtypes)
            return f
        self.create_waitset = fn("dds_create_waitset", ent, ent)
        self.create_guardcondition = fn("dds_create_guardcondition", ent, ent)
        self.create_readcondition = fn("dds_create_readcondition", ent, ent, ctypes.c_uint32)
        self.waitset_attach = fn("dds_waitset_attach", ret, ent, ent, ctypes.c_ssize_t)
        self.waitset_wait = fn("dds_waitset_wait", ret, ent, ctypes.POINTER(ctypes.c_ssize_t), ctypes.c_size_t,
                               ctypes.c_int64)
        self.set_guardcondition = fn("dds_set_guardcondition", ret, ent, ctypes.c_bool)
        self.take_guardcondition = fn("dds_take_guardcondition", ret, ent, ctypes.POINTER(ctypes.c_bool))


_dds_c: _DdsC | None = None


def _c() -> _DdsC:
    global _dds_c
    if _dds_c is None:
        _dds_c = _DdsC()
    return _dds_c


class Executor(abc.ABC):
    """What every executor shares: the node's queue of callbacks (``enqueue`` and ``wake``, from any
    thread) and its timers, which ``spin_once(timeout)`` runs on the spinning thread, waiting up to
    ``timeout`` s for work; ``attach(sub, pending)`` hands it a subscription to take samples from."""

    name = ""
    waitset = False   # the spinning thread takes the subscriptions' samples
    live = False      # ... and has begun to (from the first spin on)
    _ws = 0           # the wait-set's handle (0: none)

    def __init__(self, node: Node):
        self.node = node
        self._queue = node._queue     # (callback, item), appended by any thread
        self._cond = node._cond
        self._lock = node._exec_lock
        self._shutdown = node._shutdown
        self._timers = node._timers

    @abc.abstractmethod
    def spin_once(self, timeout: float | None) -> bool:
        """Run due timers and at most the queued callbacks; wait up to ``timeout`` s for work."""

    def attach(self, sub: Subscription, pending: bool) -> None:
        """Take ``sub``'s samples on the spinning thread (``pending``: its listener queues them until
        the first spin); the listener executor takes none."""

    def enqueue(self, callback: Callable, item) -> None:
        with self._cond:
            self._queue.append((callback, item))
            self._cond.notify()

    def wake(self) -> None:
        with self._cond:
            self._cond.notify()

    def close(self) -> None:
        """The participant was deleted, and with it any wait-set and its conditions."""

    def _next_wait(self, timeout: float | None) -> float | None:
        """Seconds until the next timer deadline, at most ``timeout`` (None: no timer, no timeout)."""
        dues = [d for d in (tm.time_until_due() for tm in self._timers) if d is not None]
        if timeout is not None:
            dues.append(timeout)
        return min(dues) if dues else None

    def _run_queued(self) -> None:
        queue, run = self._queue, self.node._run_callback
        for _ in range(len(queue)):
            callback, item = queue.popleft()
            run(callback, item)

    def _run_due_timers(self) -> bool:
        ran = False
        for tm in self._timers:
            if tm.due():
                try:
                    tm.fire()
                except Exception as exc:
                    node = self.node
                    node.callback_errors += 1
                    node.diagnostics.count("callback_errors")
                    node.logger.error(f"timer callback raised {type(exc).__name__}: {exc}", throttle_s=1.0)
                ran = True
        return ran


class ListenerExecutor(Executor):
    """``"listener"``: the spinning thread waits on the node's condition for queued callbacks."""

    name = "listener"

    def spin_once(self, timeout: float | None) -> bool:
        with self._lock:
            ran = self._run_due_timers()
            if ran:
                return True
            wait = self._next_wait(timeout)
            with self._cond:
                if not self._queue and not self._shutdown.is_set() and (wait is None or wait > 0):
                    self._cond.wait(wait)
                item = self._queue.popleft() if self._queue else None
            if item is not None:
                self.node._run_callback(item[0], item[1])
                ran = True
            return self._run_due_timers() or ran


class WaitsetExecutor(Executor):
    """``"waitset"``: the spinning thread waits in a DDS wait-set and takes the samples itself."""

    name = "waitset"
    waitset = True

    def __init__(self, node: Node):
        super().__init__(node)
        c = _c()  # children of the participant: deleted with it
        participant = node.participant._ref
        self._ws = c.create_waitset(participant)
        self._guard = c.create_guardcondition(participant)
        self._ws_idle = c.create_waitset(participant)   # the guard only: "paced" waits here
        if self._ws < 0 or self._guard < 0 or self._ws_idle < 0 or c.waitset_attach(self._ws, self._guard, 0) < 0 \
                or c.waitset_attach(self._ws_idle, self._guard, 0) < 0:
            raise RuntimeError(f"cannot create the wait-set executor ({self._ws}, {self._ws_idle}, {self._guard})")
        self._ws_subs: dict[int, Subscription] = {}  # read condition handle -> subscription
        self._ws_pending: list[Subscription] = []     # still on the listener until the first spin
        self._ws_xs = (ctypes.c_ssize_t * 1)()
        self._guard_flag = ctypes.c_bool()

    def attach(self, sub: Subscription, pending: bool) -> None:
        c = _c()
        rc = c.create_readcondition(sub.reader._ref, _ANY)
        if rc < 0 or c.waitset_attach(self._ws, rc, rc) < 0:
            raise RuntimeError(f"cannot attach {sub.topic_name} to the wait-set ({rc})")
        self._ws_subs[rc] = sub
        self._ws_xs = (ctypes.c_ssize_t * (len(self._ws_subs) + 1))()
        if pending:
            self._ws_pending.append(sub)

    def enqueue(self, callback: Callable, item) -> None:
        if self._guard:
            self._queue.append((callback, item))  # deque.append is atomic
            _c().set_guardcondition(self._guard, True)
        else:  # closed: the wait-set went with the participant
            super().enqueue(callback, item)

    def wake(self) -> None:
        if self._guard:
            _c().set_guardcondition(self._guard, True)
        else:
            super().wake()

    def close(self) -> None:
        self._ws = self._ws_idle = self._guard = 0
        self._ws_subs = {}

    def start(self) -> None:
        """First spin: the subscriptions leave the listener path (what it queued runs first)."""
        self.live = True
        for sub in self._ws_pending:
            sub._listener_off()
        self._ws_pending = []

    def spin_once(self, timeout: float | None) -> bool:
        with self._lock:
            if not self.live:
                self.start()
            return self._spin(timeout)

    def _take_ready(self, rel_ns: int) -> bool:
        """Wait up to ``rel_ns`` for the wait-set, then take and dispatch what is ready."""
        c = _c()
        xs = self._ws_xs
        n = c.waitset_wait(self._ws, xs, len(xs), rel_ns)
        ran = False
        for i in range(min(n, len(xs))):
            sub = self._ws_subs.get(xs[i])
            if sub is None:  # the guard condition: reset it (the caller then looks at the queue)
                c.take_guardcondition(self._guard, self._guard_flag)
            elif sub._take_and_run():
                ran = True
        return ran

    def _spin(self, timeout: float | None) -> bool:
        ran = False
        queue = self._queue
        if queue:  # work queued by other threads (services, deadline callbacks, deliver(), start-up)
            self._run_queued()
            ran = True
        # samples that arrived before a timer fell due run before it (under use_sim_time the
        # /clock tick of t_k comes after the t_k samples, so a timer at t_k sees them)
        if self._timers and self._take_ready(0):
            ran = True
        if self._run_due_timers() or ran:
            return True
        if self._shutdown.is_set():
            return False
        wait = self._next_wait(timeout)
        rel_ns = _DDS_INFINITY if wait is None else max(0, int(wait * 1e9))
        ran = self._take_ready(rel_ns)
        if queue:
            self._run_queued()
            ran = True
        if ran and self._timers:
            self._take_ready(0)  # arrived while those callbacks ran: before the timers too
        return self._run_due_timers() or ran


class PacedExecutor(WaitsetExecutor):
    """``"paced"``: run queued work; take the samples and run the timers only when one is due;
    else sleep until the next deadline (or ``timeout``, or queued work) and look again."""

    name = "paced"

    def _spin(self, timeout: float | None) -> bool:
        if not any(tm.time_until_due() is not None for tm in self._timers):
            return super()._spin(timeout)  # no timer armed: wait for samples as "waitset" does
        ran = bool(self._queue)
        if ran:
            self._run_queued()
        if self._fire():
            return True
        if ran or self._shutdown.is_set():
            return ran
        wait = self._next_wait(timeout)
        c = _c()
        if c.waitset_wait(self._ws_idle, self._ws_xs, 1, max(0, int(wait * 1e9))) > 0:
            c.take_guardcondition(self._guard, self._guard_flag)   # woken for queued work
        if self._queue:
            self._run_queued()
            ran = True
        return self._fire() or ran

    def _fire(self) -> bool:
        if not any(tm.due() for tm in self._timers):
            return False
        self._take_ready(0)  # the samples that arrived since the last period, then the timers
        self._run_due_timers()
        return True


_CLASSES = {"listener": ListenerExecutor, "waitset": WaitsetExecutor, "paced": PacedExecutor}


def create(name: str, node: Node) -> Executor:
    """The executor called ``name`` (one of ``EXECUTORS``) for ``node``."""
    return _CLASSES[name](node)

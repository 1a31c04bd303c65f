"""The node API every force_graph node uses, on Cyclone DDS with ROS 2 wire conventions.

    node = Node("talker", args=sys.argv[1:])
    pub = node.create_publisher("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", qos.DEFAULT)
    node.create_timer(0.01, lambda: pub.publish(pub.msg_type()))
    node.spin()

Execution model (``executor``; unnamed: ``$FG_EXECUTOR``, else ``"listener"``): ``"listener"``,
``"waitset"`` or ``"paced"`` (``force_graph.executors``).  Due timers and callbacks run one at a time
on the spinning thread, so a node's callbacks never run concurrently.  A subscription created with
``inline=True`` runs its callback on the listener thread instead (lowest latency; the node then
asked for concurrency).  Endpoints: ``force_graph.endpoints``; ``main_wrapper``: ``force_graph.entry``.

Services (``create_service``) are handled through the same executor; clients
(``create_client``) get their replies on the listener thread, so ``call`` never needs the
calling node to spin. Every node serves ROS 2's parameter services (``~/get_parameters``
...) and publishes ``/parameter_events`` from its first spin on (``force_graph.param_services``).
"""

from __future__ import annotations

import collections
import os
import signal
import threading
import time
import traceback
from typing import Any, Callable

from . import dds_config, executors, msgs, names, param_services, qos as qos_mod, ros_args, scheduling
from . import services as services_mod
from .clock import Clock, SimClock, Timer, stamp_to_ns
from .diagnostics import Diagnostics
from .logging import Logger
from .params import ParameterError, Parameters, ParameterSchema

dds_config.ensure_config()

from cyclonedds.core import Policy, Qos  # noqa: E402  (after the config is applied)
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from .endpoints import TAKE_BATCH, Publisher, Subscription  # noqa: E402
from .entry import main_wrapper  # noqa: E402
from .executors import ENV_EXECUTOR, EXECUTORS, WAITSET_EXECUTORS  # noqa: E402

__all__ = ["BUILTIN_PARAMETERS", "DISCOVERY_TOPIC", "ENV_EXECUTOR", "EXECUTORS", "TAKE_BATCH", "WAITSET_EXECUTORS",
           "Node", "Publisher", "Subscription", "default_executor", "delete_participant", "main_wrapper"]


# The executor a Node gets when none is named: "listener", which goes on taking samples while the
# node does other work between spins (with "waitset" a KEEP_LAST reader not spun for a while keeps
# only the newest ``depth`` samples, as in ROS 2); see force_graph.entry.main_wrapper for the measurement.
_process_default = "listener"


def default_executor() -> str:
    """``$FG_EXECUTOR`` if set (``waitset`` or ``listener``), else ``listener``."""
    return os.environ.get(ENV_EXECUTOR, "") or _process_default


BUILTIN_PARAMETERS = ("use_sim_time", "realtime_priority")
DISCOVERY_TOPIC = "ros_discovery_info"


class Node:
    """A ROS 2-style node: one DDS participant, its endpoints, timers, parameters and logger."""

    def __init__(self, name: str, namespace: str = "", *, domain_id: int | None = None,
                 args: list[str] | None = None, parameter_overrides: dict[str, Any] | None = None,
                 install_signal_handlers: bool = True, parameter_services: bool = True,
                 executor: str | None = None, partition: str | None = None):
        """``partition``: DDS partition of every endpoint (None: ``$FG_PARTITION``, '' the default)."""
        self.executor = default_executor() if executor is None else executor
        self._executor_chosen = executor is not None or bool(os.environ.get(ENV_EXECUTOR))
        if self.executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got '{self.executor}'")
        self.ros_args = ros_args.parse(list(args or []))
        self.name = names.validate_node_name(self.ros_args.node_name_override(name) or name)
        self.namespace = names.validate_namespace(self.ros_args.namespace_override(name) or namespace)
        self.domain_id = dds_config.check_domain_id(
            dds_config.default_domain_id() if domain_id is None else domain_id)
        self._remaps = {}
        for src, dst in self.ros_args.topic_remaps(name):
            self._remaps[names.resolve(src, self.namespace, self.name)] = names.resolve(dst, self.namespace, self.name)
        overrides: dict[str, Any] = {}
        unmatched = []
        for path in self.ros_args.params_files:
            overrides.update(ros_args.load_params_file(path, self.name, self.namespace))
            unmatched.append(ros_args.unmatched_params_file(path, self.name, self.namespace))
        overrides.update(self.ros_args.params)
        overrides.update(self.ros_args.node_params.get(name, {}))
        overrides.update(parameter_overrides or {})
        self.parameters = Parameters(overrides=overrides)

        self._queue: collections.deque = collections.deque()
        self._cond = threading.Condition()
        self._exec_lock = threading.Lock()
        self._shutdown = threading.Event()
        self._signalled = False
        self._timers: list[Timer] = []
        self._topics: dict[str, Topic] = {}
        self.publishers: list[Publisher] = []
        self.subscriptions: list[Subscription] = []
        self.services: list[services_mod.Service] = []
        self.clients: list[services_mod.Client] = []
        self.callback_errors = 0
        self._want_parameter_services = parameter_services
        self.parameter_services = None  # force_graph.param_services.ParameterServices, from the first spin
        self._on_set_parameters: list[Callable] = []

        # rmw_cyclonedds announces the security enclave in the participant's USER_DATA
        self.partition = qos_mod.partition_name(partition)       # '' = the default partition (ROS 2's)
        self.participant = DomainParticipant(self.domain_id, qos=Qos(Policy.Userdata(b"enclave=/;")))
        self._writers_parent, self._readers_parent = qos_mod.partition_parents(self.participant, self.partition)
        self._executor: executors.Executor = executors.create(self.executor, self)
        self.logger = Logger(self.fully_qualified_name, level=self.ros_args.log_level or "INFO")
        for why in filter(None, unmatched):
            self.logger.warn(why)
        if self.partition:
            self.logger.info(f"DDS partition '{self.partition}' ({qos_mod.ENV_PARTITION}): "
                             "invisible to ROS 2 tools, which use the default partition")
        self.diagnostics = Diagnostics(self)
        use_sim_time = self.declare_parameter("use_sim_time", False, description="take time from /clock")
        self.clock: Clock = SimClock() if use_sim_time else Clock()
        priority = self.declare_parameter("realtime_priority", 0, range=(0, scheduling.MAX_PRIORITY), description=(
            "SCHED_FIFO priority of this node's threads (force_graph.scheduling); 0: the normal scheduler"))
        granted, self.scheduling = scheduling.apply(priority)
        self.diagnostics.values["scheduling"] = self.scheduling
        if not granted:
            self.logger.warn(f"realtime_priority {priority}: running {self.scheduling}")
        self._discovery_writer = None
        self._active = False  # announced in ros_discovery_info from the first spin on (after start-up checks)
        self.logger.attach(self.create_publisher("rcl_interfaces/msg/Log", "/rosout", qos_mod.ROSOUT,
                                                 announce=False), self)
        if use_sim_time:
            self.create_subscription("rosgraph_msgs/msg/Clock", "/clock", self._on_clock, qos_mod.CLOCK, inline=True)
        if install_signal_handlers and threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, self._on_signal)

    # ----- names -------------------------------------------------------------------------
    @property
    def fully_qualified_name(self) -> str:
        return self.namespace.rstrip("/") + "/" + self.name

    def resolve_topic(self, topic: str) -> str:
        fq = names.resolve(topic, self.namespace, self.name)
        return self._remaps.get(fq, fq)

    def _dds_topic(self, cls: type, fq_name: str) -> Topic:
        key = names.to_dds_topic(fq_name) if fq_name.startswith("/") else fq_name
        topic = self._topics.get(key)
        if topic is None:
            topic = Topic(self.participant, key, cls)
            self._topics[key] = topic
        elif topic.data_type is not cls:
            raise TypeError(f"topic {fq_name} already used with another type in this node")
        return topic

    # ----- entities ----------------------------------------------------------------------
    def create_publisher(self, msg_type, topic: str, qos: qos_mod.QosProfile = qos_mod.DEFAULT,
                         announce: bool = True) -> Publisher:
        pub = Publisher(self, msg_type, topic, qos)
        self.publishers.append(pub)
        if announce:
            self._announce()
        return pub

    def create_subscription(self, msg_type, topic: str, callback: Callable,
                            qos: qos_mod.QosProfile = qos_mod.DEFAULT, *, raw: bool = False,
                            inline: bool = False,
                            on_deadline_missed: Callable[[int], None] | None = None,
                            polled: bool = False) -> Subscription:
        """Subscribe; ``on_deadline_missed(total_count)`` runs when a ``qos.watchdog`` deadline passes.
        ``polled``: no callback (pass None), the caller takes samples with ``take_latest()``."""
        if polled != (callback is None):
            raise ValueError("a polled subscription has no callback, any other one needs one")
        sub = Subscription(self, msg_type, topic, callback, qos, raw=raw, inline=inline,
                           on_deadline_missed=on_deadline_missed, polled=polled)
        self.subscriptions.append(sub)
        self._announce()
        return sub

    def create_input(self, msg_type, topic: str, callback: Callable, qos: qos_mod.QosProfile = qos_mod.DEFAULT,
                     *, polled: bool, history: bool = False) -> Subscription:
        """An input the node either is woken by or looks at when it acts, with one callback for both.

        ``polled=False``: an ordinary subscription, ``callback`` runs for every sample (lockstep and
        sim-time nodes: each sample matters, matched to its stamp).  ``polled=True``: no wake-up per
        sample; ``sub.poll()`` hands ``callback`` the newest sample since the last poll (a KEEP_LAST(1)
        reader) or, with ``history``, every one the reader kept (depth of ``qos``), oldest first.
        ``poll()`` on a callback input does nothing, so a node calls it in every mode."""
        if not polled:
            return self.create_subscription(msg_type, topic, callback, qos)
        sub = self.create_subscription(msg_type, topic, None, qos if history else qos.replace(depth=1), polled=True)
        sub._on_poll, sub._poll_all = callback, history
        return sub

    def create_timer(self, period_s: float, callback: Callable[[], None], steady: bool = False) -> Timer:
        """``callback`` every ``period_s`` on the node's clock (sim time under ``use_sim_time``), or
        with ``steady`` on the monotonic clock (runs while sim time stands still)."""
        timer = Timer(period_s, callback, self.clock, steady)
        self._timers.append(timer)
        self._wake()
        return timer

    def create_service(self, srv_type: str, name: str, callback: Callable,
                       qos: qos_mod.QosProfile = services_mod.SERVICES) -> services_mod.Service:
        """Serve ``name`` (``~/x`` allowed): ``callback(request, response)`` returns the response;
        it runs on the node's executor like a subscription callback."""
        srv = services_mod.Service(self, srv_type, name, callback, qos)
        self.services.append(srv)
        self._announce()
        return srv

    def create_client(self, srv_type: str, name: str,
                      qos: qos_mod.QosProfile = services_mod.SERVICES) -> services_mod.Client:
        """Client of service ``name``: ``client.call(request, timeout)`` (ServiceTimeout) or ``call_async``."""
        cli = services_mod.Client(self, srv_type, name, qos)
        self.clients.append(cli)
        self._announce()
        return cli

    def add_on_set_parameters_callback(self, callback: Callable) -> Callable:
        """Run ``callback(params)`` before parameters change at run time (``~/set_parameters``,
        ``set_parameters``): ``params`` is a list of ``param_services.Parameter(name, value)``,
        already type/range checked; return None or True to accept, False or a reason (str) or
        ``(False, reason)`` or an ``rcl_interfaces/msg/SetParametersResult`` to refuse.  Apply the
        new values (e.g. start a gain blend) in the callback; they are stored after every callback
        accepted.  Only ``dynamic=True`` declarations reach a callback (others are read-only)."""
        self._on_set_parameters.append(callback)
        return callback

    def remove_on_set_parameters_callback(self, callback: Callable) -> None:
        self._on_set_parameters.remove(callback)

    def set_parameters(self, params: list, atomic: bool = False) -> list:
        """Set ``[(name, value), ...]`` as ``~/set_parameters`` would; returns one
        ``(successful, reason)`` per parameter (with ``atomic``: all or none)."""
        return param_services.set_parameters(self, params, atomic=atomic)

    @property
    def timers(self) -> list[Timer]:
        return list(self._timers)

    def declare_parameter(self, name: str, default: Any, **kw) -> Any:
        """Declare a parameter (type from default; ``unit``, ``range``, ``choices``, ``description``)."""
        return self.parameters.declare(name, default, **kw)

    def declare_parameters(self, schema: "ParameterSchema"):
        """Declare a node's whole :class:`~force_graph.params.ParameterSchema`; returns the values
        as attributes (dots become underscores)."""
        return schema.declare(self.parameters)

    def get_parameter(self, name: str) -> Any:
        return self.parameters.get(name)

    def check_parameters(self) -> None:
        """Refuse overrides that no declaration claims (call after declaring all parameters)."""
        unknown = self.parameters.undeclared_overrides(BUILTIN_PARAMETERS)
        if unknown:
            known = [*self.parameters.decls, *BUILTIN_PARAMETERS]
            raise ParameterError(f"unknown parameter(s) for node '{self.name}': "
                                 + ", ".join(u + names.did_you_mean(u, known) for u in unknown))

    def get_logger(self) -> Logger:
        return self.logger

    def now_ns(self) -> int:
        return self.clock.now_ns()

    def now(self) -> float:
        return self.clock.now()

    # ----- graph visibility (rmw_dds_common ros_discovery_info) ------------------------
    def _announce(self) -> None:
        if not self._active:
            return
        info_cls = msgs.get("rmw_dds_common/msg/ParticipantEntitiesInfo")
        gid_cls = msgs.get("rmw_dds_common/msg/Gid")
        node_cls = msgs.get("rmw_dds_common/msg/NodeEntitiesInfo")
        if self._discovery_writer is None:
            topic = self._dds_topic(info_cls, DISCOVERY_TOPIC)
            self._discovery_writer = DataWriter(
                self.participant, topic,
                qos=qos_mod.DISCOVERY.to_dds(msgs.type_hash("rmw_dds_common/msg/ParticipantEntitiesInfo")))

        def gid(entity) -> Any:
            return gid_cls(data=list(entity.guid.bytes))
        node_info = node_cls(node_namespace=self.namespace, node_name=self.name,
                             reader_gid_seq=[gid(s.reader) for s in self.subscriptions]
                             + [gid(c.reader) for c in self.services + self.clients],
                             writer_gid_seq=[gid(p.writer) for p in self.publishers]
                             + [gid(c.writer) for c in self.services + self.clients])
        self._discovery_writer.write(info_cls(gid=gid(self.participant), node_entities_info_seq=[node_info]))

    # ----- execution ---------------------------------------------------------------------
    def _on_clock(self, msg) -> None:
        self.clock.set_ns(stamp_to_ns(msg.clock))
        self._wake()

    def _on_signal(self, signum, frame) -> None:
        """SIGINT/SIGTERM.  Python runs a handler between two bytecodes of the main thread, so a
        second signal can land inside the first handler's ``Event.set`` (which holds the event's
        lock: a self-deadlock, seen with a parent-death SIGTERM); only the first one acts."""
        if self._signalled:
            return
        self._signalled = True
        self.shutdown()

    def _enqueue(self, callback: Callable, item) -> None:
        """Run ``callback(item)`` on the executor (from any thread)."""
        self._executor.enqueue(callback, item)

    def _wake(self) -> None:
        self._executor.wake()

    @property
    def _ws(self) -> int:
        """The wait-set executor's DDS wait-set (0: none)."""
        return self._executor._ws

    def prefer_executor(self, executor: str) -> None:
        """The executor this node's own mode wants, unless ``executor=`` or ``$FG_EXECUTOR``
        chose one; before the first spin only.  Realtime nodes prefer ``"paced"`` (one wake-up per
        period, no thread hand-off per sample: bench/cpu_per_message.py, bench/graph_rates.py),
        lockstep and replay the listener (no sample lost to a burst).  Only a change from the
        listener is possible: the readers made so far keep their listener until the first spin,
        then the wait-set takes them over."""
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got '{executor}'")
        if self._executor_chosen or executor == self.executor or self.executor != "listener":
            return
        if self._active:
            raise RuntimeError("the executor is chosen before the first spin")
        with self._exec_lock, self._cond:
            self.executor = executor
            self._executor = executors.create(executor, self)
            for sub in self.subscriptions:
                if not sub.inline and not sub.polled:
                    sub.waitset = True
                    self._executor.attach(sub, pending=True)

    def prefer_executor_for(self, realtime: bool) -> None:
        """``paced`` for a realtime loop on the wall clock, else the listener (see ``prefer_executor``)."""
        self.prefer_executor("paced" if realtime and not self.clock.sim else "listener")

    def _run_callback(self, callback: Callable, *args) -> None:
        try:
            callback(*args)
        except Exception as exc:  # a failing callback is reported, never fatal
            self.callback_errors += 1
            self.diagnostics.count("callback_errors")
            self.logger.error(f"callback {getattr(callback, '__qualname__', callback)} raised "
                              f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}", throttle_s=1.0)

    def spin_once(self, timeout: float | None = None) -> bool:
        """Run due timers and at most the queued callbacks; wait up to ``timeout`` s for work."""
        if not self._active:
            self._active = True
            if self._want_parameter_services and self.parameter_services is None:
                self.parameter_services = param_services.ParameterServices(self)
            self._announce()
            if self.scheduling != scheduling.NORMAL:
                scheduling.freeze_heap()
        return self._executor.spin_once(timeout)

    def spin(self, until: Callable[[], bool] | None = None, timeout: float | None = None) -> None:
        """Process callbacks until ``shutdown()`` (SIGINT/SIGTERM), ``until()`` is true or ``timeout`` s."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._shutdown.is_set():
            if until is not None and until():
                return
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                return
            self.spin_once(0.1 if remaining is None else min(0.1, remaining))

    @property
    def ok(self) -> bool:
        return not self._shutdown.is_set()

    def shutdown(self) -> None:
        self._shutdown.set()
        self._wake()

    def destroy(self) -> None:
        """Shut down and delete the DDS participant (and with it every endpoint)."""
        self.shutdown()
        for sub in self.subscriptions:
            sub.callback = lambda *a: None
        self.logger.detach()
        children = [s.reader for s in self.subscriptions] + [p.writer for p in self.publishers]
        children += [e for c in self.services + self.clients for e in (c.reader, c.writer)]
        children += list(self._topics.values()) + [self._discovery_writer]
        with self._exec_lock:
            delete_participant(self.participant, children)  # the wait-set and its conditions with it
            self._executor.close()
            self._executor = executors.ListenerExecutor(self)  # from now on spin_once waits on the condition

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()


def delete_participant(participant, children=()) -> None:
    """Delete a participant now (Cyclone deletes its children with it) and forget the children's
    handles, so their Python finalisers never act on a handle Cyclone may have reused."""
    registry_ = participant._entities
    for child in children:
        ref = getattr(child, "_ref", None)
        if ref is not None and registry_.get(ref) is child:
            del registry_[ref]
    ref = participant._ref
    if registry_.get(ref) is participant:
        del registry_[ref]
        participant._delete(ref)

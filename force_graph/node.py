"""The node API every force_graph node uses, on Cyclone DDS with ROS 2 wire conventions.

    node = Node("talker", args=sys.argv[1:])
    pub = node.create_publisher("geometry_msgs/msg/WrenchStamped", "/opspace/force_command", qos.DEFAULT)
    node.create_timer(0.01, lambda: pub.publish(pub.msg_type()))
    node.spin()

Execution model (``executor``; unnamed: ``$FG_EXECUTOR``, else ``"listener"``):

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

Either way due timers and callbacks run one at a time on the spinning thread, so a node's
callbacks never run concurrently.  A subscription created with ``inline=True`` runs its
callback on the listener thread instead (lowest latency; the node then asked for concurrency).

Services (``create_service``) are handled through the same executor; clients
(``create_client``) get their replies on the listener thread, so ``call`` never needs the
calling node to spin. Every node serves ROS 2's parameter services (``~/get_parameters``
...) and publishes ``/parameter_events`` from its first spin on (``force_graph.param_services``).
"""

from __future__ import annotations

import collections
import ctypes
import os
import signal
import sys
import threading
import time
import traceback
from typing import Any, Callable

from . import cdr, dds_config, msgs, names, param_services, parent, pipes, qos as qos_mod, ros_args, scheduling
from . import services as services_mod
from .clock import Clock, SimClock, Timer, stamp_to_ns
from .diagnostics import Diagnostics
from .logging import Logger
from .params import ParameterError, Parameters, ParameterSchema

dds_config.ensure_config()

from cyclonedds._clayer import ddspy_take, ddspy_write  # noqa: E402  (after the config is applied)
from cyclonedds.core import InstanceState, Listener, Policy, Qos, SampleState, ViewState  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.internal import load_cyclonedds  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
EXECUTORS = ("waitset", "listener", "paced")
WAITSET_EXECUTORS = ("waitset", "paced")
ENV_EXECUTOR = "FG_EXECUTOR"
TAKE_BATCH = 64          # samples taken per reader per wake-up (timers are checked between batches)
_DDS_INFINITY = 2**63 - 1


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


# The executor a Node gets when none is named: "listener", which goes on taking samples while the
# node does other work between spins (with "waitset" a KEEP_LAST reader not spun for a while keeps
# only the newest ``depth`` samples, as in ROS 2); see main_wrapper for the measurement.
_process_default = "listener"


def default_executor() -> str:
    """``$FG_EXECUTOR`` if set (``waitset`` or ``listener``), else ``listener``."""
    return os.environ.get(ENV_EXECUTOR, "") or _process_default
_PR_SET_TIMERSLACK = 29


def _reduce_timer_slack(slack_ns: int = 1000) -> None:
    """Linux coalesces a sleeping thread's wake-ups within its timer slack (default 50 us);
    1 us halves the median timer jitter of a 1 kHz loop (bench/dds_latency.py reports it)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            ctypes.CDLL(None).prctl(_PR_SET_TIMERSLACK, slack_ns, 0, 0, 0)
        except (OSError, AttributeError):
            pass


_reduce_timer_slack()
BUILTIN_PARAMETERS = ("use_sim_time", "realtime_priority")
DISCOVERY_TOPIC = "ros_discovery_info"


def _msg_class(msg_type) -> type:
    return msgs.get(msg_type) if isinstance(msg_type, str) else msg_type


class Publisher:
    """A DDS writer on a ROS topic. ``publish(msg)`` or ``publish_raw(cdr_bytes)``."""

    def __init__(self, node: "Node", msg_type, topic: str, profile: qos_mod.QosProfile):
        self.node = node
        self.msg_type = _msg_class(msg_type)
        self.ros_type = msgs.ros_type_of(self.msg_type)
        self.topic_name = node.resolve_topic(topic)
        self.qos = profile
        self._topic = node._dds_topic(self.msg_type, self.topic_name)
        self.writer = DataWriter(node._writers_parent, self._topic, qos=profile.to_dds(msgs.type_hash(self.ros_type)))
        self.published = 0

    def publish(self, msg) -> None:
        if not isinstance(msg, self.msg_type):
            raise TypeError(f"{self.topic_name} carries {self.ros_type}, not {type(msg).__name__}")
        self.publish_raw(cdr.serialize(msg))  # generated codec: ~10x faster than cyclonedds' own

    def publish_raw(self, cdr: bytes, timestamp_ns: int | None = None) -> None:
        """Write already-serialised CDR (with its 4-byte encapsulation header), e.g. from a bag."""
        if len(cdr) % 4:
            cdr = cdr + b"\0" * (4 - len(cdr) % 4)
        ret = ddspy_write(self.writer._ref, cdr)
        if ret < 0:
            raise RuntimeError(f"write on {self.topic_name} failed ({ret})")
        self.published += 1

    @property
    def matched_count(self) -> int:
        return len(self.writer.get_matched_subscriptions())


class Subscription:
    """A DDS reader on a ROS topic; the callback gets the message (or ``(bytes, info)`` if raw)."""

    def __init__(self, node: "Node", msg_type, topic: str, callback: Callable | None, profile: qos_mod.QosProfile,
                 raw: bool = False, inline: bool = False, on_deadline_missed: Callable[[int], None] | None = None,
                 polled: bool = False):
        self.node = node
        self.msg_type = _msg_class(msg_type)
        self.ros_type = msgs.ros_type_of(self.msg_type)
        self.topic_name = node.resolve_topic(topic)
        self.callback = callback
        self.qos = profile
        self.raw = raw
        self.inline = inline
        self.polled = polled  # no callback: the owner calls take_latest() when it wants a value
        self._on_poll: Callable | None = None      # create_input(polled=True): poll() hands samples to it
        self._poll_all = False
        self.received = 0
        self.malformed = 0
        self.deadline_missed = 0
        self.on_deadline_missed = on_deadline_missed
        self._topic = node._dds_topic(self.msg_type, self.topic_name)
        self.waitset = node.executor in WAITSET_EXECUTORS and not inline and not polled  # taken by the spinning thread
        # Until the node first spins, the listener takes and queues samples (nothing is lost to a
        # KEEP_LAST history during start-up); then the wait-set takes over (Node._start_waitset).
        live = (self.waitset and node._waitset_live) or polled
        self._listener = Listener(on_requested_deadline_missed=self._on_deadline) if live else \
            Listener(on_data_available=self._on_data, on_requested_deadline_missed=self._on_deadline)
        self.reader = DataReader(node._readers_parent, self._topic, qos=profile.to_dds(msgs.type_hash(self.ros_type)),
                                 listener=self._listener)
        self._take_args = (self.reader._ref, _ANY, TAKE_BATCH)
        if self.waitset:
            node._attach_reader(self, pending=not live)

    def _listener_off(self) -> None:
        """Wait-set executor from now on: the listener keeps only the deadline callback."""
        self.reader.set_listener(None)
        self._listener = Listener(on_requested_deadline_missed=self._on_deadline)
        self.reader.set_listener(self._listener)

    def _on_data(self, reader) -> None:  # Cyclone's listener thread
        try:
            samples = ddspy_take(reader._ref, _ANY, 256)
        except Exception:  # entity deleted during shutdown
            return
        if isinstance(samples, int):
            return
        for data, info in samples:
            if info.valid_data:
                self.deliver(data, info)

    def _on_deadline(self, reader, status) -> None:  # Cyclone's listener thread
        """QoS deadline watchdog: no sample within the profile's ``deadline`` (see ``qos.watchdog``)."""
        self.deadline_missed = int(status.total_count)
        self.node.diagnostics.count(f"deadline_missed{self.topic_name}")
        if self.on_deadline_missed is not None:
            self.node._enqueue(self.on_deadline_missed, self.deadline_missed)

    def _decode(self, data: bytes, info):
        """The callback's argument for one sample, or None (malformed CDR counted and dropped)."""
        self.received += 1
        if self.raw:
            return (data, info)
        try:
            item = cdr.deserialize(self.msg_type, data)
        except Exception as exc:  # malformed CDR never takes the node down
            self.malformed += 1
            self.node.diagnostics.count(f"malformed_cdr{self.topic_name}")
            self.node.get_logger().warn(f"dropped malformed {self.ros_type} on {self.topic_name}: {exc}",
                                        throttle_s=1.0)
            return None
        item.sample_info = info
        return item

    def deliver(self, data: bytes, info) -> None:
        """Hand one serialised sample to the callback (malformed CDR is counted and dropped);
        from any thread: it runs on the node's executor (at once if ``inline``)."""
        item = self._decode(data, info)
        if item is None:
            return
        if self.inline:
            self.node._run_callback(self.callback, item)
        else:
            self.node._enqueue(self.callback, item)

    def take_latest(self):
        """Polled subscription: the newest valid sample that arrived since the last call (decoded,
        as the callback would get it), or None.  No wake-up per sample: a status display's view
        of a fast topic (use a KEEP_LAST(1) profile)."""
        try:
            samples = ddspy_take(*self._take_args)
        except Exception:  # entity deleted during shutdown
            return None
        valid = [] if isinstance(samples, int) else [s for s in samples if s[1].valid_data]
        self.received += max(len(valid) - 1, 0)  # _decode counts the one it decodes
        return self._decode(*valid[-1]) if valid else None

    def take_new(self) -> list:
        """Polled subscription: every valid sample that arrived since the last call (decoded, oldest
        first; malformed ones counted and dropped) -- what the reader's history kept of them."""
        try:
            samples = ddspy_take(*self._take_args)
        except Exception:  # entity deleted during shutdown
            return []
        if isinstance(samples, int):
            return []
        items = (self._decode(data, info) for data, info in samples if info.valid_data)
        return [m for m in items if m is not None]

    def poll(self) -> int:
        """An input of ``Node.create_input``: polled, hand the newest sample since the last call (or,
        with ``history``, each one, oldest first) to its callback now, and return how many; a
        callback input has had its samples delivered already and returns 0."""
        if self._on_poll is None:
            return 0
        items = self.take_new() if self._poll_all else [m for m in (self.take_latest(),) if m is not None]
        for item in items:
            self._on_poll(item)
        return len(items)

    def _take_and_run(self) -> int:
        """Wait-set executor, spinning thread: take up to TAKE_BATCH samples and run the callback
        on each; returns the number of samples taken (valid or not)."""
        try:
            samples = ddspy_take(*self._take_args)
        except Exception:  # entity deleted during shutdown
            return 0
        if isinstance(samples, int):
            return 0
        run = self.node._run_callback
        for data, info in samples:
            if info.valid_data:
                item = self._decode(data, info)
                if item is not None:
                    run(self.callback, item)
        return len(samples)

    @property
    def publisher_count(self) -> int:
        return len(self.reader.get_matched_publications())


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
        self._ws = self._ws_idle = self._guard = 0
        self._ws_subs: dict[int, Subscription] = {}  # read condition handle -> subscription
        self._ws_pending: list[Subscription] = []     # still on the listener until the first spin
        self._waitset_live = False
        self._ws_xs = (ctypes.c_ssize_t * 1)()
        self._guard_flag = ctypes.c_bool()
        if self.executor in WAITSET_EXECUTORS:
            self._create_waitset()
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
        if self._guard:
            self._queue.append((callback, item))  # deque.append is atomic
            _c().set_guardcondition(self._guard, True)
        else:
            with self._cond:
                self._queue.append((callback, item))
                self._cond.notify()

    def _wake(self) -> None:
        if self._guard:
            _c().set_guardcondition(self._guard, True)
        else:
            with self._cond:
                self._cond.notify()

    def _create_waitset(self) -> None:
        c = _c()  # children of the participant: deleted with it
        self._ws = c.create_waitset(self.participant._ref)
        self._guard = c.create_guardcondition(self.participant._ref)
        self._ws_idle = c.create_waitset(self.participant._ref)   # the guard only: "paced" waits here
        if self._ws < 0 or self._guard < 0 or self._ws_idle < 0 or c.waitset_attach(self._ws, self._guard, 0) < 0 \
                or c.waitset_attach(self._ws_idle, self._guard, 0) < 0:
            raise RuntimeError(f"cannot create the wait-set executor ({self._ws}, {self._ws_idle}, {self._guard})")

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
            self._create_waitset()
            for sub in self.subscriptions:
                if not sub.inline and not sub.polled:
                    sub.waitset = True
                    self._attach_reader(sub, pending=True)

    def prefer_executor_for(self, realtime: bool) -> None:
        """``paced`` for a realtime loop on the wall clock, else the listener (see ``prefer_executor``)."""
        self.prefer_executor("paced" if realtime and not self.clock.sim else "listener")

    def _attach_reader(self, sub: Subscription, pending: bool) -> None:
        c = _c()
        rc = c.create_readcondition(sub.reader._ref, _ANY)
        if rc < 0 or c.waitset_attach(self._ws, rc, rc) < 0:
            raise RuntimeError(f"cannot attach {sub.topic_name} to the wait-set ({rc})")
        self._ws_subs[rc] = sub
        self._ws_xs = (ctypes.c_ssize_t * (len(self._ws_subs) + 1))()
        if pending:
            self._ws_pending.append(sub)

    def _start_waitset(self) -> None:
        """First spin: the subscriptions leave the listener path (what it queued runs first)."""
        self._waitset_live = True
        for sub in self._ws_pending:
            sub._listener_off()
        self._ws_pending = []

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
        if self._ws:
            return self._spin_once_waitset(timeout)
        with self._exec_lock:
            ran = self._run_due_timers()
            if ran:
                return True
            wait = self._next_wait(timeout)
            with self._cond:
                if not self._queue and not self._shutdown.is_set() and (wait is None or wait > 0):
                    self._cond.wait(wait)
                item = self._queue.popleft() if self._queue else None
            if item is not None:
                self._run_callback(item[0], item[1])
                ran = True
            return self._run_due_timers() or ran

    def _next_wait(self, timeout: float | None) -> float | None:
        """Seconds until the next timer deadline, at most ``timeout`` (None: no timer, no timeout)."""
        dues = [d for d in (tm.time_until_due() for tm in self._timers) if d is not None]
        if timeout is not None:
            dues.append(timeout)
        return min(dues) if dues else None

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

    def _spin_once_waitset(self, timeout: float | None) -> bool:
        with self._exec_lock:
            if not self._waitset_live:
                self._start_waitset()
            if self.executor == "paced" and any(tm.time_until_due() is not None for tm in self._timers):
                return self._spin_once_paced(timeout)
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

    def _spin_once_paced(self, timeout: float | None) -> bool:
        """"paced": run queued work; take the samples and run the timers only when one is due;
        else sleep until the next deadline (or ``timeout``, or queued work) and look again."""
        ran = bool(self._queue)
        if ran:
            self._run_queued()
        if self._fire_paced():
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
        return self._fire_paced() or ran

    def _fire_paced(self) -> bool:
        if not any(tm.due() for tm in self._timers):
            return False
        self._take_ready(0)  # the samples that arrived since the last period, then the timers
        self._run_due_timers()
        return True

    def _run_queued(self) -> None:
        queue = self._queue
        for _ in range(len(queue)):
            callback, item = queue.popleft()
            self._run_callback(callback, item)

    def _run_due_timers(self) -> bool:
        ran = False
        for tm in self._timers:
            if tm.due():
                try:
                    tm.fire()
                except Exception as exc:
                    self.callback_errors += 1
                    self.diagnostics.count("callback_errors")
                    self.logger.error(f"timer callback raised {type(exc).__name__}: {exc}", throttle_s=1.0)
                ran = True
        return ran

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
            self._ws = self._ws_idle = self._guard = 0
            self._ws_subs = {}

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


def main_wrapper(build: Callable[[list[str]], Node], argv: list[str] | None = None) -> int:
    """Console-script entry: build the node, spin until SIGINT/SIGTERM; bad arguments exit 2.

    ``build(argv)`` constructs the node (declaring its parameters); any ParameterError,
    RosArgsError or name error becomes one clear line on stderr and exit code 2.
    """
    # Node processes keep the listener executor by default: the wait-set takes samples only when
    # the node spins, so a burst into a KEEP_LAST(10) reader loses all but the newest ten (a
    # torque_servo fed 1000 lockstep samples at once answered 62 of them in 60 s with the
    # wait-set, all 1000 in 0.9 s with the listener; the bag replay test depends on it).  The
    # wait-set wins on latency (bench/dds_latency.py): opt in with executor= or FG_EXECUTOR=waitset.
    argv = list(sys.argv[1:] if argv is None else argv)
    parent.die_with_parent()
    want_help = False
    try:
        want_help = any(a in ("-h", "--help") for a in ros_args.parse(argv).user_args)
        if want_help:
            argv = [a for a in argv if a not in ("-h", "--help")]
        node = build(argv)
        node.check_parameters()
    except (ParameterError, ros_args.RosArgsError, names.NameError_, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if want_help:
        try:
            _print_help(node)
        except BrokenPipeError:             # `NODE --help | head`
            pipes.silence_stdout()
        node.destroy()
        return 0
    try:
        node.spin()
    finally:
        node.destroy()
    return 0


def _print_help(node) -> None:
    """``NODE --help``: usage, the module's description, topics and the parameter table."""
    print(f"usage: {node.name} [--ros-args [-r from:=to] [-p name:=value] [--params-file FILE]]\n")
    module_doc = sys.modules[type(node).__module__].__doc__ if type(node).__module__ in sys.modules else None
    print((module_doc or type(node).__doc__ or "").strip() + "\n")
    hidden = {"/rosout", "/parameter_events"}
    pubs = sorted({(p.topic_name, p.ros_type) for p in node.publishers if p.topic_name not in hidden})
    subs = sorted({(s.topic_name, s.ros_type) for s in node.subscriptions if s.topic_name not in hidden})
    print("publishes:\n" + "".join(f"  {t}  [{ty}]\n" for t, ty in pubs))
    print("subscribes:\n" + "".join(f"  {t}  [{ty}]\n" for t, ty in subs))
    print("parameters:\n" + node.parameters.table())
    sys.stdout.flush()                      # a closed pipe raises here, not in the exit-time flush

"""ROS 2 services over Cyclone DDS with rmw_cyclonedds_cpp's wire conventions.

    srv = node.create_service("std_srvs/srv/Trigger", "~/tare", lambda req, resp: resp)
    cli = node.create_client("std_srvs/srv/Trigger", "/force_sensor_driver/tare")
    resp = cli.call(cli.request_type(), timeout=2.0)      # ServiceTimeout after 2 s

What goes on the wire (all from rmw_cyclonedds_cpp, read in ros2/rmw_cyclonedds
``rmw_cyclonedds_cpp/src/rmw_node.cpp`` -- ``rmw_init_cs``, ``rmw_send_request``,
``rmw_send_response``, ``rmw_take_response_request``, ``get_unique_csid``,
``csid_to_string`` -- and ``serdata.hpp``/``Serialization.cpp`` -- ``cdds_request_header_t``,
``CDRSerializer::serialize``):

* service ``/a/b``: requests on DDS topic ``rq/a/bRequest``, replies on ``rr/a/bReply``
  (``make_fqtopic(ROS_SERVICE_REQUESTER_PREFIX, name, "Request")`` / ``"Reply"``); DDS types
  ``pkg::srv::dds_::Name_Request_`` / ``pkg::srv::dds_::Name_Response_``;
* every request and reply payload is the 4-byte encapsulation header, then
  ``cdds_request_header_t { uint64_t guid; int64_t seq; }`` (16 bytes, little endian on
  x86), then the request/response struct in plain CDR with alignment counted from the end
  of the encapsulation header (``c.rebase(+4)`` before the header is written, so the 16
  header bytes keep the body 8-aligned);
* a client puts its request writer's instance handle in ``guid`` (``header.guid =
  info->client.pub->pubiid``) and a process-wide counter in ``seq``; the service echoes
  both in the reply; a client keeps only replies whose ``guid`` is its own
  (``srcfilter == wrap.header.guid``), which is how two clients of one service each get
  their own reply;
* QoS: the given profile (ROS's services default: reliable, volatile, keep last 10) and
  USER_DATA ``clientid=<id>;`` / ``serviceid=<id>;`` on both endpoints of a client/service
  (``<id>`` = the participant GUID prefix + a big-endian counter, printed by
  ``csid_to_string``: hex bytes joined by ``.``, the first one ``setw(2)``), plus
  ``typehash=RIHS01_...;`` with the *service* type hash as Jazzy adds to every endpoint
  (the order of the two keys does not matter to rmw's ``get_user_data_key`` parser);
* before replying, the service waits up to 100 ms until its reply writer has matched the
  client's reply reader (same ``clientid``), as ``rmw_send_response`` does, so the first
  reply is not lost to discovery asymmetry.

Requests are taken on Cyclone's listener thread and handled through the node's executor
(``spin``/``spin_once``), like subscription callbacks: a node's callbacks never run
concurrently. Replies to a client are resolved on the listener thread, so ``call`` works
whether or not anything spins the calling node (but never call a service of the same node
from one of its callbacks and wait: that callback holds the executor).
"""

from __future__ import annotations

import dataclasses
import itertools
import struct
import threading
import time
from concurrent.futures import Future, TimeoutError as _FutureTimeout
from typing import Callable

from . import cdr, dds_config, msgs, names, qos as qos_mod

dds_config.ensure_config()

from cyclonedds._clayer import ddspy_take, ddspy_write  # noqa: E402
from cyclonedds.core import InstanceState, Listener, Policy, Qos, SampleState, ViewState  # noqa: E402
from cyclonedds.idl import IdlMeta, IdlStruct  # noqa: E402
from cyclonedds.idl import types as t  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any

#: rmw_qos_profile_services_default (ROS 2 Jazzy): reliable, volatile, keep last 10.
SERVICES = qos_mod.QosProfile(depth=10)

#: ``cdds_request_header_t`` (rmw_cyclonedds_cpp serdata.hpp): uint64 guid, int64 seq.
REQUEST_HEADER = struct.Struct("<Qq")

#: How long a service waits for its reply writer to match a new client's reader [s]
#: (rmw_send_response's 100 ms).
REPLY_MATCH_WAIT = 0.1


class ServiceError(RuntimeError):
    """A service call that could not be made or answered."""


class ServiceTimeout(ServiceError, TimeoutError):
    """No reply within the call's timeout (service absent, dead or too slow)."""


# ----- wire format ------------------------------------------------------------------------------

def pack(guid: int, seq: int, payload: bytes) -> bytes:
    """Request/reply wire bytes: encapsulation header, ``cdds_request_header_t``, then the body
    of ``payload`` (a plain-CDR message with its own 4-byte header)."""
    if len(payload) < 4:
        raise ValueError("payload needs its 4-byte encapsulation header")
    return payload[:4] + REQUEST_HEADER.pack(guid & 0xFFFFFFFFFFFFFFFF, seq) + payload[4:]


def unpack(data: bytes) -> tuple[int, int, bytes]:
    """``(guid, seq, payload)`` of request/reply wire bytes; ``payload`` has the 4-byte header again."""
    if len(data) < 4 + REQUEST_HEADER.size:
        raise cdr.CdrError(f"request/reply of {len(data)} bytes is shorter than its 16-byte header")
    guid, seq = REQUEST_HEADER.unpack_from(data, 4)
    return guid, seq, bytes(data[:4]) + bytes(data[4 + REQUEST_HEADER.size:])


def request_topic(service: str) -> str:
    """DDS topic of a service's requests: ``/a/b`` -> ``rq/a/bRequest``."""
    return "rq" + service + "Request"


def reply_topic(service: str) -> str:
    """DDS topic of a service's replies: ``/a/b`` -> ``rr/a/bReply``."""
    return "rr" + service + "Reply"


def service_of_topic(dds_topic: str) -> tuple[str, str] | None:
    """``("/a/b", "request"|"reply")`` for an rq/rr topic name, else None."""
    if dds_topic.startswith("rq/") and dds_topic.endswith("Request"):
        return dds_topic[2:-len("Request")], "request"
    if dds_topic.startswith("rr/") and dds_topic.endswith("Reply"):
        return dds_topic[2:-len("Reply")], "reply"
    return None


def srv_type_of_dds(type_name: str) -> str | None:
    """``pkg::srv::dds_::Name_Request_`` (or ``_Response_``) -> ``pkg/srv/Name``."""
    parts = type_name.split("::")
    if len(parts) == 4 and parts[1] == "srv" and parts[2] == "dds_":
        for suffix in ("_Request_", "_Response_"):
            if parts[3].endswith(suffix):
                return f"{parts[0]}/srv/{parts[3][:-len(suffix)]}"
    return None


_wire_classes: dict[str, type] = {}
_wire_lock = threading.Lock()


def wire_class(name: str) -> type:
    """The DDS topic type of ``pkg/srv/Name_Request`` / ``_Response``: the request header's two
    fields followed by the message's fields, named ``pkg::srv::dds_::Name_Request_``.  Only its
    type description is used; samples are written and taken as raw bytes."""
    with _wire_lock:
        cls = _wire_classes.get(name)
        if cls is None:
            inner = msgs.get(name)
            base = name.split("/")[-1]
            ns = IdlMeta.__prepare__(base, (IdlStruct,), typename=msgs.dds_type_name(name))
            ns["__annotations__"]["rmw_request_guid"] = t.uint64
            ns["__annotations__"]["rmw_request_seq"] = t.int64
            ns["rmw_request_guid"] = 0
            ns["rmw_request_seq"] = 0
            for f in dataclasses.fields(inner):
                ns["__annotations__"][f.name] = inner.__annotations__[f.name]
                ns[f.name] = dataclasses.field(default_factory=f.default_factory)
            if getattr(inner, "__idl_field_annotations__", None):
                ns["__idl_field_annotations__"] = dict(inner.__idl_field_annotations__)
            ns["__idl_annotations__"]["extensibility"] = "final"
            ns["__module__"] = "force_graph.services.wire"
            cls = dataclasses.dataclass(IdlMeta(base, (IdlStruct,), ns))
            _wire_classes[name] = cls
        return cls


# ----- client/service ids (rmw_cyclonedds get_unique_csid / csid_to_string) ---------------------
_csid_counter = itertools.count(1)
_csid_lock = threading.Lock()


def _unique_csid(participant) -> str:
    with _csid_lock:
        x = next(_csid_counter)
    data = participant.guid.bytes[:12] + x.to_bytes(4, "big")
    return "%2x" % data[0] + "".join(".%x" % b for b in data[1:])


def _endpoint_qos(profile: qos_mod.QosProfile, key: str, csid: str, type_hash: str) -> Qos:
    base = [p for p in profile.to_dds() if type(p).__name__ != "Userdata"]
    return Qos(*base, Policy.Userdata(f"{key}={csid};typehash={type_hash};".encode()))


def user_data_key(qos, key: str) -> str | None:
    """Value of ``key=`` in an endpoint's USER_DATA (``k=v;`` pairs, as rmw writes them)."""
    for policy in qos or ():
        if type(policy).__name__ == "Userdata":
            raw = bytes(policy.data).decode("utf-8", "replace")
            for item in raw.split(";"):
                k, _, v = item.partition("=")
                if k == key:
                    return v
    return None


class _Endpoints:
    """The DDS reader/writer pair of one service or client."""

    def __init__(self, node, srv_type: str, name: str, profile: qos_mod.QosProfile, is_service: bool):
        self.node = node
        self.srv_type = msgs.normalize_srv_name(srv_type)
        self.request_type, self.response_type = msgs.get_srv(self.srv_type)
        self.service_name = node.resolve_topic(name)
        names.to_dds_topic(self.service_name)  # validates the name
        self.qos = profile
        self.type_hash = msgs.srv_type_hash(self.srv_type)
        self.csid = _unique_csid(node.participant)
        dds_qos = _endpoint_qos(profile, "serviceid" if is_service else "clientid", self.csid, self.type_hash)
        req_t = node._dds_topic(wire_class(f"{self.srv_type}_Request"), request_topic(self.service_name))
        rep_t = node._dds_topic(wire_class(f"{self.srv_type}_Response"), reply_topic(self.service_name))
        self._listener = Listener(on_data_available=self._on_data)
        if is_service:
            self.writer = DataWriter(node._writers_parent, rep_t, qos=dds_qos)   # the node's partition
            self.reader = DataReader(node._readers_parent, req_t, qos=dds_qos, listener=self._listener)
        else:
            self.writer = DataWriter(node._writers_parent, req_t, qos=dds_qos)
            self.reader = DataReader(node._readers_parent, rep_t, qos=dds_qos, listener=self._listener)

    def _on_data(self, reader) -> None:  # Cyclone's listener thread
        try:
            samples = ddspy_take(reader._ref, _ANY, 256)
        except Exception:  # entity deleted during shutdown
            return
        if isinstance(samples, int):
            return
        for data, info in samples:
            if info.valid_data:
                self._deliver(data, info)

    def _deliver(self, data: bytes, info) -> None:
        raise NotImplementedError

    def _write(self, guid: int, seq: int, msg) -> None:
        ret = ddspy_write(self.writer._ref, pack(guid, seq, cdr.serialize(msg)))
        if ret < 0:
            raise ServiceError(f"write on {self.service_name} failed ({ret})")


class Service(_Endpoints):
    """A service server; ``callback(request, response)`` returns the response (rclpy's signature)."""

    def __init__(self, node, srv_type: str, name: str, callback: Callable, profile: qos_mod.QosProfile = SERVICES):
        super().__init__(node, srv_type, name, profile, is_service=True)
        self.callback = callback
        self.handled = 0
        self.malformed = 0

    def _deliver(self, data: bytes, info) -> None:
        try:
            guid, seq, payload = unpack(data)
            request = cdr.deserialize(self.request_type, payload)
        except cdr.CdrError as exc:  # a malformed request never takes the node down
            self.malformed += 1
            self.node.diagnostics.count(f"malformed_request{self.service_name}")
            self.node.get_logger().warn(f"dropped malformed {self.srv_type} request on {self.service_name}: {exc}",
                                        throttle_s=1.0)
            return
        self.node._enqueue(self._handle, (guid, seq, request, getattr(info, "publication_handle", 0)))

    def _handle(self, item) -> None:  # the node's executor
        guid, seq, request, writer_handle = item
        response = self.callback(request, self.response_type())
        if not isinstance(response, self.response_type):
            raise TypeError(f"service {self.service_name} callback returned {type(response).__name__}, "
                            f"not {self.response_type.__name__}")
        self._wait_for_client_reader(writer_handle)
        self.handled += 1
        self._write(guid, seq, response)

    def _wait_for_client_reader(self, writer_handle: int) -> None:
        """rmw_send_response's check: the reply writer has matched the requesting client's reader."""
        clientid = None
        try:
            ep = self.reader.get_matched_publication_data(writer_handle) if writer_handle else None
            clientid = user_data_key(ep.qos, "clientid") if ep is not None else None
        except Exception:
            clientid = None
        if clientid is None:
            return  # a client without an id (or gone): reply at once, as rmw does
        deadline = time.monotonic() + REPLY_MATCH_WAIT
        while True:
            for handle in self.writer.get_matched_subscriptions():
                try:
                    sub = self.writer.get_matched_subscription_data(handle)
                except Exception:
                    continue
                if sub is not None and user_data_key(sub.qos, "clientid") == clientid:
                    return
            if time.monotonic() >= deadline:
                return
            time.sleep(0.002)


class Client(_Endpoints):
    """A service client; ``call(request, timeout)`` blocks for the reply, ``call_async`` returns a Future."""

    _seq = itertools.count(1)  # process-wide, like rmw_send_request's next_request_id

    def __init__(self, node, srv_type: str, name: str, profile: qos_mod.QosProfile = SERVICES):
        super().__init__(node, srv_type, name, profile, is_service=False)
        self.guid = int(self.writer.get_instance_handle()) & 0xFFFFFFFFFFFFFFFF
        self._pending: dict[int, Future] = {}
        self._lock = threading.Lock()

    def service_is_ready(self) -> bool:
        """A service's request reader and reply writer are both matched."""
        return bool(self.writer.get_matched_subscriptions()) and bool(self.reader.get_matched_publications())

    def wait_for_service(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not self.service_is_ready():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def call_async(self, request) -> Future:
        if not isinstance(request, self.request_type):
            raise TypeError(f"{self.service_name} takes {self.request_type.__name__}, not {type(request).__name__}")
        seq = next(Client._seq)
        fut: Future = Future()
        with self._lock:
            self._pending[seq] = fut
        try:
            self._write(self.guid, seq, request)
        except Exception:
            with self._lock:
                self._pending.pop(seq, None)
            raise
        fut.seq = seq
        return fut

    def call(self, request, timeout: float = 5.0):
        """Wait (up to ``timeout`` s in all) for the service, send, and return the response;
        ServiceTimeout with a clear message if the service is absent, dead or does not answer."""
        deadline = time.monotonic() + timeout
        if not self.wait_for_service(timeout):
            raise ServiceTimeout(f"service {self.service_name} ({self.srv_type}) not available "
                                 f"after {timeout:.1f} s (no node serves it, or it died)")
        fut = self.call_async(request)
        try:
            return fut.result(max(0.0, deadline - time.monotonic()))
        except _FutureTimeout:
            with self._lock:
                self._pending.pop(fut.seq, None)
            raise ServiceTimeout(f"service {self.service_name} ({self.srv_type}) did not answer within "
                                 f"{timeout:.1f} s") from None

    def _deliver(self, data: bytes, info) -> None:  # listener thread
        try:
            guid, seq, payload = unpack(data)
        except cdr.CdrError:
            self.node.diagnostics.count(f"malformed_reply{self.service_name}")
            return
        if guid != self.guid:
            return  # another client's reply
        with self._lock:
            fut = self._pending.pop(seq, None)
        if fut is None:
            return  # late reply to a call that timed out
        try:
            fut.set_result(cdr.deserialize(self.response_type, payload))
        except cdr.CdrError as exc:
            self.node.diagnostics.count(f"malformed_reply{self.service_name}")
            fut.set_exception(ServiceError(f"malformed {self.srv_type} reply on {self.service_name}: {exc}"))


# ----- one-call standard services -----------------------------------------------------------------

def _outcome(fn, *args) -> tuple[bool, str]:
    """Run a node's action: None/True -> success, a str -> success with that message,
    False or ``(False, reason)`` -> refused, an exception -> refused with its text."""
    try:
        res = fn(*args)
    except Exception as exc:  # an action's failure is the caller's answer, never the node's end
        return False, f"{type(exc).__name__}: {exc}"
    if res is None or res is True:
        return True, ""
    if res is False:
        return False, "refused"
    if isinstance(res, str):
        return True, res
    ok, message = res
    return bool(ok), str(message)


def add_trigger(node, name: str, action: Callable[[], object]) -> Service:
    """Serve ``action()`` as std_srvs/srv/Trigger on ``name`` (e.g. ``~/tare``); see ``_outcome``."""
    def handle(req, resp):
        resp.success, resp.message = _outcome(action)
        return resp
    return node.create_service("std_srvs/srv/Trigger", name, handle)


def add_set_bool(node, name: str, action: Callable[[bool], object]) -> Service:
    """Serve ``action(data)`` as std_srvs/srv/SetBool on ``name`` (e.g. ``~/arm``, ``~/pause``)."""
    def handle(req, resp):
        resp.success, resp.message = _outcome(action, bool(req.data))
        return resp
    return node.create_service("std_srvs/srv/SetBool", name, handle)


def add_arm_with_token(node, name: str, action: Callable[[str], object]) -> Service:
    """Serve ``action(token)`` as force_graph_msgs/srv/Arm on ``name`` (e.g. ``~/arm_with_token``)."""
    def handle(req, resp):
        resp.success, resp.message = _outcome(action, str(req.token))
        return resp
    return node.create_service("force_graph_msgs/srv/Arm", name, handle)

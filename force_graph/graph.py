"""Read-only view of a DDS domain's ROS graph: topics, endpoints and nodes.

Topics and endpoints come from DDS discovery (the builtin publication and
subscription topics); nodes from ``ros_discovery_info``, as ``ros2 node list``
does. Used by ``fgraph topic/node`` and by ``force_graph.launch`` to wait until
a started graph is matched.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass
from typing import Callable

from . import dds_config, msgs, names, qos as qos_mod

dds_config.ensure_config()

from cyclonedds.builtin import (BuiltinDataReader, BuiltinTopicDcpsParticipant,  # noqa: E402
                                BuiltinTopicDcpsPublication, BuiltinTopicDcpsSubscription)
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

_ALIVE = SampleState.Any | ViewState.Any | InstanceState.Alive


@dataclass(frozen=True)
class Endpoint:
    topic: str          # ROS name (/a/b) or raw DDS name for non-ROS topics
    type: str           # ROS type name pkg/msg/Name (or raw DDS type name)
    participant: uuid.UUID
    guid: uuid.UUID
    qos: object


class GraphObserver:
    """A participant that only watches discovery. Close it with ``close()``."""

    def __init__(self, domain_id: int | None = None):
        self.domain_id = dds_config.default_domain_id() if domain_id is None else domain_id
        self.participant = DomainParticipant(self.domain_id)
        self._pub = BuiltinDataReader(self.participant, BuiltinTopicDcpsPublication)
        self._sub = BuiltinDataReader(self.participant, BuiltinTopicDcpsSubscription)
        self._part = BuiltinDataReader(self.participant, BuiltinTopicDcpsParticipant)
        self._conds = [ReadCondition(r, _ALIVE) for r in (self._pub, self._sub, self._part)]
        info_cls = msgs.get("rmw_dds_common/msg/ParticipantEntitiesInfo")
        topic = Topic(self.participant, "ros_discovery_info", info_cls)
        self._info = DataReader(self.participant, topic, qos=qos_mod.DISCOVERY.replace(history=qos_mod.KEEP_ALL).to_dds(
            msgs.type_hash("rmw_dds_common/msg/ParticipantEntitiesInfo")))
        # keyless topic: one instance for all writers, so keep every sample until it is folded in here
        self._nodes: dict[bytes, list[tuple[str, str]]] = {}
        self._node_writers: dict[bytes, list[tuple[str, set[str]]]] = {}  # participant -> (node, writer GUIDs)
        self._node_readers: dict[bytes, list[tuple[str, set[str]]]] = {}  # participant -> (node, reader GUIDs)
        self._own = self.participant.guid

    def close(self) -> None:
        from .node import delete_participant
        delete_participant(self.participant, [self._pub, self._sub, self._part, self._info])

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ----- endpoints ------------------------------------------------------------------------
    def _endpoints(self, reader, cond) -> list[Endpoint]:
        out = []
        for ep in reader.read(N=100000, condition=cond):
            if ep.participant_key == self._own:
                continue
            ros = names.from_dds_topic(ep.topic_name)
            typ = msgs.normalize_name(ep.type_name) if "::dds_::" in ep.type_name else ep.type_name
            out.append(Endpoint(ros or ep.topic_name, typ, ep.participant_key, ep.key, ep.qos))
        return out

    def publishers(self, topic: str | None = None) -> list[Endpoint]:
        eps = self._endpoints(self._pub, self._conds[0])
        return [e for e in eps if topic is None or e.topic == topic]

    def subscribers(self, topic: str | None = None) -> list[Endpoint]:
        eps = self._endpoints(self._sub, self._conds[1])
        return [e for e in eps if topic is None or e.topic == topic]

    def adapted_qos(self, topic: str, depth: int = 10) -> qos_mod.QosProfile:
        """A reader profile matching every publisher of ``topic`` (as ros2cli adapts): best effort if
        any publisher is, transient local if all are."""
        from cyclonedds.core import Policy
        pubs = self.publishers(topic)
        rel = qos_mod.RELIABLE
        dur = qos_mod.TRANSIENT_LOCAL if pubs else qos_mod.VOLATILE
        for ep in pubs:
            q = ep.qos
            if q is not None and Policy.Reliability.BestEffort in q:
                rel = qos_mod.BEST_EFFORT
            if q is None or Policy.Durability.TransientLocal not in q:
                dur = qos_mod.VOLATILE
        return qos_mod.QosProfile(reliability=rel, durability=dur, depth=depth)

    def topics(self, include_hidden: bool = False) -> dict[str, set[str]]:
        """ROS topic name -> set of type names, from every live endpoint."""
        out: dict[str, set[str]] = {}
        for ep in self.publishers() + self.subscribers():
            if not ep.topic.startswith("/") and not include_hidden:
                continue
            out.setdefault(ep.topic, set()).add(ep.type)
        return out

    # ----- nodes -------------------------------------------------------------------------------
    def _fold_discovery(self) -> set[bytes]:
        """Fold new ros_discovery_info samples in; return the GUIDs of the live participants."""
        for sample in self._info.take(N=1000):
            if not getattr(sample, "sample_info", None) or sample.sample_info.valid_data:
                key = bytes(sample.gid.data)
                self._nodes[key] = [(n.node_namespace, n.node_name) for n in sample.node_entities_info_seq]
                fq = lambda n: n.node_namespace.rstrip("/") + "/" + n.node_name
                self._node_writers[key] = [(fq(n), {bytes(g.data[:16]).hex() for g in n.writer_gid_seq})
                                           for n in sample.node_entities_info_seq]
                self._node_readers[key] = [(fq(n), {bytes(g.data[:16]).hex() for g in n.reader_gid_seq})
                                           for n in sample.node_entities_info_seq]
        return {p.key.bytes for p in self._part.read(N=100000, condition=self._conds[2])}

    def nodes_of_writer(self, writer_guid_hex: str) -> list[str]:
        """Fully qualified names of the live nodes that announced this writer (GUID as hex)."""
        alive = self._fold_discovery()
        return [name for key, entries in self._node_writers.items() if key in alive
                for name, writers in entries if writer_guid_hex in writers]

    def node_endpoints(self, fq_name: str) -> tuple[list[Endpoint], list[Endpoint]]:
        """(writers, readers) announced by the node ``fq_name`` (all nodes of that name)."""
        alive = self._fold_discovery()

        def guids(table):
            return {g for key, entries in table.items() if key in alive for name, gs in entries
                    if name == fq_name for g in gs}
        w, r = guids(self._node_writers), guids(self._node_readers)
        return ([e for e in self.publishers() if e.guid.hex in w], [e for e in self.subscribers() if e.guid.hex in r])

    def nodes(self) -> list[str]:
        """Fully qualified names of the nodes announced by live participants."""
        alive = self._fold_discovery()
        out = []
        for key, entries in self._nodes.items():
            if key in alive:
                out.extend(ns.rstrip("/") + "/" + name for ns, name in entries)
        return sorted(out)

    def wait_for(self, predicate: Callable[["GraphObserver"], bool], timeout: float,
                 poll_s: float = 0.02) -> bool:
        """Poll ``predicate(self)`` until true or ``timeout`` s; returns whether it became true."""
        deadline = time.monotonic() + timeout
        while True:
            if predicate(self):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(poll_s)

"""``fgraph bridge`` (Foxglove WebSocket, foxglove-sdk) forwarding the live graph, checked by a
WebSocket client speaking the Foxglove protocol: advertise -> subscribe -> binary message data,
decoded here with the project's CDR codec.  The data source is a real graph:
robot_state_publisher (URDF, /tf, /tf_static from /joint_states) plus a JointState publisher."""

import base64
import json
import math
import os
import re
import socket
import struct
import threading
import time

import numpy as np
import pytest

from force_graph import cdr, msgs, qos
from force_graph.clock import ns_to_stamp
from force_graph.node import Node
from robot_models import PUMA560_JOINTS

pytest.importorskip("foxglove", reason="foxglove-sdk (requirements.txt) not installed")

Q = [0.1, 0.7, -2.5, 0.2, 0.6, -0.3]
NAMES = list(PUMA560_JOINTS)


class FoxgloveClient:
    """Just enough RFC 6455 + Foxglove ws-protocol v1 to subscribe and read message data."""

    def __init__(self, port: int, timeout: float = 10.0):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           f"Sec-WebSocket-Protocol: foxglove.sdk.v1, foxglove.websocket.v1\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("server closed during the handshake")
            head += chunk
        status, _, self._buf = head.partition(b"\r\n\r\n")
        assert status.startswith(b"HTTP/1.1 101"), status
        self.channels: dict[str, dict] = {}

    def _read(self, n: int) -> bytes:
        while len(self._buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("server closed the connection")
            self._buf += chunk
        out, self._buf = self._buf[:n], self._buf[n:]
        return out

    def frame(self) -> tuple[int, bytes]:
        b0, b1 = self._read(2)
        n = b1 & 0x7F
        if n == 126:
            n, = struct.unpack(">H", self._read(2))
        elif n == 127:
            n, = struct.unpack(">Q", self._read(8))
        payload = self._read(n)
        return b0 & 0x0F, payload

    def send_json(self, obj) -> None:
        data = json.dumps(obj).encode()
        mask = os.urandom(4)
        head = bytes([0x81]) + (bytes([0x80 | len(data)]) if len(data) < 126 else
                                bytes([0x80 | 126]) + struct.pack(">H", len(data)))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def next_message(self):
        """('json', dict) or ('data', subscription id, timestamp, payload); advertise is remembered."""
        while True:
            op, payload = self.frame()
            if op == 1:
                msg = json.loads(payload)
                if msg.get("op") == "advertise":
                    for ch in msg["channels"]:
                        self.channels[ch["topic"]] = ch
                return "json", msg
            if op == 2 and payload[:1] == b"\x01":
                sub, ts = struct.unpack_from("<IQ", payload, 1)
                return "data", sub, ts, payload[13:]
            if op == 8:
                raise ConnectionError("server sent close")

    def wait_channels(self, topics, limit=2000, within_s: float = 60.0):
        """Read frames until every topic is advertised (the bridge advertises a topic once it has
        discovered a writer of it: on a loaded machine that may take longer than one read's timeout)."""
        deadline = time.monotonic() + within_s
        for _ in range(limit):
            if set(topics) <= set(self.channels):
                return
            try:
                self.next_message()
            except TimeoutError:
                if time.monotonic() > deadline:
                    break
        raise AssertionError(f"channels {topics} not advertised within {within_s:g} s; got {sorted(self.channels)}")

    def close(self):
        self.sock.close()


@pytest.fixture
def joint_publisher(domain_id):
    node = Node("bridge_test_joints", install_signal_handlers=False, parameter_services=False)
    pub = node.create_publisher("sensor_msgs/msg/JointState", "/joint_states", qos.DEFAULT)
    state = {"bad": True}

    def tick():
        msg = pub.msg_type(name=list(NAMES), position=list(Q), velocity=[0.0] * 6, effort=[0.0] * 6)
        ns_to_stamp(node.now_ns(), msg.header.stamp)
        if state["bad"]:  # one NaN sample first: robot_state_publisher must drop it and keep going
            msg.position = [math.nan] + list(Q[1:])
            state["bad"] = False
        pub.publish(msg)
    node.create_timer(0.02, tick)
    th = threading.Thread(target=node.spin, daemon=True)
    th.start()
    yield node
    node.shutdown()
    th.join(5)
    node.destroy()


def test_bridge_forwards_joint_states_tf_and_description(graph, joint_publisher):
    graph.start("robot_state_publisher", params={"publish_frequency": 1000.0})
    bridge = graph.start("force_graph.bridge:main", label="foxglove_bridge",
                         params={"port": 0, "discovery_period": 0.1})
    found = {}

    def port_logged():
        for line in bridge.lines:
            m = re.search(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+)", line)
            if m:
                found["port"] = int(m.group(1))
        return "port" in found
    graph.wait(port_logged, 20.0, "the bridge's WebSocket port")
    ws = FoxgloveClient(found["port"])
    try:
        ws.wait_channels(["/joint_states", "/tf", "/tf_static", "/robot_description"])
        js = ws.channels["/joint_states"]
        assert (js["encoding"], js["schemaName"], js["schemaEncoding"]) == ("cdr", "sensor_msgs/msg/JointState",
                                                                            "ros2msg")
        assert js["schema"] == msgs.msgdef("sensor_msgs/msg/JointState")
        subs = {1: "/joint_states", 2: "/tf", 3: "/robot_description"}
        ws.send_json({"op": "subscribe", "subscriptions": [{"id": i, "channelId": ws.channels[t]["id"]}
                                                           for i, t in subs.items()]})
        got: dict[int, object] = {}
        types_ = {1: "sensor_msgs/msg/JointState", 2: "tf2_msgs/msg/TFMessage", 3: "std_msgs/msg/String"}
        for _ in range(5000):
            item = ws.next_message()
            if item[0] == "data" and item[1] in subs and item[1] not in got:
                got[item[1]] = cdr.deserialize(msgs.get(types_[item[1]]), item[3])
            if len(got) == 3:
                break
        assert len(got) == 3, f"received {sorted(got)}"
    finally:
        ws.close()
    joint_states, tf, description = got[1], got[2], got[3]
    assert joint_states.name == NAMES and np.allclose(joint_states.position[1:], Q[1:])
    assert '<robot name="puma560">' in description.data and 'link name="tool0"' in description.data
    from robot_description.tf import TfTree
    from robot_description.urdf import describe
    want = {c: (xyz, quat) for _, c, xyz, quat in TfTree(describe()).transforms(NAMES, Q)}
    assert [t.child_frame_id for t in tf.transforms] == [f"puma560_link{i}" for i in range(1, 7)]
    for t in tf.transforms:  # every /tf sample is finite: the NaN sample was dropped
        xyz, quat = want[t.child_frame_id]
        v = t.transform.translation
        r = t.transform.rotation
        assert np.allclose([v.x, v.y, v.z], xyz, atol=1e-12)
        assert np.allclose([r.x, r.y, r.z, r.w], quat, atol=1e-12)
    graph.check_alive()


TOPIC_TYPES = {"/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped",
               "/opspace/state": "force_graph_msgs/msg/OpspaceState",
               "/opspace/force_command": "geometry_msgs/msg/WrenchStamped",
               "/joint_torque_command": "force_graph_msgs/msg/JointTorqueCommand",
               "/sim/contact": "force_graph_msgs/msg/ContactState"}


def _field_exists(ros_type: str, path: list[str]) -> bool:
    for i, part in enumerate(path):
        name = part.split("[")[0]
        desc = dict(msgs.fields(ros_type)).get(name)
        if desc is None:
            return False
        if i == len(path) - 1:
            return True
        kind, args = int(desc[0]), desc[1]
        if kind in (3, 4):
            kind, args = int(args[0][0]), args[0][1]
        if kind != 2:
            return False
        ros_type = args
    return True


def test_shipped_layout_is_generated_and_names_real_fields():
    from pathlib import Path
    from force_graph.bridge import force_control_layout
    shipped = Path(__file__).resolve().parents[2] / "docs" / "foxglove_layout.json"
    assert shipped.read_text() == force_control_layout(), \
        "docs/foxglove_layout.json is stale: python -m force_graph.bridge --layout > docs/foxglove_layout.json"
    doc = json.loads(shipped.read_text())
    values = re.findall(r'"value": "([^"]+)"', json.dumps(doc, indent=0))
    assert len(values) >= 10
    for value in values:
        topic, _, field_path = value.partition(".")
        assert topic in TOPIC_TYPES, value
        assert _field_exists(TOPIC_TYPES[topic], field_path.split(".")), value
    assert '"topic": "/robot_description"' in shipped.read_text()

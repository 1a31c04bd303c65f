"""The recorder knows and says what it did not get (issue 10 item 1), and a flood cannot starve a control topic."""

from __future__ import annotations

import signal
import sys
import textwrap

import pytest
import yaml

from force_graph import msgs, qos
from force_graph.bag import read_raw
from force_graph.launch import fgraph_argv, run_fgraph
from force_graph.node import Node

COMMAND = "force_graph_msgs/msg/ActuatorCommand"


def start_recorder(graph, bag, *args):
    proc = graph.start_command(fgraph_argv("bag", "record", "-o", str(bag), *args), "recorder")
    graph.wait(lambda: any(line.startswith("recording to") for line in proc.lines), 20, "recorder start")
    return proc


def command(i: int):
    msg = msgs.get(COMMAND)()
    msg.name, msg.voltage, msg.sequence = ["joint_3"], [0.01 * i], i
    return msg


def test_sequence_gaps_are_reported_on_stdout_in_metadata_and_in_info(graph, domain_id, tmp_path):
    """Before: the recorder said `lost messages: 0` whatever the publishers' sequence numbers showed."""
    bag = tmp_path / "gaps"
    rec = start_recorder(graph, bag, "/actuator_command")
    skipped = set(range(20, 30)) | {57}  # 11 numbers the publisher never sends
    sent = [i for i in range(120) if i not in skipped]
    with Node("servo_like", domain_id=domain_id, install_signal_handlers=False) as node:
        pub = node.create_publisher(COMMAND, "/actuator_command", qos.DEFAULT.replace(depth=200))
        node.spin(until=lambda: pub.matched_count >= 1, timeout=20)
        assert pub.matched_count >= 1, "recorder did not subscribe"
        node.spin_once(0.2)  # the recorder's reader thread is up once matched; let discovery settle
        for i in sent:
            pub.publish(command(i))
        pub.wait_for_acks(5)
        # said while recording, too (checked once a second)
        graph.wait(lambda: any("warning: '/actuator_command' lost so far: 11 (sequence gaps 11" in line
                               for line in rec.lines), 10, "the live loss warning")
        rec.signal(signal.SIGINT)
        graph.wait(lambda: not rec.alive, 20, "recorder to finish")
    assert rec.returncode == 0, rec.output()
    stored = [msgs.typestore().deserialize_cdr(m.data, COMMAND).sequence for m in read_raw(bag)]
    assert stored == sent  # everything that was published is in the bag
    # stdout: the total and the per-topic breakdown
    assert any(line.startswith("lost messages: 11 known") for line in rec.lines), rec.output()
    assert any("/actuator_command: lost 11 (sequence gaps 11, DDS lost 0, DDS rejected 0, queue 0)" in line
               for line in rec.lines), rec.output()
    # metadata.yaml custom_data (rosbag2 ignores it)
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    assert custom["force_graph.lost_messages"] == "11"
    assert custom["force_graph.lost_messages./actuator_command"] == "11"
    assert custom["force_graph.loss./actuator_command.sequence_gaps"] == "11"
    assert custom["force_graph.loss./actuator_command.dds_sample_lost"] == "0"
    # fgraph bag info
    info = run_fgraph(["bag", "info", str(bag)], domain_id)
    assert info.returncode == 0, info.stderr
    assert "Lost (recorder):   11" in info.stdout
    assert "/actuator_command: 11 (sequence gaps 11" in info.stdout


FLOOD = textwrap.dedent(
    """
    import sys, time
    from force_graph import cdr, msgs, qos
    from force_graph.node import Node
    node = Node("flood_pub", install_signal_handlers=False)
    pub = node.create_publisher("geometry_msgs/msg/WrenchStamped", "/flood", qos.DEFAULT)
    data = cdr.serialize(msgs.get("geometry_msgs/msg/WrenchStamped")())
    print("flooding", flush=True)
    end, n = time.monotonic() + float(sys.argv[1]), 0
    while time.monotonic() < end:
        for _ in range(1000):
            pub.publish_raw(data)
        n += 1000
    print(f"flood published {n}", flush=True)
    node.destroy()
    """
)


@pytest.mark.timing
def test_control_topic_beside_a_flood_is_recorded_completely(graph, domain_id, tmp_path):
    """Load test (machine-dependent, so behind the timing marker): a 1 kHz sequenced topic next to
    a topic flooded as fast as one process can write. Before: 354 of 3000 reached the bag and the
    recorder said `lost messages: 0`. The control publisher keeps 1 s of history (depth 1000): a
    reliable writer can only repair what it still holds (see bench/recorder_flood.py)."""
    bag = tmp_path / "flood"
    rec = start_recorder(graph, bag, "-a")
    flood = graph.start_command([sys.executable, "-c", FLOOD, "4.0"], "flood")
    graph.wait(lambda: any("'/flood'" in line for line in rec.lines), 20, "recorder on /flood")
    n = 1000
    with Node("servo_like", domain_id=domain_id, install_signal_handlers=False) as node:
        pub = node.create_publisher(COMMAND, "/actuator_command", qos.DEFAULT.replace(depth=1000))
        node.spin(until=lambda: pub.matched_count >= 1, timeout=20)
        sent = [0]

        def tick():
            if sent[0] < n:
                pub.publish(command(sent[0]))
                sent[0] += 1
        node.create_timer(0.001, tick)
        node.spin(until=lambda: sent[0] >= n, timeout=30)
        pub.wait_for_acks(10)
        graph.wait_for_exit(flood, 30)
        rec.signal(signal.SIGINT)
        graph.wait_for_exit(rec, 60)
    assert rec.returncode == 0, rec.output()
    stored = sorted(msgs.typestore().deserialize_cdr(m.data, COMMAND).sequence
                    for m in read_raw(bag, ["/actuator_command"]))
    assert stored == list(range(n)), f"{len(stored)} of {n} control messages recorded"
    assert any("/actuator_command: lost 0 " in line for line in rec.lines), rec.output()


def test_reader_counts_what_its_full_history_rejects(domain_id):
    """DDS SAMPLE_REJECTED is counted per topic, and it accounts exactly for what the sink never saw:
    a best-effort burst of 100 into a reader whose sink is stalled and whose history holds 8."""
    import threading

    from force_graph.bag.topic_reader import TopicReader

    release = threading.Event()
    got = []

    def stalled_sink(data, log_ns, publish_ns):
        release.wait(30)
        got.append(data)
        return True

    with Node("rec_probe", domain_id=domain_id, install_signal_handlers=False) as rec, \
            Node("pub_probe", domain_id=domain_id, install_signal_handlers=False) as src:
        reader = TopicReader(rec, "/burst", COMMAND, qos.SENSOR_DATA.replace(history=qos.KEEP_ALL),
                             stalled_sink, max_samples=8)
        pub = src.create_publisher(COMMAND, "/burst", qos.SENSOR_DATA)
        src.spin(until=lambda: pub.matched_count >= 1, timeout=20)
        assert pub.matched_count >= 1
        for i in range(100):
            pub.publish(command(i))
        src.spin(until=lambda: reader.reader.get_sample_rejected_status().total_count >= 100 - 8 - 1, timeout=10)
        release.set()
        reader.stop()
    rejected = reader.loss.dds_sample_rejected
    assert rejected > 0
    assert len(got) + rejected == 100, (len(got), rejected)
    seqs = [msgs.typestore().deserialize_cdr(d, COMMAND).sequence for d in got]
    assert reader.loss.sequence_gaps == seqs[-1] - seqs[0] + 1 - len(seqs)  # what the numbers show missing

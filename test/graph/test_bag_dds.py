"""``fgraph bag record | play`` over real DDS, as real processes: content, QoS, SIGKILL, timing, /clock."""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from force_graph import convert, msgs, qos
from force_graph.bag import BagWriter, load_metadata, read_raw
from fixtures.bag_samples import JOINT_STATE, WRENCH, joint_state, wrench_stamped
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import fgraph_argv, run_fgraph
from force_graph.node import Node

STRAIN = "force_graph_msgs/msg/StrainGauges"
# A non-default profile, so the bag can only hold it if the recorder read the publisher's real QoS.
WRENCH_QOS = qos.watchdog(qos.SENSOR_DATA, 0.005).replace(lifespan=2.5, depth=7)
TOPICS = {
    "/ft_sensor/wrench": (WRENCH, WRENCH_QOS),
    "/joint_states": (JOINT_STATE, qos.DEFAULT),
    "/ft_sensor/gauges": (STRAIN, qos.SENSOR_DATA),
}


def make_msg(pub, i: int, now_ns: int):
    """Sample ``i`` of the type of ``pub`` (values exact in float32 where the field is float32)."""
    msg = pub.msg_type()
    if pub.ros_type == WRENCH:
        ns_to_stamp(now_ns, msg.header.stamp)
        msg.header.frame_id = "ft_sensor"
        msg.wrench.force.x, msg.wrench.force.z = float(i), -0.5 * i
        msg.wrench.torque.y = 1e-3 * i
    elif pub.ros_type == JOINT_STATE:
        ns_to_stamp(now_ns, msg.header.stamp)
        msg.name = [f"joint_{k}" for k in range(1, 8)]
        msg.position = np.sin(1e-2 * i + np.arange(7)).tolist()
        msg.velocity = np.cos(1e-2 * i + np.arange(7)).tolist()
        msg.effort = (0.1 * i + np.arange(7.0)).tolist()
    else:
        ns_to_stamp(now_ns, msg.header.stamp)
        msg.header.frame_id = "ft_sensor"
        msg.sequence = i
        msg.gauges = [(i * 8 + k) % 2048 - 1024 for k in range(8)]
        msg.transfer_offset = [k / 4096 for k in range(8)]
        msg.flags = i % 16
    return msg


def start_recorder(graph, bag: Path, *args: str):
    proc = graph.start_command(fgraph_argv("bag", "record", "-o", str(bag), *args), "recorder")
    graph.wait(lambda: any(line.startswith("recording to") for line in proc.lines), 20, "recorder start")
    return proc


def spin_until(node: Node, cond, timeout: float, what: str) -> None:
    node.spin(until=cond, timeout=timeout)
    assert cond(), f"timed out waiting for {what}"


def publish_burst(node: Node, pubs: dict, n: int, period_s: float, sent: dict) -> None:
    """Publish ``n`` samples on every publisher from a drift-free timer at ``period_s``."""
    count = [0]

    def tick():
        if count[0] >= n:
            return
        for topic, pub in pubs.items():
            msg = make_msg(pub, count[0], node.now_ns())
            pub.publish(msg)
            sent[topic].append(msg)
        count[0] += 1
    timer = node.create_timer(period_s, tick)
    spin_until(node, lambda: count[0] >= n, n * period_s + 10, "publishing")
    timer.cancel()


def test_record_three_types_then_sigint_gives_a_finalised_rosbag2(graph, domain_id, tmp_path):
    bag = tmp_path / "run"
    rec = start_recorder(graph, bag, *TOPICS)
    sent = {t: [] for t in TOPICS}
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as node:
        pubs = {t: node.create_publisher(typ, t, prof) for t, (typ, prof) in TOPICS.items()}
        spin_until(node, lambda: all(p.matched_count >= 1 for p in pubs.values()), 20, "recorder to subscribe")
        publish_burst(node, pubs, 250, 0.004, sent)  # 3 x 250 Hz = 750 Hz aggregate for 1 s
        pubs["/joint_states"].wait_for_acks(5)
        rec.signal(signal.SIGINT)
        graph.wait(lambda: not rec.alive, 20, "recorder to finish")
    assert rec.returncode == 0, rec.output()
    assert any(line.startswith("lost messages: 0 ") for line in rec.lines), rec.output()

    # rosbag2 reader of rosbags: counts per topic, decoded content equal to what was published
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        got = {t: [] for t in TOPICS}
        for conn, _, raw in reader.messages():
            got[conn.topic].append(convert.from_rosbags(reader.deserialize(raw, conn.msgtype), conn.msgtype))
    assert counts == {t: 250 for t in TOPICS}
    for topic in TOPICS:
        assert len(got[topic]) == len(sent[topic])
        bad = [i for i, (a, b) in enumerate(zip(got[topic], sent[topic])) if not convert.equal(a, b)]
        assert not bad, f"{topic}: samples {bad[:5]} differ"

    # metadata.yaml: offered QoS is each publisher's real profile, loss recorded as 0
    doc = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    rows = {r["topic_metadata"]["name"]: r for r in doc["topics_with_message_count"]}
    for topic, (typ, prof) in TOPICS.items():
        assert rows[topic]["topic_metadata"]["type"] == typ
        assert rows[topic]["topic_metadata"]["offered_qos_profiles"] == [prof.to_rosbag2()]
        assert rows[topic]["message_count"] == 250
    assert doc["custom_data"]["force_graph.lost_messages"] == "0"
    assert doc["version"] == 9 and doc["ros_distro"] == "jazzy"

    # both time stamps: publish time = the DDS source time, just before the receive (log) time
    with Reader(bag) as reader:
        assert reader.message_count == 750
    for raw in read_raw(bag, ["/ft_sensor/wrench"]):
        stamp = msgs.typestore().deserialize_cdr(raw.data, WRENCH).header.stamp
        header_ns = stamp.sec * 10**9 + stamp.nanosec
        assert header_ns <= raw.publish_time_ns <= raw.log_time_ns < raw.publish_time_ns + 200_000_000


def test_record_all_follows_late_topics_and_skips_hidden(graph, domain_id, tmp_path):
    bag = tmp_path / "all"
    # --max-bag-size 1: every chunk the 10 ms flush closes ends its file, so the bag splits
    rec = start_recorder(graph, bag, "-a", "--compression", "lz4", "--max-bag-size", "1")
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as node:
        early = node.create_publisher(WRENCH, "/early", qos.DEFAULT)
        hidden = node.create_publisher(WRENCH, "/_hidden/wrench", qos.DEFAULT)
        spin_until(node, lambda: early.matched_count >= 1, 20, "recorder on /early")
        late = node.create_publisher(JOINT_STATE, "/late", qos.LATCHED)
        spin_until(node, lambda: late.matched_count >= 1, 20, "recorder on a topic created later")
        count = [0]

        def tick():
            if count[0] < 20:
                for pub in (early, hidden, late):
                    pub.publish(make_msg(pub, count[0], node.now_ns()))
                count[0] += 1
        node.create_timer(0.01, tick)
        spin_until(node, lambda: count[0] >= 20, 10, "publishing")
        for pub in (early, late):
            pub.wait_for_acks(5)
        rec.signal(signal.SIGTERM)
        graph.wait(lambda: not rec.alive, 20, "recorder to finish")
    assert rec.returncode == 0, rec.output()
    meta = {t.name: t for t in load_metadata(bag).topics}
    assert "/_hidden/wrench" not in meta
    assert meta["/early"].message_count == 20 and meta["/late"].message_count == 20
    assert meta["/late"].qos_profiles == (qos.LATCHED,)
    assert len(load_metadata(bag).files) >= 2
    with Reader(bag) as reader:
        assert sum(1 for c, _, _ in reader.messages() if c.topic in ("/early", "/late")) == 40


def test_sigkill_mid_run_then_reindex_recovers_99_percent(graph, domain_id, tmp_path):
    bag = tmp_path / "killed"
    rec = start_recorder(graph, bag, "/ft_sensor/wrench", "/joint_states")
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as node:
        pubs = {t: node.create_publisher(TOPICS[t][0], t, qos.DEFAULT) for t in ("/ft_sensor/wrench", "/joint_states")}
        spin_until(node, lambda: all(p.matched_count >= 1 for p in pubs.values()), 20, "recorder to subscribe")
        sent = {t: 0 for t in pubs}

        def tick():
            for topic, pub in pubs.items():
                pub.publish(make_msg(pub, sent[topic], node.now_ns()))
                sent[topic] += 1
        node.create_timer(0.005, tick)  # 2 x 200 Hz, kept running through the kill
        spin_until(node, lambda: sent["/joint_states"] >= 500, 20, "2.5 s of publishing")
        rec.signal(signal.SIGKILL)
        before = sum(sent.values())
        graph.wait(lambda: not rec.alive, 10, "recorder to die")
    assert rec.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()  # nothing finalised it

    out = run_fgraph(["bag", "reindex", str(bag)], domain_id)
    assert out.returncode == 0, out.stderr
    recovered = list(read_raw(bag))
    assert len(recovered) >= 0.99 * before, f"recovered {len(recovered)} of {before}"
    # what came back is the start of what was sent, in order, without gaps
    for topic in pubs:
        seq = [msgs.typestore().deserialize_cdr(m.data, m.type_name) for m in recovered if m.topic == topic]
        values = [round(m.wrench.force.x) if topic == "/ft_sensor/wrench" else round(m.effort[0] * 10)
                  for m in seq]
        assert values == list(range(len(values)))
    info = run_fgraph(["bag", "info", str(bag)], domain_id)
    assert info.returncode == 0 and f"Messages:          {len(recovered)}" in info.stdout
    print(f"SIGKILL: {len(recovered)} of {before} messages recovered ({100 * len(recovered) / before:.2f} %)")


def make_source_bag(folder: Path, seconds: float, rate_hz: float) -> list[tuple[str, int]]:
    """Wrench and JointState interleaved at ``rate_hz`` aggregate, with small jitter; (topic, t) list."""
    ts = msgs.typestore()
    rng = np.random.default_rng(3)
    t0 = 1_700_000_000_000_000_000
    period = int(1e9 / rate_hz)
    out = []
    with BagWriter(folder, [("/ft_sensor/wrench", WRENCH, qos.SENSOR_DATA), ("/joint_states", JOINT_STATE)],
                   typestore=ts) as bag:
        for i in range(int(seconds * rate_hz)):
            t = t0 + i * period + int(rng.integers(0, period // 4))
            topic = "/ft_sensor/wrench" if i % 2 == 0 else "/joint_states"
            msg = wrench_stamped(ts, i, t) if i % 2 == 0 else joint_state(ts, i, t)
            bag.write(topic, ts.serialize_cdr(msg, WRENCH if i % 2 == 0 else JOINT_STATE), t)
            out.append((topic, t))
    return out


def _play_then_record(graph, tmp_path):
    """Play a 2 s, 200 Hz source bag into a recorder; returns (source messages, copy sorted by publish time,
    the player's output lines)."""
    source = tmp_path / "source"
    make_source_bag(source, seconds=2.0, rate_hz=200.0)
    copy = tmp_path / "copy"
    rec = start_recorder(graph, copy, "/ft_sensor/wrench", "/joint_states")
    player = graph.start_command(
        fgraph_argv("bag", "play", str(source), "--wait-for-subscribers", "20"), "player")
    graph.wait(lambda: player.returncode is not None, 30, "player to finish")
    assert player.returncode == 0, player.output()
    # the player's reliable writer lingers until acked; best-effort samples precede it on one socket
    stored = lambda: sum(1 for _ in read_raw_unfinished(copy))  # noqa: E731
    assert graph.observer.wait_for(lambda _: stored() >= 400, 10), f"recorder stored {stored()} of 400"
    rec.signal(signal.SIGINT)
    assert graph.observer.wait_for(lambda _: not rec.alive, 20), "recorder did not finish"
    assert rec.returncode == 0, rec.output()

    src = list(read_raw(source))
    # one player thread publishes in bag order, so the DDS source (publish) times give that order;
    # receive (log) times come from one reader thread per topic and may swap two topics' neighbours
    out = sorted(read_raw(copy), key=lambda m: m.publish_time_ns)
    meta = {t.name: t for t in load_metadata(copy).topics}
    return src, out, player.lines, meta


def test_play_then_record_round_trip_keeps_counts_order_and_qos(graph, domain_id, tmp_path):
    """Deterministic part: every message, in order, byte for byte, with the recorded QoS."""
    src, out, _, meta = _play_then_record(graph, tmp_path)
    assert len(out) == len(src) == 400
    assert [(m.topic, m.data) for m in out] == [(m.topic, m.data) for m in src]  # order and bytes
    # publish (DDS source) times keep the source order, log times never precede them
    assert all(m.publish_time_ns <= m.log_time_ns for m in out)
    assert meta["/ft_sensor/wrench"].qos_profiles == (qos.SENSOR_DATA,)  # player used the recorded QoS
    assert meta["/joint_states"].qos_profiles == (qos.DEFAULT,)


@pytest.mark.timing
def test_play_then_record_round_trip_keeps_timing(graph, domain_id, tmp_path):
    """Wall-clock part (issue 19 item 2: not in the default run): played gaps against the source's."""
    src, out, player_lines, _ = _play_then_record(graph, tmp_path)
    assert len(out) == len(src) == 400
    src_gaps = np.diff([m.log_time_ns for m in src])
    # the copy keeps both stamps: publish time = when the player wrote each message (DDS source
    # timestamp), log time = when the recorder received it
    pub_err = np.abs(np.diff([m.publish_time_ns for m in out]) - src_gaps) / 1e6
    log_err = np.abs(np.diff([m.log_time_ns for m in out]) - src_gaps) / 1e6
    print(f"round trip at 200 Hz, gap error vs the source bag: publish time median {np.median(pub_err):.3f} ms, "
          f"max {pub_err.max():.3f} ms, {np.count_nonzero(pub_err >= 1.0)} of {pub_err.size} >= 1 ms; log time "
          f"median {np.median(log_err):.3f} ms, max {log_err.max():.3f} ms, "
          f"{np.count_nonzero(log_err >= 1.0)} >= 1 ms; "
          + next(line for line in player_lines if line.startswith("played")))
    # Played timing, as the copy records it: median gap error far below 1 ms, 90 % of the gaps
    # within 1 ms, no drift. A shared 2-core VM under load wakes a thread a few milliseconds late
    # now and then (seen: up to 20 of 399 gaps, 4 ms, with other processes busy), so outliers are
    # bounded, not forbidden; a player that ignored or scaled the timing fails median, percentile
    # or slope.
    bag_t = np.array([m.log_time_ns - src[0].log_time_ns for m in src], dtype=float) * 1e-9
    played_t = np.array([m.publish_time_ns - out[0].publish_time_ns for m in out], dtype=float) * 1e-9
    slope = np.polyfit(bag_t, played_t, 1)[0]      # a fit: one late message cannot fake drift
    assert np.median(pub_err) < 0.2 and np.percentile(pub_err, 90) < 1.0 and pub_err.max() < 20.0, pub_err.max()
    assert abs(slope - 1.0) < 5e-4, slope           # < 0.5 ms per second of bag time
    # The recorder's receive stamps add its own wake-up jitter on top.
    assert np.median(log_err) < 0.3 and np.percentile(log_err, 90) < 2.0 and log_err.max() < 25.0


def read_raw_unfinished(folder: Path):
    """Messages already on disk in a bag still being recorded (non-indexed read, warnings muted)."""
    import warnings

    files = sorted(folder.glob("*.mcap"))
    if not files:
        return iter(())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return iter(list(read_raw(files[-1])))
        except Exception:  # a chunk being written right now
            return iter(())


def _play_with_clock(graph, domain_id, tmp_path):
    """Play 1 s of bag with --clock 200 to a sim-time node; returns (sent, lags [ns], ticks [ns], now [ns])."""
    source = tmp_path / "source"
    sent = make_source_bag(source, seconds=1.0, rate_hz=100.0)
    with Node("sim_listener", domain_id=domain_id, install_signal_handlers=False,
              parameter_overrides={"use_sim_time": True}) as node:
        lags, ticks = [], []

        def on_wrench(msg):
            lags.append(stamp_to_ns(msg.header.stamp) - node.now_ns())
        sub = node.create_subscription(WRENCH, "/ft_sensor/wrench", on_wrench, qos.SENSOR_DATA)
        node.create_timer(0.1, lambda: ticks.append(node.now_ns()))  # 100 ms of *bag* time
        player = graph.start_command(
            fgraph_argv("bag", "play", str(source), "--clock", "200", "--topics", "/ft_sensor/wrench",
                        "--wait-for-subscribers", "20"), "player")
        spin_until(node, lambda: player.returncode is not None and len(lags) >= 50, 30, "playback")
        assert sub.received == 50
        now = node.now_ns()
    assert player.returncode == 0, player.output()
    return sent, lags, ticks, now


def test_play_clock_drives_a_sim_time_node(graph, domain_id, tmp_path):
    """Deterministic part: the node's sim time is bag time (counts and sim-time spacing only)."""
    sent, lags, ticks, now = _play_with_clock(graph, domain_id, tmp_path)
    first, last = sent[0][1], sent[-1][1]
    assert len(lags) == 50
    assert first <= now <= last
    assert 7 <= len(ticks) <= 10 and all(first <= t <= last for t in ticks)
    # a 100 ms timer of *bag* time: one tick per period.  It fires at the first /clock the node takes past
    # its due time, and on a loaded machine the node may take only every few of the best-effort ticks
    # (5 ms apart): a tick 15 ms late and the next on the grid again (85 ms) is still one per period
    assert np.all(np.abs(np.diff(ticks) - 100_000_000) < 50_000_000), np.diff(ticks)


@pytest.mark.timing
def test_play_clock_lag_of_a_sim_time_node(graph, domain_id, tmp_path):
    """Wall-clock part (not in the default run): how far the sim clock stands from each stamp."""
    sent, lags, ticks, now = _play_with_clock(graph, domain_id, tmp_path)
    # At each data message the sim clock stands within one tick (5 ms) of its stamp: behind it
    # by up to a tick (ticks come first), or ahead when the queued callback runs after the
    # next tick was taken inline; 2 ms margin for delivery.
    lags_ms = np.asarray(lags) / 1e6
    assert np.all(np.abs(lags_ms) < 7.0), lags_ms
    assert 0.0 <= np.median(lags_ms) <= 5.0, lags_ms


def test_bag_info_on_corrupt_file_is_one_line_and_nonzero(domain_id, tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    folder = tmp_path / "cut"
    make_source_bag(folder, seconds=0.5, rate_hz=200.0)
    data = (folder / "cut_0.mcap").read_bytes()
    (folder / "cut_0.mcap").write_bytes(data[: len(data) // 2])
    for target in (junk, folder, tmp_path / "missing"):
        out = run_fgraph(["bag", "info", str(target)], domain_id)
        assert out.returncode != 0
        assert "Traceback" not in out.stderr
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr

"""DDS partitions (issue 17, command authority): ``FG_PARTITION`` puts every publisher and subscriber of a
node in that partition; nodes in different partitions on one domain exchange no data.

Each "no data" assertion has a positive control in the same run: a reader in the talker's partition
receives while the others, matched by topic and type on the same domain, receive nothing.
"""
import pytest
import yaml

from force_graph import qos
from force_graph.launch import Graph, fgraph_argv, run_fgraph
from force_graph.node import Node

TOPIC, TYPE = "/opspace/force_command", "geometry_msgs/msg/WrenchStamped"


def test_different_partitions_exchange_no_data_same_partition_does(graph, domain_id):
    cell_a = Graph(domain_id, env={qos.ENV_PARTITION: "cell_a"}, log=graph.log)
    try:
        talker = cell_a.start("wrench_talker", params={"rate": 50.0, "force_z": -7.0})
        got = {"cell_a": [], "cell_b": [], "": []}
        probes = [Node(f"probe_{p or 'default'}", domain_id=domain_id, install_signal_handlers=False, partition=p)
                  for p in got]
        try:
            subs = {p: n.create_subscription(TYPE, TOPIC, lambda m, p=p: got[p].append(m.wrench.force.z))
                    for p, n in zip(got, probes)}
            assert [n.partition for n in probes] == ["cell_a", "cell_b", ""]
            for n in probes[1:]:
                n.spin(timeout=0.0)
            probes[0].spin(until=lambda: len(got["cell_a"]) >= 20, timeout=30)
            for n in probes[1:]:
                n.spin(timeout=0.0)                     # run whatever the other readers queued
            assert len(got["cell_a"]) >= 20 and set(got["cell_a"]) == {-7.0}
            assert got["cell_b"] == [] and got[""] == [], got      # same domain, topic, type: nothing
            assert subs["cell_a"].publisher_count == 1
            assert subs["cell_b"].publisher_count == 0 and subs[""].publisher_count == 0
        finally:
            for n in probes:
                n.destroy()
        assert talker.alive and any("DDS partition 'cell_a'" in line for line in talker.lines), talker.output()
    finally:
        cell_a.stop_all()


def test_topic_echo_honours_fg_partition(graph, domain_id):
    with Node("src", domain_id=domain_id, install_signal_handlers=False, partition="cell_a") as src:
        pub = src.create_publisher(TYPE, TOPIC)
        default_echo = graph.start_command(fgraph_argv("topic", "echo", TOPIC, TYPE), "echo_default")
        cell_a = Graph(domain_id, env={qos.ENV_PARTITION: "cell_a"}, log=graph.log)
        try:
            echo = cell_a.start_command(fgraph_argv("topic", "echo", TOPIC, TYPE, "--count", "3"), "echo_a")
            msg = pub.msg_type()
            msg.wrench.force.z = -3.0
            src.create_timer(0.02, lambda: pub.publish(msg))
            src.spin(until=lambda: not echo.alive, timeout=30)
            assert echo.returncode == 0, echo.output()
            body = [line for line in echo.lines if not line.startswith("[")]     # log lines are merged in
            docs = [d for d in yaml.safe_load_all("\n".join(body)) if isinstance(d, dict)]
            assert len(docs) == 3 and all(d["wrench"]["force"]["z"] == -3.0 for d in docs)
            assert pub.published > 3
            # the default-partition echo ran the whole time on the same domain: no sample reached it
            assert default_echo.alive
            # (its "waiting for a publisher on ..." line may come first on a loaded machine: no message body)
            assert not any(line.startswith("wrench:") for line in default_echo.lines), default_echo.output()
        finally:
            cell_a.stop_all()


@pytest.mark.parametrize("bad", ["cell*", "a?b", "x\ny"])
def test_a_wildcard_partition_is_refused_with_one_line(domain_id, bad):
    out = run_fgraph(["topic", "echo", TOPIC, TYPE, "--once"], domain_id, timeout=30,
                     input_env={qos.ENV_PARTITION: bad})
    assert out.returncode != 0
    assert "FG_PARTITION" in out.stderr and "Traceback" not in out.stderr, out.stderr

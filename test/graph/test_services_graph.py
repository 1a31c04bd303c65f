"""Services between real processes over real DDS: each of two concurrent clients gets its own
replies, a dead service times out with a clear message, the graph lists services
(ros_discovery_info and ``fgraph service``)."""

import subprocess
import sys
import threading
from pathlib import Path

import pytest

from force_graph import dds_config, msgs
from force_graph.node import Node
from force_graph.services import ServiceTimeout

HELPER = str(Path(__file__).with_name("test_params_helper.py"))


def _start_helper(graph):
    proc = graph.start_command([sys.executable, HELPER], "param_helper")
    graph.wait_for_nodes(["/param_helper"], timeout=20)
    return proc


def _cli(domain_id, *args):
    return subprocess.run([sys.executable, "-m", "force_graph.cli_services", *args], text=True,
                          capture_output=True, timeout=30, env=dds_config.child_env(domain_id),
                          stdin=subprocess.DEVNULL)


@pytest.fixture
def nodes(domain_id):
    made = [Node(f"svc_client_{i}", install_signal_handlers=False, parameter_services=False) for i in range(2)]
    yield made
    for n in made:
        n.destroy()


def test_two_concurrent_clients_each_get_their_own_replies(graph, nodes):
    _start_helper(graph)
    clients = [n.create_client("std_srvs/srv/SetBool", "/param_helper/echo") for n in nodes]
    assert all(c.wait_for_service(10.0) for c in clients)
    errors, replies = [], {0: [], 1: []}
    barrier = threading.Barrier(2)

    def run(i):
        req_cls = clients[i].request_type
        barrier.wait()
        try:
            for _ in range(40):
                replies[i].append(clients[i].call(req_cls(data=bool(i)), timeout=10.0))
        except Exception as exc:  # surfaced below
            errors.append(exc)
    threads = [threading.Thread(target=run, args=(i,)) for i in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not errors
    assert [r.message for r in replies[0]] == ["data=False"] * 40
    assert [r.message for r in replies[1]] == ["data=True"] * 40

    # and two clients' async calls interleaved on one reply topic: each future gets its own count.  At most
    # the services profile's depth (keep last 10, as ROS 2's) in flight at once: both clients read every reply
    # on the one reply topic, so a burst of 20 can push replies out of a reader that is slow to take them
    # (once in a loaded suite run)
    trig = [n.create_client("std_srvs/srv/Trigger", "/param_helper/trigger") for n in nodes]
    assert all(c.wait_for_service(10.0) for c in trig)
    counts = []
    for _ in range(2):
        futs = [(i, trig[i].call_async(trig[i].request_type())) for _ in range(5) for i in (0, 1)]
        counts += [int(f.result(10.0).message) for _, f in futs]
    assert sorted(counts) == list(range(1, 21))


def test_call_to_dead_node_times_out_clearly(graph, nodes):
    proc = _start_helper(graph)
    cli = nodes[0].create_client("std_srvs/srv/Trigger", "/param_helper/trigger")
    assert cli.call(cli.request_type(), timeout=10.0).success
    graph.stop(proc)
    graph.wait(lambda: not cli.service_is_ready(), 10.0, "the dead service's endpoints to vanish")
    with pytest.raises(ServiceTimeout, match=r"/param_helper/trigger \(std_srvs/srv/Trigger\) not available "
                                             r"after 0\.5 s"):
        cli.call(cli.request_type(), timeout=0.5)
    absent = nodes[1].create_client("std_srvs/srv/Trigger", "/nobody/trigger")
    with pytest.raises(ServiceTimeout, match="not available"):
        absent.call(absent.request_type(), timeout=0.3)


def test_graph_lists_services(graph, domain_id):
    _start_helper(graph)
    obs = graph.observer
    want = {"/param_helper/trigger", "/param_helper/echo", "/param_helper/get_parameters"}

    def service_writers():
        return {ep.topic[2:-len("Reply")]: ep for ep in obs.publishers() if ep.topic.startswith("rr/")}
    graph.wait(lambda: want <= set(service_writers()), 20.0, "service reply writers")
    ep = service_writers()["/param_helper/trigger"]
    assert ep.type == "std_srvs/srv/Trigger_Response"
    from force_graph.services import user_data_key
    assert user_data_key(ep.qos, "typehash") == msgs.srv_type_hash("std_srvs/srv/Trigger")
    assert user_data_key(ep.qos, "serviceid")

    # ros_discovery_info: the node's entry lists the service's reply writer gid (a fresh observer:
    # the graph's own one has taken the samples already; the topic is transient local)
    from force_graph.graph import GraphObserver
    fresh = GraphObserver(domain_id)
    info_gids = {}

    def read_info():
        for s in fresh._info.read(N=1000):
            for n in s.node_entities_info_seq:
                if n.node_name == "param_helper":
                    info_gids["w"] = {bytes(g.data[:16]) for g in n.writer_gid_seq}
                    info_gids["r"] = {bytes(g.data[:16]) for g in n.reader_gid_seq}
        return ep.guid.bytes in info_gids.get("w", set())
    try:
        graph.wait(read_info, 20.0, "ros_discovery_info listing the service endpoints")
    finally:
        fresh.close()
    assert len(info_gids["r"]) >= 8  # 6 parameter services + 2 own, one request reader each

    out = _cli(domain_id, "service", "list", "-t")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "/param_helper/trigger [std_srvs/srv/Trigger]" in lines
    assert "/param_helper/set_parameters [rcl_interfaces/srv/SetParameters]" in lines
    t = _cli(domain_id, "service", "type", "/param_helper/echo")
    assert t.stdout.strip() == "std_srvs/srv/SetBool"
    call = _cli(domain_id, "service", "call", "/param_helper/echo", "std_srvs/srv/SetBool", "{data: true}")
    assert call.returncode == 0, call.stderr
    assert call.stdout.startswith("requester: making request: std_srvs.srv.SetBool_Request(data=True)")
    assert "response:\nstd_srvs.srv.SetBool_Response(success=True, message='data=True')" in call.stdout


def test_one_call_trigger_and_set_bool_services(graph, nodes):
    _start_helper(graph)
    arm = nodes[0].create_client("std_srvs/srv/SetBool", "/param_helper/arm")
    fail = nodes[0].create_client("std_srvs/srv/Trigger", "/param_helper/fail")
    req = arm.request_type
    assert (lambda r: (r.success, r.message))(arm.call(req(data=True), timeout=10.0)) == (True, "armed")
    assert (lambda r: (r.success, r.message))(arm.call(req(data=True), timeout=10.0)) == (False, "already armed")
    assert (lambda r: (r.success, r.message))(arm.call(req(data=False), timeout=10.0)) == (True, "disarmed")
    r = fail.call(fail.request_type(), timeout=10.0)
    assert not r.success and r.message.startswith("ZeroDivisionError")
    graph.check_alive()  # a failing action is an answer, not a crash

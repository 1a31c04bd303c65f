"""Parameter services between real processes over real DDS: get/set/describe, refusals with
reasons, /parameter_events, and ``fgraph param`` (dump -> load round trip, bad input exit 2)."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from force_graph import dds_config, param_services as ps
from force_graph.node import Node
from force_graph.param_services import ParameterClient

HELPER = str(Path(__file__).with_name("test_params_helper.py"))


def _start_helper(graph, **params):
    argv = [sys.executable, HELPER]
    if params:
        argv.append("--ros-args")
        for k, v in params.items():
            argv += ["-p", f"{k}:={v}"]
    proc = graph.start_command(argv, "param_helper")
    graph.wait_for_nodes(["/param_helper"], timeout=20)
    return proc


def _cli(domain_id, *args, timeout=30):
    return subprocess.run([sys.executable, "-m", "force_graph.cli_services", *args], text=True,
                          capture_output=True, timeout=timeout, env=dds_config.child_env(domain_id),
                          stdin=subprocess.DEVNULL)


@pytest.fixture
def client_node(domain_id):
    node = Node("param_test_client", install_signal_handlers=False, parameter_services=False)
    yield node
    node.destroy()


def test_get_set_describe_and_refusals(graph, client_node):
    _start_helper(graph, gain=200.0)
    events = []
    client_node.create_subscription("rcl_interfaces/msg/ParameterEvent", "/parameter_events", events.append,
                                    ps.PARAMETER_EVENTS)
    pc = ParameterClient(client_node, "/param_helper", timeout=10.0)
    assert pc.list() == ["axes", "gain", "mode", "realtime_priority", "use_sim_time"]
    assert pc.get(["gain", "mode", "axes", "undeclared"]) == [200.0, "free", [0.0, 0.0, 1.0], None]
    assert pc.types(["gain", "mode", "axes", "undeclared"]) == [ps.DOUBLE, ps.STRING, ps.DOUBLE_ARRAY, ps.NOT_SET]

    results = pc.set({"gain": 300, "axes": [1.0, 0.0, 0.0]})
    assert results == [(True, ""), (True, "")]
    assert pc.get(["gain", "axes"]) == [300.0, [1.0, 0.0, 0.0]]
    refusals = pc.set({"gain": 2e4, "mode": "contact", "undeclared": 1})
    assert [ok for ok, _ in refusals] == [False, False, False]
    assert "outside [0.0, 10000.0] N/m" in refusals[0][1]
    assert "read-only" in refusals[1][1] and "not declared" in refusals[2][1]
    (ok, reason), = pc.set({"gain": "stiff"})
    assert not ok and "Wrong parameter type" in reason
    (ok, reason), = pc.set({"gain": 6000.0})  # in range, refused by the node's own callback
    assert not ok and reason == "gain above 5000 N/m refused by the node"
    assert pc.set_atomically({"gain": 400.0, "mode": "contact"})[0] is False
    assert pc.get(["gain"]) == [300.0]  # atomic: nothing applied
    assert pc.set_atomically({"gain": 400.0, "axes": [0, 1, 0]}) == (True, "")
    assert pc.get(["gain", "axes"]) == [400.0, [0.0, 1.0, 0.0]]

    gain, mode = pc.describe(["gain", "mode"])
    assert (gain.type, gain.read_only, gain.description) == (ps.DOUBLE, False, "stiffness gain [N/m]")
    assert (gain.floating_point_range[0].from_value, gain.floating_point_range[0].to_value) == (0.0, 1e4)
    assert mode.read_only and "one of: free, contact" in mode.additional_constraints

    def changed_to(value):
        return any(e.node == "/param_helper" and any(p.name == "gain" and p.value.double_value == value
                                                     for p in e.changed_parameters) for e in events)
    client_node.spin(until=lambda: changed_to(400.0), timeout=10.0)
    assert changed_to(300.0) and changed_to(400.0)
    assert not changed_to(6000.0) and not changed_to(2e4)


def test_cli_dump_load_round_trip(graph, domain_id, tmp_path):
    _start_helper(graph, gain=250.0)
    dumped = _cli(domain_id, "param", "dump", "/param_helper", "--timeout", "10")
    assert dumped.returncode == 0, dumped.stderr
    doc = yaml.safe_load(dumped.stdout)
    assert doc["/param_helper"]["ros__parameters"]["gain"] == 250.0
    original = tmp_path / "original.yaml"
    original.write_text(dumped.stdout)

    doc["/param_helper"]["ros__parameters"]["gain"] = 1234.5
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(doc))
    load = _cli(domain_id, "param", "load", "/param_helper", str(changed))
    assert load.returncode == 0, load.stdout + load.stderr
    assert "Set parameter gain successful" in load.stdout
    got = _cli(domain_id, "param", "get", "/param_helper", "gain")
    assert got.stdout.strip() == "Double value is: 1234.5"

    assert _cli(domain_id, "param", "load", "/param_helper", str(original)).returncode == 0
    again = _cli(domain_id, "param", "dump", "/param_helper")
    assert again.returncode == 0 and again.stdout == dumped.stdout

    s = _cli(domain_id, "param", "set", "/param_helper", "axes", "[0.0, 1.0, 0.0]")
    assert (s.returncode, s.stdout.strip()) == (0, "Set parameter successful")
    s = _cli(domain_id, "param", "set", "/param_helper", "mode", "contact")
    assert s.returncode == 1 and s.stdout.startswith("Set parameter failed: Trying to set a read-only parameter")
    d = _cli(domain_id, "param", "describe", "/param_helper", "gain")
    assert "  Type: double" in d.stdout and "    Min value: 0.0" in d.stdout and "unit: N/m" in d.stdout
    lst = _cli(domain_id, "param", "list", "/param_helper")
    assert lst.stdout.split() == ["axes", "gain", "mode", "realtime_priority", "use_sim_time"]


def test_cli_bad_input_is_one_line_and_exit_2(graph, domain_id, tmp_path):
    _start_helper(graph)
    for args in (["param", "set", "/param_helper", "gain", "[1.0,"],
                 ["param", "get", "/no_such_node", "gain", "--timeout", "0.5"],
                 ["param", "load", "/param_helper", str(tmp_path / "missing.yaml")],
                 ["service", "call", "/param_helper/trigger", "std_srvs/srv/Nope"],
                 ["service", "call", "/param_helper/echo", "std_srvs/srv/SetBool", "{nope: 1}"]):
        r = _cli(domain_id, *args)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("fgraph: error: "), r.stderr


def test_dump_is_a_params_file_for_dotted_names(graph, domain_id, tmp_path):
    proc = graph.start("robot_state_publisher", params={"surface.point": [0.5, 0.0, 0.2], "tool.tip_offset": 0.12})
    graph.wait_for_nodes(["/robot_state_publisher"], timeout=20)
    first = _cli(domain_id, "param", "dump", "/robot_state_publisher", "--output-dir", str(tmp_path))
    assert first.returncode == 0, first.stderr
    path = tmp_path / "robot_state_publisher.yaml"
    doc = yaml.safe_load(path.read_text())["/robot_state_publisher"]["ros__parameters"]
    assert doc["surface"]["point"] == [0.5, 0.0, 0.2] and doc["tool"]["tip_offset"] == 0.12
    graph.stop(proc)
    graph.procs.remove(proc)  # stopped on purpose: not a death for Graph.check_alive
    graph.start("robot_state_publisher", params_file=str(path))  # the dump starts an identical node
    graph.wait_for_nodes(["/robot_state_publisher"], timeout=20)
    again = _cli(domain_id, "param", "dump", "/robot_state_publisher")
    assert again.returncode == 0 and yaml.safe_load(again.stdout) == yaml.safe_load(path.read_text())

"""`fgraph` CLI against real processes, and the colcon / pip packaging."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from force_graph import dds_config, qos
from force_graph.launch import fgraph_argv, run_fgraph
from force_graph.node import Node

ROOT = Path(__file__).resolve().parents[2]
#: Each node's parameter declarations (force_graph.params.load_schema) and the modules that load them.
PARAMETER_FILES = sorted(["force_sensor_driver/parameters.yaml", "opspace_controller/dynamics_parameters.yaml",
                          "opspace_controller/parameters.yaml", "robot_description/parameters.yaml",
                          "sim_plant/parameters.yaml", "torque_servo/parameters.yaml"])
SCHEMA_MODULES = ["force_sensor_driver.node", "opspace_controller.dynamics_node", "opspace_controller.schema",
                  "robot_description.node", "sim_plant.node", "torque_servo.node"]


def test_pub_to_echo_round_trip(graph, domain_id):
    echo = graph.start_command(fgraph_argv("topic", "echo", "/opspace/force_command",
                                           "geometry_msgs/msg/WrenchStamped", "--count", "3"), "echo")
    graph.wait_for_topic("/opspace/force_command", publishers=0, subscribers=1, timeout=20)
    out = run_fgraph(["topic", "pub", "-r", "20", "-t", "3", "/opspace/force_command",
                      "geometry_msgs/msg/WrenchStamped", "{header: auto, wrench: {force: {z: -10.0}}}"], domain_id)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("publishing #") == 3
    assert graph.wait_for_exit(echo, 20) == 0
    said = [line for line in echo.lines if line.startswith("waiting for a publisher")]   # its stderr, if slow
    docs = [d for d in yaml.safe_load_all("\n".join(line for line in echo.lines if line not in said)) if d]
    assert len(docs) == 3
    assert all(d["wrench"]["force"]["z"] == -10.0 for d in docs)
    assert all(d["header"]["stamp"]["sec"] > 1_600_000_000 for d in docs)  # header: auto took the time


def test_echo_field_and_best_effort_publisher(graph, domain_id):
    with Node("src", domain_id=domain_id, install_signal_handlers=False) as src:
        pub = src.create_publisher("sensor_msgs/msg/JointState", "/joint_states", qos.SENSOR_DATA)
        echo = graph.start_command(fgraph_argv("topic", "echo", "/joint_states", "--once", "--field", "position"),
                                   "echo")
        msg = pub.msg_type(name=["j1", "j2"], position=[0.25, -1.5])
        src.create_timer(0.02, lambda: pub.publish(msg))
        src.spin(until=lambda: not echo.alive, timeout=20)
    assert echo.returncode == 0, echo.output()
    assert yaml.safe_load(echo.output().split("---")[0]) == [0.25, -1.5]


def _hz_rates(graph, domain_id) -> tuple[list[float], str]:
    graph.start("wrench_talker", params={"rate": 50.0})
    out = run_fgraph(["topic", "hz", "/opspace/force_command", "--duration", "3.5"], domain_id, timeout=30)
    assert out.returncode == 0, out.stderr
    return [float(l.split()[-1]) for l in out.stdout.splitlines() if l.startswith("average rate")], out.stdout


def test_hz_reports_rate(graph, domain_id):
    """Deterministic part: hz prints a positive average rate once messages come."""
    rates, stdout = _hz_rates(graph, domain_id)
    assert rates and all(r > 0 for r in rates), stdout


@pytest.mark.timing
def test_hz_reports_the_talkers_rate(graph, domain_id):
    """Wall-clock part (issue 19 item 2: not in the default run): the measured rate is the talker's."""
    rates, stdout = _hz_rates(graph, domain_id)
    assert rates and abs(rates[-1] - 50.0) < 5.0, stdout


@pytest.mark.parametrize("args, message", [
    (["/t", "geometry_msgs/msg/WrenchStamped", "{wrench: {force: {z: -1.0}"], "not valid YAML"),
    (["/t", "geometry_msgs/msg/WrenchStamped", "{wrench: {forc: {z: 1}}}"], "has no field 'forc'"),
    (["/t", "geometry_msgs/msg/WrenchStamped", "{wrench: {force: {z: abc}}}"], "expected a number"),
    (["/t", "geometry_msgs/msg/NoSuch", "{}"], "unknown message type"),
    (["/bad topic", "geometry_msgs/msg/WrenchStamped", "{}"], "invalid topic name"),
    (["/t", "geometry_msgs/msg/WrenchStamped", "[1, 2]"], "must be a YAML mapping"),
])
def test_pub_bad_input_exits_2_and_publishes_nothing(domain_id, args, message):
    with Node("watch", domain_id=domain_id, install_signal_handlers=False) as watch:
        got = []
        watch.create_subscription("geometry_msgs/msg/WrenchStamped", "/t", got.append)
        out = run_fgraph(["topic", "pub", "--once", "-w", "0", *args], domain_id)
        watch.spin_once(0.0)
        assert out.returncode == 2
        assert message in out.stderr and len(out.stderr.strip().splitlines()) == 1
        assert "Traceback" not in out.stderr
        assert got == [] and not out.stdout


def test_interface_show_and_unknown(domain_id):
    out = run_fgraph(["interface", "show", "force_graph_msgs/msg/StrainGauges"], domain_id)
    assert "int32[8] gauges" in out.stdout and "[count]" in out.stdout
    out = run_fgraph(["interface", "show", "geometry_msgs/msg/WrenchStamped"], domain_id)
    assert out.stdout.split() == ["std_msgs/Header", "header", "geometry_msgs/Wrench", "wrench"]
    out = run_fgraph(["interface", "show", "nope/msg/Nope"], domain_id)
    assert out.returncode == 2 and "unknown message type" in out.stderr


def test_run_unknown_node():
    out = subprocess.run(fgraph_argv("run", "no_such_node"), capture_output=True, text=True, timeout=30,
                         env=dds_config.child_env())
    assert out.returncode == 2 and "unknown node 'no_such_node'" in out.stderr


def test_loopback_config_applied_by_default():
    env = {k: v for k, v in os.environ.items() if k != dds_config.ENV_URI}
    code = "from force_graph import node, dds_config; import os; print(os.environ[dds_config.ENV_URI])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=30)
    uri = out.stdout.strip()
    assert uri.startswith("file://") and uri.endswith("cyclonedds.xml")
    text = Path(uri[len("file://"):]).read_text()
    assert '<NetworkInterface name="lo"/>' in text and "<AllowMulticast>false</AllowMulticast>" in text
    assert '<Peer address="127.0.0.1"/>' in text


def test_colcon_build_installs_executables(tmp_path):
    colcon = shutil.which("colcon", path=str(Path(sys.executable).parent))  # from requirements.txt
    assert colcon, "colcon (colcon-common-extensions, colcon-ros) is part of `make setup`"
    listed = subprocess.run([colcon, "--log-base", str(tmp_path / "log"), "list", "--base-paths", str(ROOT),
                             str(ROOT / "msg_defs")], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    # both manifests parse as ROS packages (a bad manifest would make colcon fall back to plain python)
    assert "force_graph\t" in listed.stdout and "(ros.ament_python)" in listed.stdout, listed.stdout + listed.stderr
    assert "force_graph_msgs\t" in listed.stdout and "(ros.ament_cmake)" in listed.stdout
    assert "WARNING" not in listed.stderr, listed.stderr
    out = subprocess.run([colcon, "--log-base", str(tmp_path / "log"), "build", "--base-paths", str(ROOT),
                          "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    prefix = tmp_path / "install" / "force_graph"
    exe = prefix / "lib" / "force_graph" / "wrench_talker"
    assert exe.is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "force_graph").is_file()
    assert (prefix / "share" / "force_graph" / "package.xml").is_file()
    site = next((prefix / "lib").glob("python3*/site-packages"))
    run = subprocess.run([str(exe), "--help"], env=dds_config.child_env(base={**os.environ, "PYTHONPATH": str(site)}),
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "| `rate` | float |" in run.stdout
    # every node's parameter declarations are installed beside its module, and load from there
    assert sorted(str(f.relative_to(ROOT)) for f in ROOT.glob("*/*parameters.yaml")) == PARAMETER_FILES
    for rel in PARAMETER_FILES:
        assert (site / rel).is_file(), f"{rel} not installed (setup.py package_data)"
    code = ("import importlib, sys\nfor name in sys.argv[1:]:\n"
            "    module = importlib.import_module(name)\n    print(module.__file__, len(module.SCHEMA.decls))")
    run = subprocess.run([sys.executable, "-c", code, *SCHEMA_MODULES], cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(site)}, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    for line in run.stdout.splitlines():
        path, count = line.rsplit(" ", 1)
        assert Path(path).is_relative_to(site) and int(count) > 0, line
    assert len(run.stdout.splitlines()) == len(SCHEMA_MODULES)

"""Issue 35's walkthrough of a new user: each friction it found, as a test that failed before the fix."""
import subprocess
import sys

import pytest

from force_graph import dds_config
from force_graph.launch import fgraph_argv


def _first_line_then_close(argv, domain_id) -> subprocess.CompletedProcess:
    """``argv | head -1``: read one line, close the pipe, let the command finish."""
    proc = subprocess.Popen(argv, env=dds_config.child_env(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read()
    return subprocess.CompletedProcess(argv, proc.wait(60), first, err)


@pytest.mark.parametrize("argv", [
    [sys.executable, "-c", "from opspace_controller.node import main; raise SystemExit(main())", "--help"],
    fgraph_argv("interface", "list"),
], ids=["node --help", "fgraph interface list"])
def test_a_closed_pipe_ends_a_command_quietly(argv, domain_id):
    out = _first_line_then_close(argv, domain_id)
    assert out.stdout and out.returncode == 0 and "Traceback" not in out.stderr, out.stderr[-2000:]


def test_typos_and_wrong_types_get_a_clear_answer(graph, domain_id):
    """With opspace_controller up: a wrong message type on its command topic is refused (exit 2, the
    type it uses, --force); a misspelled topic, node or parameter gets the close names."""
    from force_graph.launch import run_fgraph
    graph.start("opspace_controller")
    graph.wait_for_topic("/opspace/force_command", publishers=0, subscribers=1, timeout=30)
    graph.wait_for_topic("/opspace/state", publishers=1, timeout=30)
    wrench = "{force: {z: -10.0}}"
    out = run_fgraph(["topic", "pub", "-1", "/opspace/force_command", "geometry_msgs/msg/Wrench", wrench], domain_id)
    assert out.returncode == 2 and "geometry_msgs/msg/WrenchStamped" in out.stderr and "--force" in out.stderr, out
    out = run_fgraph(["topic", "pub", "-1", "-w", "0", "--force", "/opspace/force_command", "geometry_msgs/msg/Wrench",
                      wrench], domain_id)
    assert out.returncode == 0 and "publishing anyway" in out.stderr, out
    out = run_fgraph(["topic", "pub", "-1", "-w", "0", "/opspace/force_comand", "geometry_msgs/msg/WrenchStamped",
                      "{}"], domain_id)
    assert out.returncode == 0 and "did you mean '/opspace/force_command'" in out.stderr, out
    out = run_fgraph(["topic", "echo", "/opspace/stat", "--spin-time", "1"], domain_id)
    assert out.returncode == 2 and "did you mean '/opspace/state'" in out.stderr, out
    out = run_fgraph(["param", "get", "--timeout", "1", "opspace_contoller", "rate"], domain_id)
    assert out.returncode == 2 and "did you mean '/opspace_controller'" in out.stderr, out
    bad = subprocess.run([sys.executable, "-c", "from opspace_controller.node import main; raise SystemExit(main())",
                          "--ros-args", "-p", "kf_pp:=1.0"], env=dds_config.child_env(domain_id),
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "did you mean 'kf_p'" in bad.stderr, bad.stderr


@pytest.mark.parametrize("executable", ["sim_plant", "force_sensor_driver", "torque_servo", "dynamics_coefficients",
                                        "opspace_controller", "robot_state_publisher"])
def test_a_parameter_dump_loads_back_into_the_node(graph, domain_id, tmp_path, executable):
    """``fgraph param dump`` -> ``--params-file`` gives the node the same parameters (issue 35:
    ``force_axes: [2]`` came back as ``[2.0]``, a double array the node then refused)."""
    from force_graph.launch import run_fgraph
    params = {"force_axes": [2]} if executable == "opspace_controller" else {}
    proc = graph.start(executable, params=params)
    graph.wait_for_nodes([f"/{executable}"], timeout=30)

    def dump():
        out = run_fgraph(["param", "dump", executable, "--timeout", "10"], domain_id, timeout=60)
        assert out.returncode == 0, out.stderr
        return out.stdout
    first = dump()
    graph.stop(proc)
    (tmp_path / "dump.yaml").write_text(first)
    again = graph.start(executable, params_file=str(tmp_path / "dump.yaml"), label=f"{executable}_again")
    graph.wait_for_nodes([f"/{executable}"], timeout=30)
    assert again.alive and dump() == first, again.output()
    if params:
        assert "force_axes: [2]" in first, first


def test_a_params_file_entry_for_no_node_is_warned_about(graph, tmp_path):
    """Issue 35: a params file whose top key names no node (``opspace_control:``) was silently ignored."""
    f = tmp_path / "params.yaml"
    f.write_text("opspace_control:\n  ros__parameters:\n    rate: 100.0\n")
    proc = graph.start("opspace_controller", params_file=str(f))
    graph.wait(lambda: any("publishes [" in line for line in proc.lines), 30, "the start-up line")
    warned = [line for line in proc.lines if "[WARN]" in line and "has no entry for node" in line]
    assert warned and "'opspace_control' looks like a typo of 'opspace_controller'" in warned[0], proc.output()

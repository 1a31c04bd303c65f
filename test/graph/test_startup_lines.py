"""Every node of the graph says, once, at start-up, how it runs: its mode and rates, the topics it
publishes and subscribes and what it waits for (force_graph.startup.announce) -- issue 35 found
dynamics_coefficients silent and opspace_controller saying only 'holding: no wrench'."""
import pytest

from force_graph import plugins

GRAPH_NODES = [n for n in plugins.nodes() if n not in ("wrench_talker", "wrench_listener", "square_wave_commander")]


@pytest.mark.parametrize("executable", GRAPH_NODES)
def test_each_node_alone_with_defaults_logs_one_start_up_line(graph, executable):
    proc = graph.start(executable)
    graph.wait(lambda: any("publishes [" in line for line in proc.lines), 30, f"{executable}'s start-up line")
    lines = [line for line in proc.lines if "publishes [" in line]
    assert len(lines) == 1 and "[INFO]" in lines[0] and "subscribes [" in lines[0], proc.output()

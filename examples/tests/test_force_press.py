"""Example 2 (docs/testing.md): a force press through the whole graph in lockstep.  The five nodes run
as ``fgraph up --mode lockstep`` starts them (paper preset: a plane 2 cm below the tool); the test
commands -10 N along base z and asserts the ground-truth contact force the plant reports."""
import numpy as np


def test_the_whole_graph_presses_the_commanded_force(graph, probe):
    graph.up(preset="paper", mode="lockstep")
    probe.subscribe("/sim/contact")                        # keep every ground-truth contact sample
    probe.run_for(0.3)                                     # past the sensor's start-up tare
    probe.publish("/opspace/force_command", {"header": {"frame_id": "base_link"}, "wrench": {"force": {"z": -10.0}}},
                  type="geometry_msgs/msg/WrenchStamped")
    t = probe.run_for(2.5)                                 # plant time [s]
    last = [m.normal_force for m in probe.messages("/sim/contact")
            if m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec > t - 1.0]
    assert len(last) > 100 and abs(np.mean(last) - 10.0) < 1.0, np.mean(last)

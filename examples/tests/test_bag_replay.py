"""Example 3 (docs/testing.md): a bag replayed into a fresh node.  The shipped reference recording
``bags/torque_servo_square_wave`` holds a lockstep torque-servo run: its inputs (sensor samples, joint
states, torque commands) are played into a torque_servo started by the test, which must answer every
recorded sample with the voltage in the bag.

On one machine the answers are bit-identical to the bag; across CPUs, the OpenBLAS kernels numpy and
scipy pick move the last bits (docs/topics.md, "Reproducible where"), so they are compared within
COMMAND_TOLERANCE_V."""
from pathlib import Path

import numpy as np

from force_graph import bag
from force_graph.clock import stamp_to_ns
from force_graph.launch import fgraph_argv

BAG = Path(__file__).resolve().parents[2] / "bags" / "torque_servo_square_wave"
NS = "/redesign"
INPUTS = [f"{NS}/joint_torque_sensors/raw", f"{NS}/joint_states", f"{NS}/joint_torque_command"]
COMMAND_TOLERANCE_V = 1e-10
"""How far a replayed command may be from the recorded one [V].  Measured spread across OpenBLAS
kernels (``bench/kernel_spread.py replay``): 1.7e-14 V (Haswell, Nehalem, Sandybridge) and 3.1e-14 V
(Prescott) of commands up to 0.93 V.  The smallest defect the replay must catch, Coulomb compensation
0.02 -> 0.019 N m, moves all 915 commands past this tolerance, the largest by 7.2e-3 V: the margin is
3000x over the spread, 7e7x under the defect."""


def test_replayed_inputs_reproduce_recorded_actuator_commands(graph, probe, record_property):
    recorded = {stamp_to_ns(m.header.stamp): list(m.voltage) for _t, _s, m in bag.read(BAG, [f"{NS}/actuator_command"])}
    graph.start("torque_servo", namespace=NS, params={"mode": "lockstep", "preset": "redesigned", "rate": 500.0,
                                                      "lockstep_command_wait": 5.0})
    graph.wait_for_topic(f"{NS}/joint_torque_command", publishers=0, subscribers=1, timeout=30)
    probe.subscribe(f"{NS}/actuator_command", type="force_graph_msgs/msg/ActuatorCommand")
    # at the recorded rate: the player offers the recorded QoS (reliable, 10 samples of writer history),
    # which on a loaded machine can resend a lost sample within 20 ms at 500 Hz, 5 ms at --rate 4
    player = graph.start_command(fgraph_argv("bag", "play", str(BAG), "--rate", "1", "--topics", *INPUTS,
                                             "--wait-for-subscribers", "20"), "player")
    assert graph.wait_for_exit(player, 90) == 0, player.output()
    probe.node_spin(lambda: len(probe.messages(f"{NS}/actuator_command")) >= len(recorded), timeout=30)
    answers = {stamp_to_ns(m.header.stamp): list(m.voltage) for m in probe.messages(f"{NS}/actuator_command")}
    assert set(answers) == set(recorded), (len(answers), len(recorded))
    stamps = sorted(recorded)
    diff = np.abs(np.array([answers[t] for t in stamps]) - np.array([recorded[t] for t in stamps]))
    record_property("max_command_diff_V", float(diff.max()))     # bench/kernel_spread.py replay reads it
    worst = int(np.argmax(diff.max(axis=1)))
    assert diff.max() <= COMMAND_TOLERANCE_V, (
        f"{int((diff > COMMAND_TOLERANCE_V).any(axis=1).sum())} of {len(stamps)} commands differ by more than "
        f"{COMMAND_TOLERANCE_V:g} V, the largest by {diff.max():.3g} V at t = {stamps[worst] * 1e-9} s")

"""The shipped reference bag feeds a fresh node under test: the torque servo, replayed from
``bags/torque_servo_square_wave``, must answer with the very voltages recorded in the bag.

The bag is golden: only ``make bags`` writes it, and its hashes are committed in ``bags/SHA256SUMS``;
a bag rewritten by anything else (a demo, an experiment, a broken code path) fails here first."""

import hashlib
from pathlib import Path

import numpy as np

from force_graph import bag, qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import fgraph_argv
from force_graph.node import Node

BAG = Path(__file__).resolve().parents[2] / "bags" / "torque_servo_square_wave"
NS = "/redesign"
COMMAND_TOLERANCE_V = 1e-10
"""How far a replayed command may be from the recorded one [V].  On one machine the answers are
bit-identical; across CPUs the OpenBLAS kernels numpy/scipy pick (the servo's start-up design, small
matrix products) move the last bits: measured 1.7e-14 V (Haswell, Nehalem, Sandybridge kernels) and
3.1e-14 V (Prescott) of commands up to 0.93 V (``bench/kernel_spread.py replay``).  The smallest
defect the replay must catch, Coulomb compensation 0.02 -> 0.019 N m, moves all 915 commands past
this tolerance, the largest by 7.2e-3 V: the margin is 3000x over the spread, 7e7x under the defect."""
INPUTS = [f"{NS}/joint_torque_sensors/raw", f"{NS}/joint_states", f"{NS}/joint_torque_command"]


def _recorded_commands() -> dict[int, list[float]]:
    return {stamp_to_ns(msg.header.stamp): list(msg.voltage)
            for _topic, _t, msg in bag.read(BAG, [f"{NS}/actuator_command"])}


def test_reference_bag_is_the_committed_golden_bag():
    sums = (BAG.parent / "SHA256SUMS").read_text().split("\n")
    expected = {line.split()[1]: line.split()[0] for line in sums if line.strip()}
    files = sorted(p.name for p in BAG.iterdir())
    assert sorted(Path(name).name for name in expected) == files, (expected, files)
    for name, digest in expected.items():
        got = hashlib.sha256((BAG.parent / name).read_bytes()).hexdigest()
        assert got == digest, f"{name} differs from bags/SHA256SUMS: only `make bags` may rewrite the golden bag"


def test_reference_bag_is_complete_and_readable_by_rosbags():
    from rosbags.highlevel import AnyReader
    from force_graph import msgs
    with AnyReader([BAG], default_typestore=msgs.typestore()) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    info = bag.bag_info(BAG)
    assert info.lost_messages == 0
    assert counts[f"{NS}/actuator_command"] == counts[f"{NS}/joint_torque_sensors/raw"] > 500


def test_replayed_inputs_reproduce_recorded_actuator_commands(graph, domain_id, record_property):
    recorded = _recorded_commands()
    with Node("replay_probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        answers = {}
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", f"{NS}/actuator_command",
                                  lambda m: answers.__setitem__(stamp_to_ns(m.header.stamp), list(m.voltage)),
                                  qos.DEFAULT)
        graph.start("torque_servo", namespace=NS, params={"mode": "lockstep", "preset": "redesigned", "rate": 500.0,
                                                          "lockstep_command_wait": 5.0})
        graph.wait_for_topic(f"{NS}/joint_torque_command", publishers=0, subscribers=1, timeout=30)
        probe.spin(until=lambda: probe.subscriptions[-1].publisher_count > 0, timeout=30)
        player = graph.start_command(fgraph_argv("bag", "play", str(BAG), "--rate", "4", "--topics", *INPUTS,
                                                 "--wait-for-subscribers", "20"), "player")
        n = len(recorded)
        probe.spin(until=lambda: len(answers) >= n or not player.alive and len(answers) >= n, timeout=60)
        assert graph.wait_for_exit(player, 30) == 0, player.output()
        probe.spin(until=lambda: len(answers) >= n, timeout=10)
    assert set(answers) == set(recorded)
    stamps = sorted(recorded)
    diff = np.abs(np.array([answers[t] for t in stamps]) - np.array([recorded[t] for t in stamps]))
    worst = int(np.argmax(diff.max(axis=1)))
    record_property("max_command_diff_V", float(diff.max()))     # bench/kernel_spread.py replay reads it
    assert diff.max() <= COMMAND_TOLERANCE_V, (
        f"{int((diff > COMMAND_TOLERANCE_V).any(axis=1).sum())} of {n} commands differ by more than "
        f"{COMMAND_TOLERANCE_V:g} V, the largest by {diff.max():.3g} V at t = {stamps[worst] * 1e-9} s")

"""The shipped reference bag ``bags/torque_servo_square_wave``: complete, readable by rosbags, and the
committed one.  Replayed into a fresh torque servo it must give the recorded voltages back:
``examples/tests/test_bag_replay.py`` (a worked example of docs/testing.md, run by ``make test``).

The bag is golden: only ``make bags`` writes it, and its hashes are committed in ``bags/SHA256SUMS``;
a bag rewritten by anything else (a demo, an experiment, a broken code path) fails here first."""

import hashlib
from pathlib import Path

from force_graph import bag

BAG = Path(__file__).resolve().parents[2] / "bags" / "torque_servo_square_wave"
NS = "/redesign"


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

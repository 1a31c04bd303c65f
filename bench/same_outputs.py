"""Behaviour-preserving refactors: the graph's outputs before and after, byte for byte, on one machine.

    .venv/bin/python bench/same_outputs.py snapshot DIR      # run make demo's job and the golden replay
    .venv/bin/python bench/same_outputs.py compare A B       # exit 1 when A and B differ

``snapshot`` runs ``experiments.demo.force_task`` (the five nodes and the recorder, lockstep) into
``DIR/demo`` and the golden-bag replay test (``examples/tests/test_bag_replay.py``), then writes
``DIR/snapshot.json``: the demo's ``summary.json`` less what hangs on the wall clock (``wall_s``,
``real_time_factor``, and ``recorder``, whose message count includes the steady-timer ``/diagnostics``),
the count and SHA-256 of the CDR payloads of each command topic of the bag stamped within the demo's
plant time, in the order they were recorded (one writer per topic), and the replay's largest
difference from the committed bag.
Run it at the commit before a refactor and after it, on the same machine and wheels; across CPUs the
numbers move in their last bits (docs/topics.md, "Reproducible where").
"""
from __future__ import annotations

import argparse
import hashlib
import json
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from force_graph import bag  # noqa: E402

TOPICS = ("/joint_torque_command", "/actuator_command")
WALL_KEYS = ("wall_s", "real_time_factor", "recorder")
REPLAY_TEST = "examples/tests/test_bag_replay.py"


def header_stamp_ns(cdr: bytes) -> int:
    """``header.stamp`` of a little-endian plain-CDR message whose first field is a std_msgs/Header."""
    sec, nanosec = struct.unpack_from("<iI", cdr, 4)
    return sec * 1_000_000_000 + nanosec


def topic_digests(bag_dir: Path, until_ns: int) -> dict[str, dict]:
    """Per topic: message count and SHA-256 of the payloads stamped up to ``until_ns``, concatenated in
    recorded order (what comes after the demo's plant time hangs on when the recorder stopped)."""
    out = {t: {"count": 0, "sha256": hashlib.sha256()} for t in TOPICS}
    for m in bag.read_raw(bag_dir, TOPICS):
        if header_stamp_ns(m.data) > until_ns:
            continue
        out[m.topic]["count"] += 1
        out[m.topic]["sha256"].update(m.data)
    return {t: {"count": d["count"], "sha256": d["sha256"].hexdigest()} for t, d in out.items()}


def replay_max_diff(folder: Path) -> float:
    """The golden replay test's largest command difference from the committed bag [V]."""
    xml = folder / "replay.xml"
    subprocess.run([sys.executable, "-m", "pytest", "-q", REPLAY_TEST, "-p", "no:cacheprovider",
                    "-o", "junit_family=legacy", f"--junitxml={xml}"], cwd=REPO, check=True)
    prop = ET.parse(xml).find(".//property[@name='max_command_diff_V']")
    return float(prop.get("value"))


def snapshot(folder: Path) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "experiments.demo.force_task", "--out", str(folder / "demo")],
                   cwd=REPO, check=True)
    summary = json.loads((folder / "demo" / "summary.json").read_text())
    snap = {"summary": {k: v for k, v in summary.items() if k not in WALL_KEYS},
            "topics": topic_digests(folder / "demo" / "bag", int(round(summary["plant_s"] * 1e9))),
            "replay_max_command_diff_V": replay_max_diff(folder)}
    (folder / "snapshot.json").write_text(json.dumps(snap, indent=2, sort_keys=True))
    return snap


def differences(a, b, path: str = "") -> list[str]:
    """Dotted paths where ``a`` and ``b`` differ (exact comparison: floats included)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b)) for d in differences(a.get(k), b.get(k), f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("snapshot")
    s.add_argument("folder", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    if args.what == "snapshot":
        snap = snapshot(args.folder)
        print(json.dumps(snap["topics"], indent=2))
        return 0
    load = lambda p: json.loads((p / "snapshot.json" if p.is_dir() else p).read_text())
    diff = differences(load(args.a), load(args.b))
    print("\n".join(diff) if diff else f"equal: {args.a} and {args.b} (summary, {', '.join(TOPICS)}, replay)")
    return 1 if diff else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""bench/soak.py: the default-suite smoke runs the tool for 10 s on the joint-3 rig and checks that
it runs and reports (every figure present, recorder loss zero, all nodes alive); the CI smoke
(``timing``: 60 s of wall clock, the full PUMA graph) also checks memory stays flat."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from force_graph import dds_config

SOAK = Path(__file__).resolve().parents[2] / "bench" / "soak.py"
FIGURES = ("plant_steps", "stale_command_periods", "late_command_periods", "deadline_miss_rate",
           "servo_missed_samples", "servo_watchdog_trips", "latency_p99_s", "latency_max_s", "memory", "recorder")


def _run(domain_id, tmp_path, seconds, graph, timeout):
    out = subprocess.run([sys.executable, str(SOAK), "--seconds", str(seconds), "--graph", graph,
                          "--sample-period", "0.5", "--out", str(tmp_path)],
                         env=dds_config.child_env(domain_id), capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    report = json.loads((tmp_path / "soak.json").read_text())
    assert "| deadline_miss_rate |" in out.stdout and "growth [MB/min]" in out.stdout
    return report


def test_soak_tool_runs_and_reports(domain_id, tmp_path):
    r = _run(domain_id, tmp_path, 10, "rig", 180)
    assert all(k in r for k in FIGURES)
    assert r["plant_steps"] > 0 and r["commands_seen"] > 0 and 0.0 <= r["deadline_miss_rate"] <= 1.0
    assert set(r["memory"]) == {"sim_plant", "torque_servo", "commander", "recorder"}
    assert all(m["samples"] >= 10 and m["rss_start_mb"] > 10 for m in r["memory"].values())
    assert r["recorder"]["lost_known"] == 0 and r["recorder"]["recorded"] == r["recorder"]["received"] > 0
    assert all(r["alive"].values())


@pytest.mark.timing
def test_soak_60s_full_graph_memory_flat_no_recorder_loss(domain_id, tmp_path):
    r = _run(domain_id, tmp_path, 60, "arm", 400)
    assert all(r["alive"].values())
    assert r["recorder"]["lost_known"] == 0 and r["recorder"]["recorded"] == r["recorder"]["received"]
    for name, m in r["memory"].items():     # flat after warm-up: under 1 MB/min over the second half
        assert abs(m["growth_2nd_half_mb_per_min"]) < 1.0, (name, m)

"""bench/graph_rates.py as a 2-second smoke run: the whole graph starts, runs and the table comes out
well formed (every loop row, the latency, coefficient-age and recorder rows, numbers where numbers
belong).  Asserts nothing about timing: the figures themselves are the benchmark's business."""

import re
import subprocess
import sys
from pathlib import Path

from force_graph import dds_config

ROOT = Path(__file__).resolve().parents[2]
LOOPS = ("sensor", "torque servo", "opspace", "coefficients", "plant")
NUM = r"-?\d+(\.\d+)?"


def test_graph_rates_produces_its_table(domain_id, tmp_path):
    out = tmp_path / "graph_rates"
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "graph_rates.py"), "--seconds", "2", "--settle", "0.5",
                           "--presets", "paper", "--no-baselines", "--out", str(out)],
                          env=dds_config.child_env(domain_id), cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| paper |")]
    cells = [[c.strip() for c in row.strip("|").split("|")] for row in rows]
    assert all(len(c) == 7 for c in cells), rows
    by_quantity = {c[1]: c for c in cells}
    for loop in LOOPS:
        row = next(c for q, c in by_quantity.items() if q.startswith(f"{loop} rate [Hz]"))
        assert re.fullmatch(NUM, row[2]) and re.fullmatch(NUM, row[3]), row      # nominal, achieved
        assert re.fullmatch(NUM + " %", row[4]) and re.fullmatch(NUM, row[6]), row  # missed, CPU
    for quantity in ("sensor -> amplifier command [us]", "coefficient age at use [us]"):
        assert all(re.fullmatch(NUM, x) for x in by_quantity[quantity][3:6]), by_quantity[quantity]
    assert re.fullmatch(r"\d+", by_quantity["recorder: messages lost"][3]), by_quantity["recorder: messages lost"]
    assert (out / "graph_rates.md").read_text().strip() == proc.stdout.strip()


def test_host_stalls_produces_its_table():
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "host_stalls.py"), "--seconds", "0.5"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    row = [c.strip() for c in proc.stdout.strip().splitlines()[-1].strip("|").split("|")]
    assert row[0] == "250" and all(re.fullmatch(NUM, x) for x in row[1:]), row
    assert float(row[1]) <= float(row[2]) <= float(row[3]), row               # p50 <= p99 <= max
    assert "SCHED_FIFO 70" in proc.stdout or "refused" in proc.stdout, proc.stdout

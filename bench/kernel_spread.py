"""How far results move across CPUs: the same runs under several OpenBLAS kernel sets.

    .venv/bin/python bench/kernel_spread.py report [--cores Prescott,Nehalem,Sandybridge,Haswell]
                                                    [--only khatib1987/fig4,...] [--jobs 2] [--out DIR] [--reuse]
    .venv/bin/python bench/kernel_spread.py replay [--cores ...] [--out DIR]

numpy and scipy ship one OpenBLAS built for every x86-64 core (DYNAMIC_ARCH); at start-up it picks
the kernels for the CPU it finds, and ``OPENBLAS_CORETYPE`` forces another set.  Kernels differ in
summation order and FMA use, so results are bit-identical on one machine but move in their last
bits from one CPU to the next.  This bench measures by how much, on one machine, by forcing each
kernel set in turn (a core the CPU cannot run, e.g. SkylakeX without AVX-512, is refused).

``report``: every producer of ``docs/reproduction.md`` (``experiments.report.PRODUCERS``, less the
wall-clock routine timing) under each kernel set into ``DIR/<core>/results``; then, per claim of the
report, each number of ours under each kernel set, its spread (max - min) and the rendered cell.
``replay``: the golden-bag replay test (``examples/tests/test_bag_replay.py``) under each
kernel set; its largest command difference from the committed bag [V].
Never asserts; prints a Markdown table and writes it to ``DIR/<mode>.md`` (default
``out/bench/kernel_spread``).  DDS domains 150.. (one per parallel job), loopback configuration.
"""
from __future__ import annotations

import argparse
import math
import os
import queue
import shlex
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from experiments import report  # noqa: E402
from force_graph import dds_config  # noqa: E402

CORES = ("Prescott", "Nehalem", "Sandybridge", "Haswell")
TIMING = {"volpe_khosla1993/routine_timing"}   # wall-clock figures: their spread is the host's, not the kernels'
REPLAY_TEST = "examples/tests/test_bag_replay.py"


def core_name(core: str) -> str:
    """The kernel set OpenBLAS actually runs under ``OPENBLAS_CORETYPE=core`` (e.g. Prescott -> Katmai)."""
    code = ("import ctypes, glob, os, numpy\n"
            "lib = glob.glob(os.path.join(os.path.dirname(numpy.__file__), '..', 'numpy.libs', '*openblas*'))\n"
            "f = getattr(ctypes.CDLL(lib[0]), 'scipy_openblas_get_corename64_', None) if lib else None\n"
            "if f is not None: f.restype = ctypes.c_char_p\n"
            "print(f().decode() if f is not None else '?')")
    out = subprocess.run([sys.executable, "-c", code], env=_env(core), capture_output=True, text=True)
    return out.stdout.strip() or f"refused ({out.stderr.strip()[-80:]})"


def _env(core: str, domain: int | None = None) -> dict:
    env = dict(os.environ, OPENBLAS_CORETYPE=core, PYTHONPATH=str(REPO))
    if domain is not None:
        env[dds_config.ENV_DOMAIN] = str(domain)
    return env


def producer_argv(p: report.Producer, results: Path) -> list[str]:
    """The producer's command with its outputs moved under ``results``."""
    argv = [sys.executable if a == "python" else a for a in shlex.split(p.command)]
    argv = [f"{results.parent}/{a}" if a.startswith("out/") else a.replace("docs/experiments/results", str(results))
            for a in argv]
    if "--capture" in argv:
        argv += ["--results", str(results)]
    return argv


def run_report(cores, only, jobs: int, out: Path, reuse: bool = False) -> str:
    producers = [p for f, p in report.PRODUCERS.items() if f not in TIMING and (not only or f in only)]
    work = [(c, p) for c in cores for p in producers]
    t0 = time.monotonic()
    domains: queue.Queue = queue.Queue()
    for d in range(150, 150 + jobs):
        domains.put(d)

    def one(item):
        core, p = item
        results = out / core / "results"
        if reuse and any((results / p.folder).glob("*.json")):
            return 0                                  # --reuse: this kernel set's run of it is there
        log = out / core / "logs" / (p.folder.replace("/", "_") + ".log")
        log.parent.mkdir(parents=True, exist_ok=True)
        t = time.monotonic()
        domain = domains.get()                       # one DDS domain per running job
        try:
            with open(log, "w") as f:
                rc = subprocess.run(producer_argv(p, results), cwd=REPO, env=_env(core, domain),
                                    stdout=f, stderr=subprocess.STDOUT).returncode
        finally:
            domains.put(domain)
        print(f"  {core:12s} {p.folder:36s} rc {rc}  {time.monotonic() - t:6.1f} s", flush=True)
        return rc

    with ThreadPoolExecutor(jobs) as ex:
        rcs = list(ex.map(one, work))
    lines = [f"# Cross-kernel spread of docs/reproduction.md ({len(producers)} producers, "
             f"{time.monotonic() - t0:.0f} s)", "",
             "kernels: " + ", ".join(f"{c} -> {core_name(c)}" for c in cores),
             f"failed runs: {sum(rc != 0 for rc in rcs)}", "",
             "| # | claim | max spread (abs) | max spread (rel) | cell under each kernel (one if all equal) |",
             "|---|---|---|---|---|"]
    for i, c in enumerate(report.CLAIMS, 1):
        if report.producer_of(c).folder in TIMING or (only and report.producer_of(c).folder not in only):
            continue
        vals, cells = [], []
        for core in cores:
            try:
                vals.append([o.value(out / core / "results") for o in c.ours])
                cells.append(report.render_row(c, out / core / "results"))
            except report.PathError as e:
                vals.append(None)
                cells.append(f"({e})")
        ok = [v for v in vals if v is not None]
        absd = reld = 0.0
        for k in range(len(c.ours)):
            xs = [float(v[k]) for v in ok]
            if xs:
                d = max(xs) - min(xs)
                absd, reld = max(absd, d), max(reld, d / max(max(abs(x) for x in xs), 1e-300))
        shown = cells[0] if len(set(cells)) == 1 else " / ".join(cells)
        lines.append(f"| {i} | {c.claim} | {absd:.3g} | {reld:.3g} | {report._cell(shown)} |")
    return "\n".join(lines) + "\n"


def run_replay(cores, out: Path) -> str:
    lines = ["# Golden-bag replay under each kernel set", "",
             "| OPENBLAS_CORETYPE | kernels | result | largest command difference from the bag [V] |",
             "|---|---|---|---|"]
    for i, core in enumerate(cores):
        xml = out / f"replay_{core}.xml"
        xml.parent.mkdir(parents=True, exist_ok=True)
        rc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", REPLAY_TEST,
                             f"--junitxml={xml}"], cwd=REPO, env=_env(core, 150 + i),
                            capture_output=True, text=True).returncode
        props = {p.get("name"): p.get("value") for p in ET.parse(xml).iter("property")} if xml.exists() else {}
        diff = float(props.get("max_command_diff_V", "nan"))
        lines.append(f"| {core} | {core_name(core)} | {'pass' if rc == 0 else 'FAIL'} | "
                     f"{'-' if math.isnan(diff) else f'{diff:.3g}'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("report", "replay"))
    ap.add_argument("--cores", default=",".join(CORES), help="OPENBLAS_CORETYPE values, comma-separated")
    ap.add_argument("--only", default="", help="report: these producer folders only (comma-separated)")
    ap.add_argument("--jobs", type=int, default=2, help="report: runs in parallel (default 2)")
    ap.add_argument("--reuse", action="store_true", help="report: keep the results an earlier run left in --out")
    ap.add_argument("--out", type=Path, default=REPO / "out" / "bench" / "kernel_spread")
    a = ap.parse_args(argv)
    cores = [c for c in a.cores.split(",") if c]
    only = {f for f in a.only.split(",") if f}
    dds_config.ensure_config()
    text = run_report(cores, only, a.jobs, a.out, a.reuse) if a.what == "report" else run_replay(cores, a.out)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{a.what}.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

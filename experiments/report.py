"""The reproduction report: every quantitative claim of the four papers, the paper's figure beside ours.

    .venv/bin/python -m experiments.report [--results DIR] [--out FILE] [--check]
    .venv/bin/python -m experiments.report --capture eq22|routine_timing [--results DIR]

Renders ``docs/reproduction.md`` and ``<results>/README.md`` from data only: the JSON result files
under ``--results`` (default ``docs/experiments/results/``, one folder per paper/figure, as the
experiment scripts and benches write them) and each paper's ``experiments/<paper>/claims.yaml``.
``--check`` compares the render with the files on disk instead of writing them (exit 1 when they
differ).  ``--capture NAME`` runs the producer whose command it is (its ``capture`` module's
``main``, with ``--out`` its results folder).

A claims file (every key but those marked optional is required)::

    paper: Khatib 1987                  # the report's paper column
    producers:                          # one per results folder, in the README's order
      - folder: khatib1987/fig4         # under --results
        command: python -m experiments.khatib1987.fig4 --out docs/experiments/results/khatib1987/fig4
        copied_from: out/...            # optional: the JSON is a copy of an earlier run's
        note: ...                       # optional: run time, provenance
        capture: MODULE [ARGS]          # for `experiments.report --capture NAME` commands only
    claims:                             # one per row, in order
      - claim: "Fig 4: ..."             # citing the paper's equation or figure
        paper_says: (qualitative)       # the paper's figure as printed
        template: "{0:.3f} and {1:.1e}" # the ours cell: str.format of the values, each used once
        file: khatib1987/fig4/fig4.json # optional: the result file of values that name none
        ours:                           # a key path (experiments.common.keypath), or a mapping
          - rows[k_vq=0].final_joint_speed
          - key: rows[*].final_joint_speed
            agg: max                    # optional: max, min, maxabs or count of what it selects
            scale: 1000                 # optional: e.g. s to ms
            file: khatib1987/fig4/fig4.json  # optional
        plot: docs/experiments/...png   # optional
        differs: ...                    # optional: where ours differs, and why
"""
from __future__ import annotations

import argparse
import functools
import importlib
import json
import math
import os
import string
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from force_graph import progress
from experiments.common.keypath import PathError, parse, resolve
from experiments.common.output import REPO

DEFAULT_RESULTS = REPO / "docs" / "experiments" / "results"
DEFAULT_OUT = REPO / "docs" / "reproduction.md"
EXPERIMENTS = Path(__file__).resolve().parent
PAPER_ORDER = ("pfeffer1989", "khatib1987", "volpe_khosla1993", "lawrence1988")
"""The papers in the report's order; each has ``experiments/<paper>/claims.yaml``."""
CAPTURE = "python -m experiments.report --capture "

class ClaimsError(ValueError):
    """A malformed claims file: the message names the file and the claim or producer."""


@functools.lru_cache(maxsize=64)
def _load(path: str, mtime_ns: int, size: int):
    """A result file's JSON, parsed once per version of the file (mtime and size are the cache key)."""
    return json.loads(Path(path).read_text())


_AGG = {"max": max, "min": min, "count": len, "maxabs": lambda xs: max(abs(x) for x in xs)}


@dataclass(frozen=True)
class Ours:
    """One number of ours: ``file`` (relative to the results folder), a ``key`` path in it,
    optionally a reduction ``agg`` over what the path selects and a ``scale`` (e.g. 1000 for ms)."""

    file: str
    key: str
    agg: str | None = None
    scale: float = 1.0

    def value(self, results: Path):
        f = Path(results) / self.file
        if not f.is_file():
            raise PathError(f"{self.file}: no such result file under {results}")
        try:
            st = f.stat()
            vals = resolve(_load(str(f.resolve()), st.st_mtime_ns, st.st_size), self.key)
        except PathError as e:
            raise PathError(f"{self.file}: {e}") from None
        if self.agg is None:
            if len(vals) != 1:
                raise PathError(f"{self.file}: {self.key!r} selects {len(vals)} values; give agg")
            v = vals[0]
        else:
            if self.agg not in _AGG:
                raise PathError(f"unknown agg {self.agg!r}")
            bad = [x for x in vals if x is None or isinstance(x, (str, dict, list))]
            if bad and self.agg != "count":
                raise PathError(f"{self.file}: {self.key!r} selects non-numbers {bad[:3]!r}")
            v = _AGG[self.agg](vals)
        if isinstance(v, bool):
            return v
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise PathError(f"{self.file}: {self.key!r} is {v!r}, not a finite number")
        return v * self.scale if self.scale != 1 else v


@dataclass(frozen=True)
class Claim:
    """One row: the paper's claim, its figure as printed, ours (``template`` formatted with the
    ``ours`` values in order), the plot that shows it and, where we differ, why."""

    paper: str
    claim: str
    paper_says: str
    template: str
    ours: tuple
    plot: str = ""
    differs: str = ""


@dataclass(frozen=True)
class Producer:
    """How a results folder is made: the command, and whether the committed JSON is from a run with
    that command into the results folder or copied from an earlier run (``copied_from``)."""

    folder: str
    command: str
    copied_from: str = ""
    note: str = ""
    capture: str = ""

    @property
    def module(self) -> str:
        """The Python module (``-m X``) or the script path the command runs."""
        parts = self.command.split()
        return parts[parts.index("-m") + 1] if "-m" in parts else parts[0]


# ---------------------------------------------------------------------------------------------
# Claims files
# ---------------------------------------------------------------------------------------------
_PRODUCER_KEYS = {"folder": True, "command": True, "copied_from": False, "note": False, "capture": False}
_CLAIM_KEYS = {"claim": True, "paper_says": True, "template": True, "ours": True, "file": False,
               "plot": False, "differs": False}
_VALUE_KEYS = {"key": True, "file": False, "agg": False, "scale": False}
_NOT_STRINGS = {"producers", "claims", "ours", "scale"}


def _fields(where: str, d, spec: dict) -> dict:
    """``d`` checked against ``spec`` (key -> required): a mapping of strings with no unknown key."""
    if not isinstance(d, dict):
        raise ClaimsError(f"{where}: expected a mapping, got {type(d).__name__}")
    unknown = sorted(set(d) - set(spec))
    missing = [k for k, req in spec.items() if req and k not in d]
    if unknown or missing:
        raise ClaimsError(f"{where}: " + "; ".join(
            ([f"unknown key(s) {', '.join(map(str, unknown))}"] if unknown else [])
            + ([f"missing {', '.join(missing)}"] if missing else [])))
    for k, v in d.items():
        if k not in _NOT_STRINGS and not (isinstance(v, str) and v):
            raise ClaimsError(f"{where}: {k} must be a non-empty string, got {v!r}")
    return d


def _value(where: str, v, default_file: str | None) -> Ours:
    d = _fields(where, {"key": v} if isinstance(v, str) else v, _VALUE_KEYS)
    file = d.get("file", default_file)
    if file is None:
        raise ClaimsError(f"{where}: no file (give one for the claim or the value)")
    if d.get("agg") is not None and d["agg"] not in _AGG:
        raise ClaimsError(f"{where}: agg {d['agg']!r} is not one of {', '.join(_AGG)}")
    scale = d.get("scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not math.isfinite(scale):
        raise ClaimsError(f"{where}: scale {scale!r} is not a number")
    try:
        parse(d["key"])
    except PathError as e:
        raise ClaimsError(f"{where}: {e}") from None
    return Ours(file, d["key"], d.get("agg"), float(scale))


def _check_template(where: str, template: str, n: int) -> None:
    try:
        fields = [f for _, f, _, _ in string.Formatter().parse(template) if f is not None]
    except ValueError as e:
        raise ClaimsError(f"{where}: template {template!r}: {e}") from None
    if not all(f.isdigit() for f in fields) or sorted(map(int, fields)) != list(range(n)):
        raise ClaimsError(f"{where}: template {template!r} must use each of {{0}}..{{{n - 1}}} once for the "
                          f"{n} values of ours; it uses {fields}")


def _shown(path: Path) -> str:
    path = Path(path).resolve()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def load_claims(path: Path, paper: str | None = None) -> tuple[str, list[Producer], list[Claim]]:
    """One paper's claims file: (the paper's name, its producers, its claims), validated."""
    path = Path(path)
    paper, name = paper or path.parent.name, _shown(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ClaimsError(f"{name}: {e}") from None
    data = _fields(name, data, {"paper": True, "producers": True, "claims": True})
    if not isinstance(data["producers"], list):
        raise ClaimsError(f"{name}: producers must be a list")
    producers = []
    for i, p in enumerate(data["producers"], 1):
        where = f"{name}: producer {i}" + (f" ({p['folder']!r})" if isinstance(p, dict) and "folder" in p else "")
        p = _fields(where, p, _PRODUCER_KEYS)
        if p["command"].startswith(CAPTURE) != bool(p.get("capture")):
            raise ClaimsError(f"{where}: a `{CAPTURE.strip()} NAME` command needs capture: MODULE, and only it")
        producers.append(Producer(**p))
    if not isinstance(data["claims"], list) or not data["claims"]:
        raise ClaimsError(f"{name}: claims must be a non-empty list")
    claims = []
    for i, c in enumerate(data["claims"], 1):
        where = f"{name}: claim {i}" + (f" ({c['claim']!r})" if isinstance(c, dict) and "claim" in c else "")
        c = _fields(where, c, _CLAIM_KEYS)
        if not isinstance(c["ours"], list) or not c["ours"]:
            raise ClaimsError(f"{where}: ours must be a non-empty list of values")
        ours = tuple(_value(f"{where}: ours[{j}]", v, c.get("file")) for j, v in enumerate(c["ours"]))
        _check_template(where, c["template"], len(ours))
        claims.append(Claim(paper, c["claim"], c["paper_says"], c["template"], ours,
                            c.get("plot", ""), c.get("differs", "")))
    return data["paper"], producers, claims


def load_all(papers=PAPER_ORDER, root: Path = EXPERIMENTS):
    """Every paper's claims: ({paper: name}, {folder: Producer}, claims), each value's folder produced."""
    names, producers, claims = {}, {}, []
    for paper in papers:
        f = Path(root) / paper / "claims.yaml"
        names[paper], prods, cl = load_claims(f, paper)
        for p in prods:
            if p.folder in producers:
                raise ClaimsError(f"{_shown(f)}: producer folder {p.folder!r} given twice")
            producers[p.folder] = p
        claims += [(f, i, c) for i, c in enumerate(cl, 1)]
    for f, i, c in claims:
        for o in c.ours:
            if str(Path(o.file).parent) not in producers:
                raise ClaimsError(f"{_shown(f)}: claim {i} ({c.claim!r}): {o.file} is in no producer's folder")
    return names, producers, tuple(c for _, _, c in claims)


try:
    PAPERS, PRODUCERS, CLAIMS = load_all()
except ClaimsError as e:
    if __name__ != "__main__":
        raise
    sys.exit(f"experiments.report: {e}")


def producer_of(claim: Claim) -> Producer:
    """The producer of a claim's first value (the command shown in its row)."""
    return PRODUCERS[str(Path(claim.ours[0].file).parent)]


# ---------------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------------
def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_row(claim: Claim, results: Path) -> str:
    """The ``ours`` cell of one claim."""
    vals = [o.value(results) for o in claim.ours]
    return claim.template.format(*(("yes" if v else "no") if isinstance(v, bool) else v for v in vals))


def render(results: Path = DEFAULT_RESULTS) -> str:
    """The whole Markdown report from the JSON files under ``results``."""
    results = Path(results)
    out = [
        "# Reproduction report",
        "",
        "Generated by `python -m experiments.report` from the JSON files in "
        "[`experiments/results/`](experiments/results/README.md); do not edit by hand "
        "(`python -m experiments.report --check` fails when this file is stale). Every number in the "
        "*ours* column is read from the JSON key listed under [Sources](#sources); the paper's "
        "figure is as printed. Timing rows were measured on 2 cores shared with other jobs.",
        "",
        "| # | paper | claim | paper's figure | ours | command | plot | where ours differs, why |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, c in enumerate(CLAIMS, 1):
        prod = producer_of(c)
        plot = f"[{Path(c.plot).name}]({os.path.relpath(REPO / c.plot, DEFAULT_OUT.parent)})" if c.plot else "–"
        out.append("| " + " | ".join(_cell(x) for x in (
            str(i), PAPERS[c.paper], c.claim, c.paper_says, render_row(c, results),
            f"`{prod.command}`", plot, c.differs or "–")) + " |")
    out += ["", "## Sources", "", "| # | JSON file (under docs/experiments/results/) | key |", "|---|---|---|"]
    for i, c in enumerate(CLAIMS, 1):
        for o in c.ours:
            key = o.key + (f" → {o.agg}" if o.agg else "") + (f" × {o.scale:g}" if o.scale != 1 else "")
            out.append(f"| {i} | `{o.file}` | `{_cell(key)}` |")
    out += ["", "How each results folder is made (run or copied, and the command): "
            "[experiments/results/README.md](experiments/results/README.md)."]
    return "\n".join(out) + "\n"


def render_readme() -> str:
    """``docs/experiments/results/README.md``: where each folder's JSON comes from."""
    out = ["# Reference results for docs/reproduction.md", "",
           "Written by `python -m experiments.report` (do not edit by hand). The experiment scripts' JSON, "
           "one folder per paper/figure, as the scripts write them into `--out`; only `*.json` is kept "
           "(`.gitignore` here drops the PNGs, text and bags the scripts write beside them).", "",
           "Regenerate a folder with its command (from the repository root, `.venv/bin/python`), then "
           "`python -m experiments.report` re-renders `docs/reproduction.md`. Folders marked *copied* hold "
           "the JSON of an earlier run of the same command (the long runs, or runs through node "
           "processes), copied from the path given.", "",
           "| folder | command | JSON |", "|---|---|---|"]
    for p in PRODUCERS.values():
        how = f"copied from `{p.copied_from}`" if p.copied_from else "written by the command"
        out.append(f"| `{p.folder}` | `{p.command}` | {how}{'; ' + p.note if p.note else ''} |")
    return "\n".join(out) + "\n"


CAPTURES = {p.command[len(CAPTURE):].strip(): p for p in PRODUCERS.values() if p.capture}


def capture(name: str, results: Path) -> None:
    """Run the producer of ``python -m experiments.report --capture name`` into its results folder."""
    p = CAPTURES[name]
    module, *args = p.capture.split()
    importlib.import_module(module).main([*args, "--out", str(Path(results) / p.folder)])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=DEFAULT_RESULTS,
                    help="folder of result JSONs (default: docs/experiments/results)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="Markdown file (default: docs/reproduction.md)")
    ap.add_argument("--check", action="store_true", help="exit 1 if --out differs from the render")
    ap.add_argument("--capture", choices=sorted(CAPTURES), help="run the producer of that results folder")
    args = ap.parse_args(argv)
    if args.capture:
        capture(args.capture, args.results)
        return 0
    try:
        text = render(args.results)
    except PathError as e:
        print(f"experiments.report: {e}", file=sys.stderr)
        return 2
    files = {args.out: text, args.results / "README.md": render_readme()}
    if args.check:
        stale = [str(f) for f, t in files.items() if not f.is_file() or f.read_text() != t]
        if stale:
            print(f"{', '.join(stale)} stale: run python -m experiments.report")
            return 1
        return 0
    for f, t in files.items():
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(t)
    progress.done(list(files))
    return 0


if __name__ == "__main__":
    sys.exit(main())

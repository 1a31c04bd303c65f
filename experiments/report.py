"""The reproduction report: every quantitative claim of the four papers, the paper's figure beside ours.

    .venv/bin/python -m experiments.report [--results DIR] [--out FILE] [--check]
    .venv/bin/python -m experiments.report --capture eq22|routine_timing [--results DIR]

Renders ``docs/reproduction.md`` from the JSON result files under ``--results`` (default
``docs/experiments/results/``, one subfolder per paper/figure as the experiment scripts write
them). Each row of the table is data (``CLAIMS``): the paper's figure as printed, a template for
ours whose every number is read from a JSON key (``Ours``), and a one-line reason where the two
differ. ``--check`` renders and compares with the file on disk instead of writing it (exit 1 when
they differ). ``--capture`` writes the JSON of the two producers that only print their tables
(``torque_servo.design``'s eq (22) reproduction, ``bench/routine_timing.py``).
"""
from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from force_graph import progress
from experiments.common.output import REPO

DEFAULT_RESULTS = REPO / "docs" / "experiments" / "results"
DEFAULT_OUT = REPO / "docs" / "reproduction.md"

PAPERS = {
    "pfeffer1989": "Pfeffer, Khatib & Hake 1989",
    "khatib1987": "Khatib 1987",
    "volpe_khosla1993": "Volpe & Khosla 1993",
    "lawrence1988": "Lawrence 1988",
}


# ---------------------------------------------------------------------------------------------
# JSON key paths: ``a.b[2].c``, ``rows[case=eq23 as printed].x``, ``rows[*].x``,
# ``rows[joint=3,case="torque feedback 500 Hz"].peak_error``.  A selector may match several
# list items; ``Ours.agg`` then reduces them (max, min, maxabs, count, all, any).
# ---------------------------------------------------------------------------------------------
_TOKEN = re.compile(r"\[([^\]]*)\]|\.?([^.\[\]]+)")
_COND = re.compile(r'\s*([^=<>!,\s]+)\s*(<=|>=|!=|=|<|>)\s*("([^"]*)"|[^,]*)\s*(?:,|$)')


class PathError(KeyError):
    """A key path that does not resolve in its JSON file."""

    def __str__(self) -> str:  # KeyError quotes its argument; a plain one-line message reads better
        return str(self.args[0])


def _parse(path: str) -> list:
    steps, pos = [], 0
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if not m or m.end() == pos:
            raise PathError(f"bad key path {path!r} at {path[pos:]!r}")
        pos = m.end()
        if m.group(2) is not None:
            steps.append(m.group(2))
            continue
        inner = m.group(1).strip()
        if inner == "*":
            steps.append(("*",))
        elif len(inner) >= 2 and inner[0] == inner[-1] == '"':
            steps.append(inner[1:-1])  # ["key with . or [ ]"]
        elif re.fullmatch(r"-?\d+", inner):
            steps.append(int(inner))
        else:
            conds, cpos = [], 0
            while cpos < len(inner):
                c = _COND.match(inner, cpos)
                if not c or c.end() == cpos:
                    raise PathError(f"bad selector [{inner}] in {path!r}")
                conds.append((c.group(1), c.group(2), c.group(4) if c.group(4) is not None else c.group(3).strip()))
                cpos = c.end()
            steps.append(("where", tuple(conds)))
    return steps


def _compare(value, op: str, wanted: str) -> bool:
    if op in ("<", ">", "<=", ">="):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        w = float(wanted)
        return {"<": value < w, ">": value > w, "<=": value <= w, ">=": value >= w}[op]
    return _equal(value, wanted) == (op == "=")


def _equal(value, wanted: str) -> bool:
    if isinstance(value, bool) or value is None:
        return str(value).lower() == wanted.lower()
    if isinstance(value, (int, float)):
        try:
            return math.isclose(float(value), float(wanted), rel_tol=1e-12, abs_tol=1e-12)
        except ValueError:
            return False
    return str(value) == wanted


def resolve(data, path: str) -> list:
    """All values ``path`` selects in ``data`` (a list: selectors fan out)."""
    nodes = [data]
    for step in _parse(path):
        nxt = []
        for node in nodes:
            if isinstance(step, str):
                if not isinstance(node, dict) or step not in node:
                    raise PathError(f"no key {step!r} (path {path!r})")
                nxt.append(node[step])
            elif isinstance(step, int):
                if not isinstance(node, list) or not -len(node) <= step < len(node):
                    raise PathError(f"no index [{step}] (path {path!r})")
                nxt.append(node[step])
            elif not isinstance(node, list):
                raise PathError(f"selector on a non-list (path {path!r})")
            elif step[0] == "*":
                nxt.extend(node)
            else:
                nxt.extend(item for item in node if isinstance(item, dict)
                           and all(k in item and _compare(item[k], op, v) for k, op, v in step[1]))
        nodes = nxt
        if not nodes:
            raise PathError(f"selector matched nothing (path {path!r})")
    return nodes


@functools.lru_cache(maxsize=64)
def _load(path: str, mtime_ns: int, size: int):
    """A result file's JSON, parsed once per version of the file (mtime and size are the cache key)."""
    return json.loads(Path(path).read_text())


_AGG = {
    "max": max, "min": min, "count": len,
    "maxabs": lambda xs: max(abs(x) for x in xs), "minabs": lambda xs: min(abs(x) for x in xs),
    "all": all, "any": any,
}


@dataclass(frozen=True)
class Ours:
    """One number of ours: ``file`` (relative to the results folder), a key ``path`` in it,
    optionally a reduction ``agg`` over what the path selects and a ``scale`` (e.g. 1e3 for ms)."""

    file: str
    path: str
    agg: str | None = None
    scale: float = 1.0

    def value(self, results: Path):
        f = Path(results) / self.file
        if not f.is_file():
            raise PathError(f"{self.file}: no such result file under {results}")
        try:
            st = f.stat()
            vals = resolve(_load(str(f.resolve()), st.st_mtime_ns, st.st_size), self.path)
        except PathError as e:
            raise PathError(f"{self.file}: {e}") from None
        if self.agg is None:
            if len(vals) != 1:
                raise PathError(f"{self.file}: {self.path!r} selects {len(vals)} values; give agg")
            v = vals[0]
        else:
            if self.agg not in _AGG:
                raise PathError(f"unknown agg {self.agg!r}")
            bad = [x for x in vals if x is None or isinstance(x, (str, dict, list))]
            if bad and self.agg != "count":
                raise PathError(f"{self.file}: {self.path!r} selects non-numbers {bad[:3]!r}")
            v = _AGG[self.agg](vals)
        if isinstance(v, bool):
            return v
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise PathError(f"{self.file}: {self.path!r} is {v!r}, not a finite number")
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
    """How a results subfolder is made: the command, and whether the committed JSON is from a run
    with that command into the results folder or copied from an earlier run (``copied_from``)."""

    folder: str
    command: str
    copied_from: str = ""
    note: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def module(self) -> str:
        """The Python module (``-m X``) or the script path the command runs."""
        parts = self.command.split()
        return parts[parts.index("-m") + 1] if "-m" in parts else parts[0]


def _py(module: str, folder: str, *args: str) -> str:
    return " ".join(["python -m", module, "--out", f"docs/experiments/results/{folder}", *args])


PRODUCERS = {p.folder: p for p in (
    Producer("pfeffer1989/eq22", "python -m experiments.report --capture eq22",
             note="torque_servo.design.reproduce_eq22 (what `python -m torque_servo.design` prints first)"),
    Producer("pfeffer1989/rig", _py("experiments.pfeffer1989.rig_report", "pfeffer1989/rig"),
             note="220 s at load 7 on 2 cores; identical to docs/experiments/torque_servo/metrics.json"),
    Producer("pfeffer1989/eq23_alternatives", _py("experiments.pfeffer1989.eq23_alternatives",
                                                   "pfeffer1989/eq23_alternatives"), note="92 s at load 7"),
    Producer("pfeffer1989/full_arm", _py("experiments.pfeffer1989.full_arm", "pfeffer1989/full_arm"),
             copied_from="docs/experiments/torque_servo/full_arm/metrics.json", note="about 60 s on 2 cores"),
    Producer("pfeffer1989/fig9_graph", _py("experiments.pfeffer1989.fig9_graph", "pfeffer1989/fig9_graph",
                                           "--bag", "out/pfeffer1989/fig9_graph/bag"),
             copied_from="docs/experiments/torque_servo/graph/metrics.json", note="node processes over DDS"),
    Producer("pfeffer1989/fig9_arm_graph", _py("experiments.pfeffer1989.fig9_arm_graph",
                                               "pfeffer1989/fig9_arm_graph"),
             copied_from="docs/experiments/torque_servo/full_arm/graph/metrics.json",
             note="node processes over DDS"),
    Producer("khatib1987/decoupling", _py("experiments.khatib1987.decoupling", "khatib1987/decoupling")),
    Producer("khatib1987/fig4", _py("experiments.khatib1987.fig4", "khatib1987/fig4")),
    Producer("khatib1987/fig5", _py("experiments.khatib1987.fig5", "khatib1987/fig5")),
    Producer("khatib1987/force_square_wave", _py("experiments.khatib1987.force_square_wave",
                                                 "khatib1987/force_square_wave"),
             copied_from="out/khatib1987/force_square_wave/force_square_wave.json",
             note="node processes over DDS"),
    Producer("khatib1987/impact", _py("experiments.khatib1987.impact", "khatib1987/impact")),
    Producer("khatib1987/inner_loop", _py("experiments.khatib1987.inner_loop", "khatib1987/inner_loop")),
    Producer("khatib1987/rates", _py("experiments.khatib1987.rates", "khatib1987/rates")),
    Producer("volpe_khosla1993/comparison", _py("experiments.volpe_khosla1993.comparison",
                                                "volpe_khosla1993/comparison"),
             copied_from="out/volpe_khosla1993/comparison/results.json",
             note="seed 0, all strategies; 10 min at load 7; its results.md equals "
                  "docs/experiments/volpe_khosla1993/results.md"),
    Producer("volpe_khosla1993/graph_comparison", _py("experiments.volpe_khosla1993.graph_comparison",
                                                      "volpe_khosla1993/graph_comparison"),
             copied_from="out/volpe_khosla1993/graph_comparison/results.json",
             note="node processes over DDS, lockstep; about 3 min"),
    Producer("volpe_khosla1993/velocity_study", _py("experiments.volpe_khosla1993.velocity_study",
                                                    "volpe_khosla1993/velocity_study")),
    Producer("volpe_khosla1993/routine_timing",
             "python -m experiments.report --capture routine_timing",
             note="bench/routine_timing.py build_rows(reps=500, batches=3); machine load recorded in the JSON"),
    Producer("lawrence1988/fig2_2", _py("experiments.lawrence1988.fig2_2", "lawrence1988/fig2_2")),
    Producer("lawrence1988/impedance_limits", _py("experiments.lawrence1988.impedance_limits",
                                                  "lawrence1988/impedance_limits")),
    Producer("lawrence1988/design_gear", _py("experiments.lawrence1988.design_gear", "lawrence1988/design_gear")),
    Producer("lawrence1988/verify_joint", _py("experiments.lawrence1988.verify_joint", "lawrence1988/verify_joint"),
             copied_from="out/lawrence1988/verify_joint/verify_joint.json", note="about 60 s"),
    Producer("lawrence1988/verify_cartesian", _py("experiments.lawrence1988.verify_cartesian",
                                                  "lawrence1988/verify_cartesian"),
             copied_from="out/lawrence1988/verify_cartesian/verify_cartesian.json", note="about 30 s"),
)}


def producer_of(claim: Claim) -> Producer:
    """The producer of a claim's first value (the command shown in its row)."""
    return PRODUCERS[str(Path(claim.ours[0].file).parent)]


# ---------------------------------------------------------------------------------------------
# The claims.  Paper figures are as printed; every number of ours comes from ``ours``.
# ---------------------------------------------------------------------------------------------
RIG = "pfeffer1989/rig/metrics.json"
EQ22 = "pfeffer1989/eq22/eq22.json"
ALT = "pfeffer1989/eq23_alternatives/results.json"
ARM = "pfeffer1989/full_arm/metrics.json"
G9 = "pfeffer1989/fig9_graph/metrics.json"
GA9 = "pfeffer1989/fig9_arm_graph/metrics.json"
F9 = "fig9.rows[link=free,case={}]"
TS = "docs/experiments/torque_servo/"
KH = "khatib1987/{0}/{0}.json"
VK = "volpe_khosla1993/comparison/results.json"
VKP = "docs/experiments/volpe_khosla1993/"
VKG = "volpe_khosla1993/graph_comparison/results.json"
LW = "lawrence1988/{0}/{0}.json"
LWP = "docs/experiments/lawrence1988/"
TIMING = "volpe_khosla1993/routine_timing/routine_timing.json"


def _t(case: str, key: str) -> Ours:
    """A tracking metric of one strategy of the Volpe & Khosla comparison."""
    return Ours(VK, f'tracking["{case}"].{key}')


def _timing(routine: str) -> Ours:
    return Ours(TIMING, f'rows[routine="{routine}"].ours_us')


CLAIMS: tuple[Claim, ...] = (
    # --- Pfeffer, Khatib & Hake 1989 ---------------------------------------------------------
    Claim("pfeffer1989", "eq (22): ZOH of eqs (20)/(21) at T = 2 ms from Table II",
          "b1 0.043295, b0 0.041819, a1 −1.6546, a2 0.90196 (free)",
          "b1 {0:.6f}, b0 {1:.6f}, a1 {2:.6f}, a2 {3:.6f}; max residual of 8 coefficients {4:.2%}",
          (Ours(EQ22, "rows[case=free,label=b1].ours"), Ours(EQ22, "rows[case=free,label=b0].ours"),
           Ours(EQ22, "rows[case=free,label=a1].ours"), Ours(EQ22, "rows[case=free,label=a2].ours"),
           Ours(EQ22, "rows[*].rel_residual", "max")),
          differs="The largest residual is the constrained-case numerator (b1, b0 of eq (21)); its "
                  "denominator agrees, so a static-gain factor differs from the paper's (not identified); "
                  "the free case agrees closely (design_report.txt)."),
    Claim("pfeffer1989", "Fig 9(a): open loop, no response below", "1.5 N m",
          "effective friction {0:.2f} N m (free link), {1:.2f} N m (locked)",
          (Ours(RIG, F9.format('"open loop"') + ".effective_friction_nm"),
           Ours(RIG, 'fig9.rows[link=locked,case="open loop"].effective_friction_nm')),
          plot=TS + "fig9_square_wave.png",
          differs="Our response criterion asks for a settled swing of 10 % of the commanded one, not for "
                  "any motion; the rig's stiction is set to the paper's 1.5 N m (torque_servo write-up)."),
    Claim("pfeffer1989", "Fig 9: effective-friction reduction, redesign (free link, 500 Hz)", "97 %",
          "{0:.1%} (effective friction {1:.3f} N m vs {2:.2f} N m open loop)",
          (Ours(RIG, F9.format('"redesign 500 Hz"') + ".friction_reduction"),
           Ours(RIG, F9.format('"redesign 500 Hz"') + ".effective_friction_nm"),
           Ours(RIG, F9.format('"open loop"') + ".effective_friction_nm")),
          plot=TS + "fig9_square_wave.png"),
    Claim("pfeffer1989", "Fig 9: effective-friction reduction, eq (23) as printed", "97 %",
          "{0:.1%}", (Ours(RIG, F9.format('"eq23 as printed"') + ".friction_reduction"),),
          plot=TS + "fig9_square_wave.png",
          differs="Eq (23) as printed has a dc loop gain too low for the rig (the chain of numbers in "
                  "the torque_servo write-up), so friction is only partly cancelled."),
    Claim("pfeffer1989", "Fig 9(c): 10-90 % rise, free link", "< 0.01 s",
          "redesign 500 Hz {0:.1f} ms, 1 kHz {1:.1f} ms; eq (23) as printed {2:.1f} ms",
          (Ours(RIG, F9.format('"redesign 500 Hz"') + ".rise_s", scale=1e3),
           Ours(RIG, F9.format('"redesign 1 kHz"') + ".rise_s", scale=1e3),
           Ours(RIG, F9.format('"eq23 as printed"') + ".rise_s", scale=1e3)),
          plot=TS + "fig9_square_wave.png"),
    Claim("pfeffer1989", "Fig 9(b): overshoot, free link", "30 %",
          "redesign 500 Hz {0:.0%}, 1 kHz {1:.0%}; eq (23) as printed {2:.0%}",
          (Ours(RIG, F9.format('"redesign 500 Hz"') + ".overshoot"),
           Ours(RIG, F9.format('"redesign 1 kHz"') + ".overshoot"),
           Ours(RIG, F9.format('"eq23 as printed"') + ".overshoot")),
          plot=TS + "fig9_square_wave.png",
          differs="Our redesign places the poles for less overshoot; eq (23) as printed rings more on "
                  "our rig, whose motor drag and delay the paper's eq (22) fit leaves out."),
    Claim("pfeffer1989", "Fig 9(b): steady-state error, free link", "7 %",
          "redesign 500 Hz {0:.2%}, 1 kHz {1:.2%}; eq (23) as printed {2:.1%}",
          (Ours(RIG, F9.format('"redesign 500 Hz"') + ".steady_state_error"),
           Ours(RIG, F9.format('"redesign 1 kHz"') + ".steady_state_error"),
           Ours(RIG, F9.format('"eq23 as printed"') + ".steady_state_error")),
          plot=TS + "fig9_square_wave.png",
          differs="The redesign has integral action; eq (23) as printed has a finite dc loop gain whose "
                  "linear error plus the Coulomb share is what we measure (eq23_alternatives dc chain)."),
    Claim("pfeffer1989", "eq (23) as printed: predicted vs measured error (free link, ±1 N m)", "7 %",
          "dc chain predicts {0:.1%} (linear {1:.1%} + Coulomb), measured {2:.1%}",
          (Ours(ALT, "dc_chain.rig_predicted_sse_at_1nm"), Ours(ALT, "dc_chain.rig_linear_sse"),
           Ours(ALT, 'alternatives[case="as printed (error path)"].steady_state_error')),
          plot=TS + "fig9_square_wave.png",
          differs="With k = 5 and the printed coefficients the loop gain on eq (19) plus motor drag "
                  "cannot give 7 %; see the next row for the one misprint that can."),
    Claim("pfeffer1989", "eq (23) alternatives: feedback path / feed-forward / k = 12", "7 %",
          "{0:.1%} / {1:.1%} / {2:.1%} (highest stable k {3:.1f})",
          (Ours(ALT, 'alternatives[case="feedback path"].steady_state_error'),
           Ours(ALT, 'alternatives[case="error path + feed-forward"].steady_state_error'),
           Ours(ALT, 'alternatives[case="k = 12"].steady_state_error'),
           Ours(ALT, "max_stable_gain")),
          plot=TS + "fig9_square_wave.png",
          differs="None of these readings raises the dc loop gain enough; k = 12 limit-cycles."),
    Claim("pfeffer1989", "eq (23) one-character misprints (a2 = −0.046)", "7 %, 30 %, < 0.01 s",
          "{0} of {1} edits keep both loops stable, {2} reaches < 10 % linear error; a2 = −0.046: "
          "error {3:.1%}, overshoot {4:.0%}, rise {5:.1f} ms, effective friction {6:.3f} N m "
          "(open loop {7:.2f} N m)",
          (Ours(ALT, "misprint_scan[stable=true]", "count"), Ours(ALT, "misprint_scan[*]", "count"),
           Ours(ALT, "misprint_scan[stable=true,linear_sse<0.1]", "count"),
           Ours(ALT, 'alternatives[case="a2 = -0.046 (error path)"].steady_state_error'),
           Ours(ALT, 'alternatives[case="a2 = -0.046 (error path)"].overshoot'),
           Ours(ALT, 'alternatives[case="a2 = -0.046 (error path)"].rise_s', scale=1e3),
           Ours(ALT, 'alternatives[case="a2 = -0.046 (error path)"].effective_friction_nm'),
           Ours(RIG, F9.format('"open loop"') + ".effective_friction_nm")),
          plot=TS + "fig9_square_wave.png",
          differs="A hypothesis: the flipped sign fits the response but not the paper's \"dc gains "
                  "k and k_c both 5.0\", so eq (23) as printed stays the `eq23_printed` preset."),
    Claim("pfeffer1989", "Fig 9 through the node graph (separate processes, lockstep)",
          "30 % overshoot, 7 % error",
          "redesign: overshoot {0:.0%}, error {1:.2%}, bag equals in-process probe: {2}; "
          "eq (23) as printed: error {3:.1%}",
          (Ours(G9, 'rows[compensator="redesign 500 Hz",source="graph (separate processes)"].overshoot'),
           Ours(G9, 'rows[compensator="redesign 500 Hz",source="graph (separate processes)"].steady_state_error'),
           Ours(G9, "run.bag_matches_probe_redesign"),
           Ours(G9, 'rows[compensator="eq (23) as printed",source="graph (separate processes)"]'
                    '.steady_state_error')),
          plot=TS + "graph/fig9_graph.png"),
    Claim("pfeffer1989", "Fig 9 on the full flexible PUMA, joint 3 through the graph", "7 % error, < 0.01 s",
          "rise {0:.1f} ms, overshoot {1:.0%}, error {2:.2%}",
          (Ours(GA9, 'rows[source="graph (separate processes)"].rise_s', scale=1e3),
           Ours(GA9, 'rows[source="graph (separate processes)"].overshoot'),
           Ours(GA9, 'rows[source="graph (separate processes)"].steady_state_error')),
          plot=TS + "full_arm/graph/fig9_arm_graph.png"),
    Claim("pfeffer1989", "Fig 10: tracking error, 1 Hz 0.1 rad, rig", "≈ 14 % with torque feedback",
          "redesign 500 Hz {0:.1%}; eq (23) as printed {1:.1%}; no torque feedback {2:.1%}",
          (Ours(RIG, 'fig10.rows[case="redesign 500 Hz"].peak_error'),
           Ours(RIG, 'fig10.rows[case="eq23 as printed"].peak_error'),
           Ours(RIG, 'fig10.rows[case="no torque feedback"].peak_error')),
          plot=TS + "fig10_tracking.png",
          differs="Ours tracks better than the paper's hardware with either compensator: the simulated rig "
                  "has only the modelled friction and sensor effects, no backlash or unmodelled drag."),
    Claim("pfeffer1989", "Fig 10: tracking error, full arm, joint 3", "≈ 14 % with torque feedback",
          "torque feedback 500 Hz {0:.1%}, 1 kHz {1:.1%}; no torque feedback {2:.1%}",
          (Ours(ARM, 'fig10[joint=3,case="torque feedback 500 Hz"].peak_error'),
           Ours(ARM, 'fig10[joint=3,case="torque feedback 1 kHz"].peak_error'),
           Ours(ARM, 'fig10[joint=3,case="no torque feedback"].peak_error')),
          plot=TS + "full_arm/fig10_joint3.png",
          differs="As on the rig: the simulated drive's friction is the modelled Stribeck law only."),
    # --- Khatib 1987 --------------------------------------------------------------------------
    Claim("khatib1987", "force square wave through the whole graph: rise", "< 0.02 s",
          "graph {0:.3f} s (max of 4 transitions); in process {1:.3f} s",
          (Ours(KH.format("force_square_wave"), "graph.rise_max_s"),
           Ours(KH.format("force_square_wave"), "in_process.rise_max_s")),
          plot="",
          differs="At 200 Hz the 10-90 % rise is counted in servo samples, so 0.020 s is four samples; "
                  "the graph's sensor path (416 Hz sets, wrench delay) adds one."),
    Claim("khatib1987", "force square wave through the whole graph: steady error", "< 12 %",
          "graph {0:.1%} of the step (max); in process {1:.1%}",
          (Ours(KH.format("force_square_wave"), "graph.steady_error_max"),
           Ours(KH.format("force_square_wave"), "in_process.steady_error_max"))),
    Claim("khatib1987", "bounce-free impact at 4 in/s (eq 48)", "no bounce up to 0.102 m/s",
          "0.1 m/s: {0} contact losses with eq (48), {1} without; 0.2 m/s: {2} with, {3} without",
          (Ours(KH.format("impact"), "rows[impact_time_s=0.05].contact_losses_after_first_touch"),
           Ours(KH.format("impact"), "rows[impact_time_s=0].contact_losses_after_first_touch"),
           Ours(KH.format("impact"), "speed_sweep[impact_time_s=0.05,approach_speed_m_s=0.2]"
                                     ".contact_losses_after_first_touch"),
           Ours(KH.format("impact"), "speed_sweep[impact_time_s=0,approach_speed_m_s=0.2]"
                                     ".contact_losses_after_first_touch"))),
    Claim("khatib1987", "two-level rates: 200 Hz servo, 100 Hz dynamics (COSMOS)", "200 / 100 Hz",
          "200/100 Hz: force RMS {0:.2f} N, tracking RMS {1:.1f} mm; 1000/100 Hz: {2:.2f} N, {3:.1f} mm",
          (Ours(KH.format("rates"), "rows[servo_rate_hz=200,coefficient_rate_hz=100].force_rms_error_n"),
           Ours(KH.format("rates"), "rows[servo_rate_hz=200,coefficient_rate_hz=100].tracking_rms_error_m",
                scale=1e3),
           Ours(KH.format("rates"), "rows[servo_rate_hz=1000,coefficient_rate_hz=100].force_rms_error_n"),
           Ours(KH.format("rates"), "rows[servo_rate_hz=1000,coefficient_rate_hz=100].tracking_rms_error_m",
                scale=1e3))),
    Claim("khatib1987", "torque inner loop needed (with Pfeffer 1989)", "(qualitative)",
          "force RMS {0:.2f} N with the torque loop, {1:.2f} N without",
          (Ours(KH.format("inner_loop"), "rows[inner_loop=true].force_rms_error_n"),
           Ours(KH.format("inner_loop"), "rows[inner_loop=false].force_rms_error_n"))),
    Claim("khatib1987", "Fig 4: redundant 3-link arm, joints stop only with Γ_s", "(qualitative)",
          "|q̇(end)| {0:.3f} rad/s with k_vq = 0, {1:.1e} rad/s with k_vq = 10",
          (Ours(KH.format("fig4"), "rows[k_vq=0].final_joint_speed"),
           Ours(KH.format("fig4"), "rows[k_vq=10].final_joint_speed"))),
    Claim("khatib1987", "Fig 5: into and out of the singularity, two postures", "(qualitative)",
          "reaches x = {0:.3f} m; leaves with q2 = {1:+.3f} / {2:+.3f} rad by posture sign",
          (Ours(KH.format("fig5"), "rows[posture=1].x_at_singularity_m"),
           Ours(KH.format("fig5"), "rows[posture=1].final_q2_rad"),
           Ours(KH.format("fig5"), "rows[posture=-1].final_q2_rad"))),
    Claim("khatib1987", "dynamic decoupling: 2 cm steps x/y/z at 5 configurations", "\"nearly perfect\"",
          "rigid 1 kHz: rise spread {0:.1%}; rigid 200/100 Hz: {1:.1%}; flexible + torque servo: {2:.0%}",
          (Ours(KH.format("decoupling"), "summary.rigid_1000.spread"),
           Ours(KH.format("decoupling"), "summary.rigid_200.spread"),
           Ours(KH.format("decoupling"), "summary.flexible_200.spread")),
          differs="The flexible arm behind the torque servo is not decoupled as well as the rigid model: "
                  "the decoupling uses the rigid Λ and the shaft modes are outside it."),
    # --- Volpe & Khosla 1993 -------------------------------------------------------------------
    Claim("volpe_khosla1993", "integral control is the best tracker (Fig 13)", "zero steady error",
          "I: steady error {0:+.3f} N at 10 N, {1:+.3f} N at 20 N; P (K_fp 0.5): {2:.2f} N, {3:.2f} N",
          (_t("I K_fi=22.5", "ss_error_10N"), _t("I K_fi=22.5", "ss_error_20N"),
           _t("P K_fp=0.5", "ss_error_10N"), _t("P K_fp=0.5", "ss_error_20N")),
          plot=VKP + "fig13_integral.png",
          differs="We run K_v = 500 N s/m, not 10: integral control on our arm is unstable below "
                  "K_v ≈ Λ_zz K_fi (Routh); the K_v = 10 row below shows it."),
    Claim("volpe_khosla1993", "integral with the paper's K_v = 10", "stable",
          "contact losses {0}, overshoot {1:.0f} %, stable: {2}",
          (_t('I K_fi=22.5 (K_v=10)', "contact_losses"), _t('I K_fi=22.5 (K_v=10)', "overshoot_pct"),
           _t('I K_fi=22.5 (K_v=10)', "stable")),
          plot=VKP + "fig13_integral.png",
          differs="The CMU DD Arm II's direct drives damp by themselves; our torque-servoed PUMA does not."),
    Claim("volpe_khosla1993", "P: steady error no stable gain removes; oscillates more with gain (Fig 14)",
          "(qualitative)",
          "K_fp 0.5 → 2: error {0:.2f} → {1:.2f} N, ripple {2:.2f} → {3:.2f} N",
          (_t("P K_fp=0.5", "ss_error_10N"), _t("P K_fp=2", "ss_error_10N"),
           _t("P K_fp=0.5", "ripple_10N"), _t("P K_fp=2", "ripple_10N")),
          plot=VKP + "fig14_proportional.png"),
    Claim("volpe_khosla1993", "P equals impedance control (eq 22)", "identical",
          "steady error {0:.3f} vs {1:.3f} N at 10 N; ramp RMS {2:.3f} vs {3:.3f} N",
          (_t("P K_fp=0.5", "ss_error_10N"), _t('impedance s.s.', "ss_error_10N"),
           _t("P K_fp=0.5", "rms_ramp"), _t('impedance s.s.', "rms_ramp")),
          plot=VKP + "step_gains.png"),
    Claim("volpe_khosla1993", "PD driven unstable through the filter lag (Figs 9-12)", "unstable",
          "K_fd = 1: {0} contact losses, stable: {1}, oscillation {2:.0f} Hz where a/(s+a) lags {3:.0f}°; "
          "K_fd = 0.3 at K_v = 10: {4} losses",
          (_t('PD filt K_fd=1', "contact_losses"), _t('PD filt K_fd=1', "stable"),
           _t('PD filt K_fd=1', "freq_hz"), _t('PD filt K_fd=1', "filter_lag_deg"),
           _t('PD filt K_fd=0.3 (K_v=10)', "contact_losses")),
          plot=VKP + "fig09_12_filter_lag.png",
          differs="The paper's K_fd = 0.01 stays stable here (our larger K_v); instability needs an "
                  "appreciable K_fd, at the quarter-cycle filter lag the figure shows."),
    Claim("volpe_khosla1993", "impact control: stable, bounceless contact (Fig 15)", "no bounce",
          "bounces at 0.5 m/s: impact control {0}, integral {1}, P {2}",
          (Ours(VK, 'impact["impact -> I"].bounces'), Ours(VK, 'impact["I K_fi=22.5"].bounces'),
           Ours(VK, 'impact["P K_fp=0.5"].bounces')),
          plot=VKP + "fig15_impact.png"),
    Claim("volpe_khosla1993", "through the graph: integral the best tracker, P a steady error (Figs 13, 14)",
          "zero steady error",
          "strategy chosen by TaskSpec in opspace_controller: I {0:+.2f} / {1:+.2f} N at 10 / 20 N; P (K_fp 0.5) "
          "{2:+.2f} / {3:+.2f} N; impedance (eq 22) {4:+.2f} / {5:+.2f} N",
          (Ours(VKG, 'tracking["I K_fi=22.5"].ss_error_10N'), Ours(VKG, 'tracking["I K_fi=22.5"].ss_error_20N'),
           Ours(VKG, 'tracking["P K_fp=0.5"].ss_error_10N'), Ours(VKG, 'tracking["P K_fp=0.5"].ss_error_20N'),
           Ours(VKG, 'tracking["impedance s.s."].ss_error_10N'),
           Ours(VKG, 'tracking["impedance s.s."].ss_error_20N')),
          plot=VKP + "graph_tracking.png",
          differs="Smaller P error than in-process: the servo decouples with Λ and compensates b~ and g from "
                  "the coefficients node, leaving less disturbance for d/(1 + K_fp)."),
    Claim("volpe_khosla1993", "through the graph: PD with appreciable K_fd unstable; impact control bounceless",
          "unstable / no bounce",
          "PD K_fd = 0.3: {0} contact losses, stable: {1}; impact at 0.5 m/s, bounces: impact control {2}, "
          "I {3}, P {4}, Khatib PI + eq (48) {5}",
          (Ours(VKG, 'tracking["PD filt K_fd=0.3"].contact_losses'), Ours(VKG, 'tracking["PD filt K_fd=0.3"].stable'),
           Ours(VKG, 'impact["impact -> I"].bounces'), Ours(VKG, 'impact["I K_fi=22.5"].bounces'),
           Ours(VKG, 'impact["P K_fp=0.5"].bounces'), Ours(VKG, 'impact["hybrid PI (Khatib)"].bounces')),
          plot=VKP + "graph_impact.png",
          differs="In the graph P does not bounce (the servo's Λ-decoupled damping k_v,f = 80 1/s is about "
                  "1100 N s/m), and impact control loses contact once, at the end of its blend, when the "
                  "integral law pulls the ~30 N left of the 109 N impact peak down to 10 N (graph_impact.png)."),
    Claim("volpe_khosla1993", "hybrid switching: 2 N on / 1 N off at 150 Hz, bidirectional", "2 N / 1 N",
          "thresholds as the paper's (comparison.py); contact losses (force to 0, below the 1 N "
          "switch-off) in the tracking run: impact control {0}, I {1}, PD K_fd = 1 {2}",
          (_t("impact -> I", "contact_losses"), _t("I K_fi=22.5", "contact_losses"),
           _t("PD filt K_fd=1", "contact_losses")),
          plot=VKP + "fig15_impact.png",
          differs="The thresholds are set, not measured; results.json counts contact losses, not the "
                  "switch events themselves."),
    Claim("volpe_khosla1993", "eq (27) velocity: ≈ 45° lag at 12 Hz for a 0.01 s delay (Fig 7)", "≈ 45°",
          "lag at 12 Hz for n = 1 / 3 / 5 / 10: {0:.1f} / {1:.1f} / {2:.1f} / {3:.1f}°; "
          "contact-mode ζ {4:.4f} (ideal {5:.4f}) at n = 10",
          (Ours("volpe_khosla1993/velocity_study/velocity_study.json", "rows[n=1].lag_deg"),
           Ours("volpe_khosla1993/velocity_study/velocity_study.json", "rows[n=3].lag_deg"),
           Ours("volpe_khosla1993/velocity_study/velocity_study.json", "rows[n=5].lag_deg"),
           Ours("volpe_khosla1993/velocity_study/velocity_study.json", "rows[n=10].lag_deg"),
           Ours("volpe_khosla1993/velocity_study/velocity_study.json", "rows[n=10].zeta"),
           Ours("volpe_khosla1993/velocity_study/velocity_study.json", "zeta_ideal")),
          plot=VKP + "fig7_velocity_lag.png",
          differs="Eq (27) is a pure delay of nT/2, 43° for the paper's 0.01 s: the same within reading."),
    Claim("volpe_khosla1993", "Fig 3 routine timing: invdynamics / fkj() / sgtoft() [µs]", "714 / 43 / 60",
          "{0:.1f} / {1:.1f} / {2:.1f}",
          (_timing("invdynamics"), _timing("fkj()"), _timing("sgtoft()")),
          differs="Compiled Pinocchio on a modern core against a 1993 MC3200 board; sgtoft() is Python. "
                  "Measured on a shared, loaded machine: indicative only."),
    Claim("volpe_khosla1993", "Fig 3 routine timing: xfg() / xfct() / imp() / impct() [µs]",
          "578 / 1261 / 550 / 1200",
          "{0:.0f} / {1:.0f} / {2:.0f} / {3:.0f}; whole 300 Hz servo period {4:.0f}",
          (_timing("xfg()"), _timing("xfct()"), _timing("imp()"), _timing("impct()"),
           _timing("servo period")),
          differs="As above; in our stack the interpreter, not the dynamics, dominates."),
    Claim("volpe_khosla1993", "Fig 3 routine timing: sincos() / gravcomp() / fkjij() / pid() / xg() [µs]",
          "72 / 130 / 151 / 35 / 382",
          "{0:.1f} / {1:.1f} / {2:.1f} / {3:.1f} / {4:.1f}",
          (_timing("sincos()"), _timing("gravcomp()"), _timing("fkjij()"), _timing("pid()"), _timing("xg()")),
          differs="As above."),
    # --- Lawrence 1988 ------------------------------------------------------------------------
    Claim("lawrence1988", "l(λ) at 2× the linear limit (Fig 2-2)", "0.61",
          "{0:.4f}", (Ours(LW.format("fig2_2"), "check.l(2 tau_o)"),), plot=LWP + "fig2_2.png"),
    Claim("lawrence1988", "l(λ) at 5× the linear limit (Fig 2-2)", "0.25",
          "{0:.4f}", (Ours(LW.format("fig2_2"), "check.l(5 tau_o)"),), plot=LWP + "fig2_2.png"),
    Claim("lawrence1988", "achievable impedance (3-5) in simulation, rigid joint 3", "(analysis only)",
          "|Z| within {0:.1%} of (3-5) at the measured amplitude in all {1} runs",
          (Ours(LW.format("verify_joint"), "rows[case=rigid].err_at_a", "maxabs"),
           Ours(LW.format("verify_joint"), "rows[case=rigid]", "count")),
          plot=LWP + "verify_joint.png",
          differs="The paper has no simulation; the describing function fails where the figure's "
                  "low-frequency and flexible-shaft panels show (weak filtering, shaft mode)."),
    Claim("lawrence1988", "achievable impedance in simulation, Cartesian x, linear and mid amplitude",
          "(analysis only)",
          "max |error| {0:.1%} (d = 150 N), {1:.1%} (d = 600 N); {2:.0%} at d = 1200 N, 1 Hz",
          (Ours(LW.format("verify_cartesian"), "rows[d=150].err", "maxabs"),
           Ours(LW.format("verify_cartesian"), "rows[d=600].err", "maxabs"),
           Ours(LW.format("verify_cartesian"), "rows[d=1200,f_hz=1].err")),
          plot=LWP + "verify_cartesian.png",
          differs="At d = 1200 N the joints move over a radian and the linearisation (4-8) no longer holds."),
    Claim("lawrence1988", "keep-it-linear bound (3-4), joint 3, Z_c k 2000 b 40", "(analysis only)",
          "d_max {0:.1f} N m at the lowest frequency, minimum {1:.1f} N m",
          (Ours(LW.format("impedance_limits"), "d_max[0]"), Ours(LW.format("impedance_limits"), "d_max[*]", "min")),
          plot=LWP + "envelope.png"),
)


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
            key = o.path + (f" → {o.agg}" if o.agg else "") + (f" × {o.scale:g}" if o.scale != 1 else "")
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


# ---------------------------------------------------------------------------------------------
# Capture: JSON for the producers that only print
# ---------------------------------------------------------------------------------------------
def capture_eq22(results: Path) -> Path:
    """Pfeffer et al. 1989 eq (22) reproduction (torque_servo.design.reproduce_eq22) as JSON."""
    from torque_servo.design import reproduce_eq22
    rows = [{"case": r.case, "label": r.label, "paper": r.paper, "ours": r.ours, "rel_residual": r.rel_residual}
            for r in reproduce_eq22()]
    f = Path(results) / "pfeffer1989" / "eq22" / "eq22.json"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps({"source": "torque_servo.design.reproduce_eq22()", "rows": rows}, indent=1))
    return f


def capture_routine_timing(results: Path, reps: int = 500, batches: int = 3) -> Path:
    """Volpe & Khosla 1993 Fig 3 beside ours (bench/routine_timing.py build_rows) as JSON."""
    spec = importlib.util.spec_from_file_location("routine_timing", REPO / "bench" / "routine_timing.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = [{"routine": name.strip(), "paper_us": mod.PAPER_US.get(name), "ours_us": us, "what": what}
            for name, us, what in mod.build_rows(reps, batches)]
    f = Path(results) / "volpe_khosla1993" / "routine_timing" / "routine_timing.json"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps({"source": "bench/routine_timing.py build_rows", "reps": reps, "batches": batches,
                             "load_average_1min": os.getloadavg()[0], "cpu_count": os.cpu_count(),
                             "rows": rows}, indent=1))
    return f


CAPTURES = {"eq22": capture_eq22, "routine_timing": capture_routine_timing}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=DEFAULT_RESULTS,
                    help="folder of result JSONs (default: docs/experiments/results)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="Markdown file (default: docs/reproduction.md)")
    ap.add_argument("--check", action="store_true", help="exit 1 if --out differs from the render")
    ap.add_argument("--capture", choices=sorted(CAPTURES), help="write the JSON of a printing-only producer")
    args = ap.parse_args(argv)
    if args.capture:
        progress.done([CAPTURES[args.capture](args.results)])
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

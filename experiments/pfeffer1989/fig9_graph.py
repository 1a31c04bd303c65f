"""Fig 9 square-wave torque test (Pfeffer, Khatib & Hake 1989 Sec. IV) through the node graph.

Separate processes per case, all in lockstep on one DDS domain, each case in its own namespace
(``/eq23_printed``: eq (23) as printed, ``/redesign``: our 500 Hz redesign):

    sim_plant (robot rig_free) --joint_states, joint_torque_sensors/raw--> torque_servo --actuator_command--> sim_plant
    sim_plant --joint_states--> square_wave_commander --joint_torque_command--> torque_servo
    fgraph bag record: every topic above (+ /clock of each plant) -> <out>/bag
                       (make bags: bags/torque_servo_square_wave/)

Synchronisation (why the run is deterministic): the commander is a node that answers each
/joint_states sample t_k with the JointTorqueCommand for t_k (the square wave evaluated at the
sample's stamp, stamped t_k), like an outer-loop controller answering the same sample; the servo
in lockstep answers sample t_k only once it holds the torque sensor sample, the joint state and a
command stamped t_k (``lockstep_command_wait``); the plant steps only on the ActuatorCommand
stamped t_k.  Every value therefore depends on plant time only, never on process timing.

Timing difference to the in-process run of ``experiments.pfeffer1989.rig``: sim_plant applies U from
t_k on (it has no sub-period actuation delay), while the in-process harness holds the previous U
for the fractional 0.4 ms computation delay.  The table therefore lists the in-process run both
ways; with the graph's timing it must match the graph sample for sample (shown as a residual).

    .venv/bin/python -m experiments.pfeffer1989.fig9_graph [--out DIR] [--bag DIR]     # make demo-fig9
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from force_graph import progress, qos
from force_graph.clock import stamp_to_ns
from force_graph.bag.reader import to_arrays
from force_graph.launch import Graph, fgraph_argv
from force_graph.node import Node
from torque_servo.actuator_model import ActuatorParams
from force_graph_bringup.commanders import AMPLITUDE, HALF_PERIOD, PERIOD, commander_argv
from experiments.common.metrics import step_metrics
from experiments.common.output import REPO, add_out_argument, out_dir
from experiments.pfeffer1989.rig import PAPER_FIG9, fig9_metrics
from torque_servo.presets import paper_config, redesigned_config

ROOT = REPO
GOLDEN_BAG = ROOT / "bags" / "torque_servo_square_wave"
"""The committed reference bag: written only by ``make bags`` (``--bag`` given explicitly)."""
CASES = {"eq23_printed": "eq23_printed", "redesign": "redesigned"}
"""Namespace -> torque_servo ``preset``."""
TOPICS = ("joint_states", "joint_torque_sensors/raw", "joint_torque_command", "actuator_command", "clock")








class Collector:
    """Probe-side record of one case: sensor torque, command and amplifier voltage by stamp."""

    def __init__(self, probe: Node, ns: str, g_s: float):
        self.meas, self.cmd, self.u = {}, {}, {}
        self.duplicates = 0

        def on(store, f):
            def cb(m):
                k = stamp_to_ns(m.header.stamp)
                if k in store:                  # a second answer for one sample: never overwrite silently
                    self.duplicates += 1
                    return
                store[k] = f(m)
            return cb
        probe.create_subscription("force_graph_msgs/msg/TorqueSensorVoltages", f"{ns}/joint_torque_sensors/raw",
                                  on(self.meas, lambda m: m.voltage[0] / g_s))
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", f"{ns}/joint_torque_command",
                                  on(self.cmd, lambda m: m.torque[0]))
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", f"{ns}/actuator_command",
                                  on(self.u, lambda m: m.voltage[0]))
        # silent writers: the recorder finds the plant's topics before the plant exists (no lost first samples)
        self.placeholders = [probe.create_publisher(t, f"{ns}/{n}", q) for t, n, q in (
            ("sensor_msgs/msg/JointState", "joint_states", qos.DEFAULT),
            ("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw", qos.DEFAULT),
            ("rosgraph_msgs/msg/Clock", "clock", qos.CLOCK))]

    def done(self, n: int) -> bool:
        return all(k * PERIOD_NS in self.meas for k in range(n + 1)) and all(
            k * PERIOD_NS in self.u and k * PERIOD_NS in self.cmd for k in range(n))

    def arrays(self, n: int) -> dict:
        """Like experiments.Trace: tau_meas[k] is the sample at t_{k+1}, after U[k] acted for one period."""
        ks = range(n)
        return {"t": np.arange(n) * PERIOD, "tau_cmd": np.array([self.cmd[k * PERIOD_NS] for k in ks]),
                "u": np.array([self.u[k * PERIOD_NS] for k in ks]),
                "tau_meas": np.array([self.meas[(k + 1) * PERIOD_NS] for k in ks])}


PERIOD_NS = int(round(PERIOD * 1e9))


def run_graph(n_half: int = 6, cases: dict | None = None, domain_id: int | None = None,
              bag: Path | None = None, timeout: float = 90.0, log=None, servo_params: dict | None = None) -> dict:
    """Run the square wave through the graph for every case (namespace -> preset) at once.

    Returns {namespace: {"t", "tau_cmd", "u", "tau_meas"} arrays, n_half * HALF_PERIOD / PERIOD samples}
    plus "_info" (wall time, bag summary lines)."""
    cases = cases or CASES
    domain = domain_id if domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "88"))
    n = n_half * int(round(HALF_PERIOD / PERIOD))
    g_s = ActuatorParams().g_s
    t0 = time.monotonic()
    with Graph(domain, log=log or (lambda name, line: None)) as g, \
            Node("fig9_probe", domain_id=domain, install_signal_handlers=False) as probe:
        col = {ns: Collector(probe, f"/{ns}", g_s) for ns in cases}
        probe.spin_once(0.0)                                # announce the probe's endpoints
        rec = None
        if bag is not None:
            if bag.exists():
                shutil.rmtree(bag)
            bag.parent.mkdir(parents=True, exist_ok=True)
            topics = [f"/{ns}/{t}" for ns in cases for t in TOPICS]
            rec = g.start_command(fgraph_argv("bag", "record", "-o", str(bag), "--flush-interval", "0.2", *topics),
                                  "recorder")
        for ns, preset in cases.items():
            g.start("torque_servo", namespace=f"/{ns}", label=f"{ns}/torque_servo", params={
                "mode": "lockstep", "preset": preset, "rate": 1.0 / PERIOD, "lockstep_command_wait": 5.0,
                "diagnostics_period": 0.5, **(servo_params or {})})
            g.start_command(commander_argv(f"/{ns}", {"control_period": PERIOD}), f"{ns}/commander")
        for ns in cases:  # servo + commander + probe (+ recorder) up and matched before any plant steps
            subs = 3 if rec else 2
            g.wait_for_topic(f"/{ns}/joint_torque_command", publishers=1, subscribers=subs, timeout=30)
            g.wait_for_topic(f"/{ns}/actuator_command", publishers=1, subscribers=subs - 1, timeout=30)
            if rec:
                g.wait(lambda: all(any(f"'/{ns}/{t}'" in line for line in rec.lines) for t in TOPICS), 30,
                       "the recorder's subscriptions")
        plants = [g.start("sim_plant", namespace=f"/{ns}", label=f"{ns}/sim_plant", remaps={"/clock": f"/{ns}/clock"},
                          params={"mode": "lockstep", "robot": "rig_free", "control_period": PERIOD, "seed": 0,
                                  "lockstep_timeout": 10.0, "diagnostics_period": 0.5}) for ns in cases]
        t_start = time.monotonic()
        deadline = time.monotonic() + timeout
        with progress.Bar(n * PERIOD, "fig9 graph, plant time", "s", precision=2) as bar:
            while not all(c.done(n) for c in col.values()):
                g.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"graph run incomplete after {timeout} s: "
                                       + ", ".join(f"{ns}: {len(c.meas)} samples" for ns, c in col.items()))
                probe.spin_once(0.05)
                bar.set(min(len(c.u) for c in col.values()) * PERIOD)
        t_loop = time.monotonic() - t_start
        dup = {ns: c.duplicates for ns, c in col.items() if c.duplicates}
        if dup:
            raise RuntimeError(f"duplicate answers for one sample (non-deterministic graph): {dup}")
        for p in plants:
            p.signal(signal.SIGINT)                         # all at once: the bag ends near t_n
        for p in plants:
            g.stop(p)
        info = {"wall_s": time.monotonic() - t0, "loop_wall_s": t_loop, "samples": n}
        if rec:
            g.stop(rec, timeout=15.0)
            skip = ("recording: ", "outputs in:")  # its progress and outputs lines: not part of the summary
            info["recorder"] = [line for line in rec.lines
                                if "subscribed" not in line and not line.startswith(skip)][-6:]
    out = {ns: c.arrays(n) for ns, c in col.items()}
    out["_info"] = info
    return out


def bag_arrays(bag: Path, ns: str, n: int) -> dict:
    """The same arrays as ``run_graph`` returns, read back from the bag (the run's record)."""
    def by_stamp(topic: str, field: str) -> dict:
        a = to_arrays(bag, f"/{ns}/{topic}")
        stamps = a["header.stamp.sec"].astype(np.int64) * 1_000_000_000 + a["header.stamp.nanosec"]
        return dict(zip(stamps.tolist(), np.asarray(a[field].tolist())[:, 0]))
    meas = by_stamp("joint_torque_sensors/raw", "voltage")
    cmd, u = by_stamp("joint_torque_command", "torque"), by_stamp("actuator_command", "voltage")
    g_s = ActuatorParams().g_s
    return {"tau_cmd": np.array([cmd[k * PERIOD_NS] for k in range(n)]),
            "u": np.array([u[k * PERIOD_NS] for k in range(n)]),
            "tau_meas": np.array([meas[(k + 1) * PERIOD_NS] / g_s for k in range(n)])}


def _configs() -> dict:
    return {"eq23_printed": paper_config(), "redesign": redesigned_config()}


def compare(graph: dict, n_half: int) -> dict:
    """Fig 9 metrics (experiments.step_metrics) of the graph run next to the in-process runs."""
    rows, traces = [], {}
    for ns, cfg in _configs().items():
        g = graph[ns]
        m_doc, _ = fig9_metrics(cfg, "free", AMPLITUDE, HALF_PERIOD, n_half)
        m_ip, tr = fig9_metrics(cfg, "free", AMPLITUDE, HALF_PERIOD, n_half, actuation_offset_s=0.0)
        m_g = step_metrics(g["tau_meas"], AMPLITUDE, HALF_PERIOD, PERIOD)
        label = "eq (23) as printed" if ns == "eq23_printed" else "redesign 500 Hz"
        rows.append({"compensator": label, "source": "paper Sec. IV (its rig)", "rise_s": PAPER_FIG9["rise_s"],
                     "overshoot": PAPER_FIG9["overshoot"], "steady_state_error": PAPER_FIG9["steady_state_error"]})
        for src, m in (("in-process, 0.4 ms actuation delay", m_doc), ("in-process, graph timing", m_ip),
                       ("graph (separate processes)", m_g)):
            rows.append({"compensator": label, "source": src, **asdict(m)})
        res = {"max_abs_diff_tau_meas_nm": float(np.max(np.abs(g["tau_meas"] - tr.tau_meas))),
               "max_abs_diff_u_v": float(np.max(np.abs(g["u"] - tr.u))),
               "tau_cmd_equal": bool(np.array_equal(g["tau_cmd"], tr.tau_cmd))}
        rows[-1].update(res)
        traces[ns] = (g, tr)
    return {"rows": rows, "traces": traces}


def in_process_friction(path: Path = REPO / "docs" / "experiments" / "torque_servo" / "metrics.json") -> str:
    """Effective-friction reduction of the in-process study (bisection over many runs, not repeated here)."""
    if not path.exists():
        return "effective friction: run `python -m experiments.pfeffer1989.rig_report` for the in-process study"
    rows = json.loads(path.read_text())["fig9"]["rows"]
    got = {r["case"]: r.get("friction_reduction") for r in rows if r.get("link") == "free"}
    parts = [f"{c} {got[c]:.1%}" for c in ("eq23 as printed", "redesign 500 Hz") if got.get(c) is not None]
    return (f"effective friction reduction, free link (in-process, {path.relative_to(ROOT)}): " + ", ".join(parts)
            + f"; paper {PAPER_FIG9['friction_reduction']:.0%}")


def format_table(rows: list[dict]) -> str:
    keys = ["compensator", "source", "rise_s", "overshoot", "steady_state_error", "response_ratio",
            "max_abs_diff_tau_meas_nm", "max_abs_diff_u_v"]
    f = lambda v: "" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))
    w = [max(len(k), *(len(f(r.get(k))) for r in rows)) for k in keys]
    lines = ["  ".join(k.ljust(x) for k, x in zip(keys, w))]
    lines += ["  ".join(f(r.get(k)).ljust(x) for k, x in zip(keys, w)) for r in rows]
    return "\n".join(lines)


def plot(traces: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    for ns, (g, tr) in traces.items():
        ts = g["t"] + PERIOD                                # tau_meas[k] is the sample at t_{k+1}
        ax[0].plot(ts, g["tau_meas"], label=f"{ns}: graph")
        ax[0].plot(tr.t + PERIOD, tr.tau_meas, "--", lw=0.8, label=f"{ns}: in-process (graph timing)")
        sl = (ts >= 0.24) & (ts < 0.34)
        ax[1].plot(ts[sl], g["tau_meas"][sl], ".-", label=f"{ns}: graph")
        ax[2].step(g["t"], g["u"], where="post", label=f"{ns}: U (graph)")
    g0 = next(iter(traces.values()))[0]
    for a in ax[:2]:
        sl = slice(None) if a is ax[0] else (g0["t"] >= 0.24) & (g0["t"] < 0.34)
        a.step(g0["t"][sl], g0["tau_cmd"][sl], "k:", where="post", lw=0.8, label="command")
        a.set_ylabel("joint torque [N m]")
    ax[0].set_title(f"Fig 9 through the graph, free link, +-{AMPLITUDE:g} N m square wave, lockstep")
    ax[1].set_title(f"+-{AMPLITUDE:g} N m, expanded time scale")
    ax[2].set_title(f"amplifier command U for the +-{AMPLITUDE:g} N m square wave")
    ax[2].set_ylabel("amplifier command [V]")
    for a in ax:
        a.set_xlabel("t [s]")
        a.legend(fontsize=7, loc="upper right")
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(n_half: int, out: Path, bag: Path | None) -> dict:
    """Run the graph experiment, write the bag, plot and metrics.json to ``out``, print the table."""
    graph = run_graph(n_half, bag=bag)
    res = compare(graph, n_half)
    if bag is not None:                                     # the bag holds exactly what the probe saw
        for ns in CASES:
            b = bag_arrays(bag, ns, graph["_info"]["samples"])
            graph["_info"][f"bag_matches_probe_{ns}"] = all(
                np.array_equal(b[k], graph[ns][k]) for k in ("tau_cmd", "u", "tau_meas"))
    plot(res["traces"], out / "fig9_graph.png")
    friction = in_process_friction()
    report = {"definition": f"square wave +-{AMPLITUDE} N m, half period {HALF_PERIOD} s, {n_half} half periods, "
                            f"free link, T = {PERIOD} s; metrics by experiments.common.metrics.step_metrics",
              "paper": PAPER_FIG9, "rows": res["rows"], "run": graph["_info"], "in_process_friction": friction,
              "bag": (str(bag.relative_to(ROOT)) if bag.is_relative_to(ROOT) else str(bag)) if bag else None}
    (out / "metrics.json").write_text(json.dumps(report, indent=2, default=float))
    text = format_table(res["rows"]) + "\n" + friction
    (out / "results.txt").write_text(text + "\n")
    print(text)
    info = graph["_info"]
    print(f"\n{info['samples']} lockstep periods per case in {info['loop_wall_s']:.1f} s wall "
          f"({info['wall_s']:.1f} s with start-up); bag: {report['bag']}, identical to the live record: "
          f"{all(v for k, v in info.items() if k.startswith('bag_matches'))}")
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "fig9_graph")
    ap.add_argument("--bag", type=Path, default=None, help="bag folder (default: <out>/bag; make bags: "
                    f"{GOLDEN_BAG.relative_to(ROOT)})")
    ap.add_argument("--half-periods", type=int, default=6, help="square-wave half periods (default 6)")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    report = run(args.half_periods, out, args.bag or out / "bag")
    ok = all(v for k, v in report["run"].items() if k.startswith("bag_matches"))
    progress.done([out] + ([args.bag] if args.bag else []))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""Fig 9 on the full flexible PUMA 560 (Pfeffer, Khatib & Hake 1989 Sec. IV) through the node graph.

Three processes in lockstep on one DDS domain (plus the probe of this process, which only listens):

    sim_plant (robot puma560, flexible, q_home, shafts preloaded by gravity)
        --joint_states, joint_torque_sensors/raw--> torque_servo (robot puma560, redesigned, 500 Hz)
        --actuator_command--> sim_plant
    sim_plant --joint_states--> arm_square_wave_commander --joint_torque_command--> torque_servo

The commander answers each /joint_states sample t_k with the JointTorqueCommand stamped t_k:
g(q_k) on every joint, from the encoder angles q_k of that very sample (as ``full_arm.square_wave_run``,
which computes g from the encoder angles each period), plus the +-1 N m square wave on joint 3.
g is the plant model's own (Pinocchio, tool included), so the command is exactly the in-process one.
The synchronisation is ``experiments.pfeffer1989.fig9_graph``'s: the servo answers t_k once it holds the
torque sample, the joint state and the command of t_k; the plant steps only on the answer to t_k.

Timing: sim_plant applies U from t_k on, while ``full_arm.run_arm`` holds the previous U for the
0.4 ms computation delay. ``run_arm(..., actuation_offset_s=0.0)`` is the graph's timing and must
equal the graph run sample for sample; both timings are in the table.

    .venv/bin/python -m experiments.pfeffer1989.fig9_arm_graph [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from force_graph import progress, qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import Graph
from force_graph.node import Node, main_wrapper
from force_graph_bringup.commanders import SquareWaveCommander, commander_argv
from experiments.common.metrics import step_metrics
from experiments.common.output import REPO, add_out_argument, out_dir
from experiments.pfeffer1989.full_arm import (FIG9_AMPLITUDES_NM, ArmTrace, LawFactory, arm_configs,
                                             home_configuration, make_plant, square_wave_run)
from experiments.pfeffer1989.rig import PAPER_FIG9
from robot_models import PUMA560_JOINTS
from torque_servo.full_arm import sensor_gains

ROOT = REPO
JOINT = 2
"""Index of the square-wave joint (joint 3, the paper's)."""
AMPLITUDE = FIG9_AMPLITUDES_NM[JOINT]
"""Square-wave amplitude A [N.m] (the rig's 1 N m)."""
PERIOD, HALF_PERIOD = 0.002, 0.25
"""Control period T [s] (500 Hz) and square-wave half period [s] (as full_arm)."""
PERIOD_NS = int(round(PERIOD * 1e9))
THRESHOLDS = {"rise_s": 0.01, "overshoot": 0.30, "steady_state_error": 0.02}
"""Fig 9 targets of the rig (issue 6): rise [s], overshoot [-], steady-state error [-]."""


class GravitySquareWaveCommander(SquareWaveCommander):
    """Fig 9 on the arm: gamma_d(t_k) = g(q_k) on every joint, + the +-A square wave on ``joint``.

    q_k: the encoder angles of the joint_states sample t_k [rad]; g: Pinocchio gravity of
    sim_plant's PUMA model with the tool [N m] (``sim_plant.Plant.gravity_torque``)."""

    def __init__(self, args=None):
        super().__init__(args, name="arm_square_wave_commander")
        if sorted(self.joints) != sorted(PUMA560_JOINTS):
            raise ValueError(f"parameter 'joints' must name the PUMA joints {list(PUMA560_JOINTS)}, "
                             f"got {self.joints!r}")
        self._model = make_plant()                        # only its gravity model is used
        self._plant_index = {n: i for i, n in enumerate(PUMA560_JOINTS)}

    def offset(self, msg) -> np.ndarray:
        """g(q) [N m] in the order of ``joints`` from the sample's positions (ValueError if unusable)."""
        names, pos = list(msg.name), np.asarray(msg.position, dtype=float)
        if pos.size != len(PUMA560_JOINTS) or (names and sorted(names) != sorted(PUMA560_JOINTS)):
            raise ValueError(f"need the positions of {list(PUMA560_JOINTS)}, got {names!r} / {pos.size} values")
        q = pos if not names else pos[np.argsort([self._plant_index[n] for n in names])]
        g = self._model.gravity_torque(q)                 # ValueError on NaN / inf
        return g[[self._plant_index[n] for n in self.joints]]


def commander_main(argv=None) -> int:
    return main_wrapper(lambda a: GravitySquareWaveCommander(a), argv)


class ArmCollector:
    """Probe-side record by stamp: sensor torques V_s / g_s, commands, amplifier volts, encoder angles."""

    def __init__(self, probe: Node):
        self.meas, self.cmd, self.u, self.q = {}, {}, {}, {}
        order = {n: i for i, n in enumerate(PUMA560_JOINTS)}

        def on(store, field, scale=None):
            def cb(m):
                v = np.empty(len(order))
                v[[order[n] for n in m.name]] = np.asarray(getattr(m, field), dtype=float)
                store[stamp_to_ns(m.header.stamp)] = v / scale if scale is not None else v
            return cb
        probe.create_subscription("force_graph_msgs/msg/TorqueSensorVoltages", "joint_torque_sensors/raw",
                                  on(self.meas, "voltage", sensor_gains()), qos.DEFAULT)
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "joint_torque_command",
                                  on(self.cmd, "torque"), qos.DEFAULT)
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "actuator_command",
                                  on(self.u, "voltage"), qos.DEFAULT)
        probe.create_subscription("sensor_msgs/msg/JointState", "joint_states", on(self.q, "position"), qos.DEFAULT)

    def done(self, n: int) -> bool:
        return all(k * PERIOD_NS in self.meas and k * PERIOD_NS in self.q for k in range(n + 1)) and all(
            k * PERIOD_NS in self.u and k * PERIOD_NS in self.cmd for k in range(n))

    def trace(self, n: int) -> ArmTrace:
        """The run as ``full_arm.ArmTrace``: row k holds the command of t_k and the sample of t_{k+1}."""
        at = lambda store, k0: np.array([store[(k + k0) * PERIOD_NS] for k in range(n)])
        plant = make_plant()
        grav = np.array([plant.gravity_torque(q) for q in at(self.q, 0)])   # g(q_k), as the commander
        return ArmTrace(np.arange(n) * PERIOD, at(self.cmd, 0), grav, at(self.meas, 1), at(self.u, 0),
                        at(self.q, 1), np.tile(home_configuration(), (n, 1)))


def run_graph(n_half: int = 6, domain_id: int | None = None, timeout: float = 90.0, log=None) -> tuple[ArmTrace, dict]:
    """Run the arm's Fig 9 square wave through the graph: ``n_half`` half periods of 0.25 s at 500 Hz.

    Returns (trace, info: wall times, sample count, process warnings)."""
    if n_half < 2:
        raise ValueError(f"n_half must be >= 2 (one rising and one falling step), got {n_half}")
    domain = domain_id if domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "89"))
    n = n_half * int(round(HALF_PERIOD / PERIOD))
    lines = []
    sink = log or (lambda name, line: None)

    def record(name, line):
        lines.append(f"[{name}] {line}")
        sink(name, line)
    t0 = time.monotonic()
    with Graph(domain, log=record) as g, \
            Node("arm_fig9_probe", domain_id=domain, install_signal_handlers=False) as probe:
        col = ArmCollector(probe)
        probe.spin_once(0.0)                                # announce the probe's endpoints
        g.start("torque_servo", label="torque_servo", params={
            "mode": "lockstep", "robot": "puma560", "joints": list(PUMA560_JOINTS), "preset": "redesigned",
            "rate": 1.0 / PERIOD, "lockstep_command_wait": 5.0, "diagnostics_period": 0.5})
        g.start_command(commander_argv("", {"control_period": PERIOD, "half_period": HALF_PERIOD,
                                              "amplitude": AMPLITUDE, "joint": PUMA560_JOINTS[JOINT],
                                              "joints": list(PUMA560_JOINTS)},
                                       "experiments.pfeffer1989.fig9_arm_graph"),
                        "commander")
        # servo + commander + probe up and matched before the plant takes its first sample
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=2, timeout=30)
        g.wait_for_topic("/actuator_command", publishers=1, subscribers=1, timeout=30)
        plant = g.start("sim_plant", label="sim_plant", params={
            "mode": "lockstep", "robot": "puma560", "control_period": PERIOD, "seed": 0, "preload_gravity": True,
            "lockstep_timeout": 10.0, "diagnostics_period": 0.5})
        t_start, deadline = time.monotonic(), time.monotonic() + timeout
        with progress.Bar(n * PERIOD, "arm fig9 graph, plant time", "s", precision=2) as bar:
            while not col.done(n):
                g.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"arm graph run incomplete after {timeout} s: "
                                       f"{len(col.meas)} of {n + 1} samples")
                probe.spin_once(0.05)
                bar.set(len(col.u) * PERIOD)
        t_loop = time.monotonic() - t_start
        plant.signal(signal.SIGINT)
        g.stop(plant)
    info = {"samples": n, "wall_s": time.monotonic() - t0, "loop_wall_s": t_loop,
            "warnings": [x for x in lines if "[WARN" in x or "[ERROR" in x or "Traceback" in x]}
    return col.trace(n), info


def in_process(n_half: int = 6, actuation_offset_s: float | None = 0.0) -> ArmTrace:
    """``full_arm.square_wave_run`` on joint 3 with the node's law (500 Hz); ``actuation_offset_s``
    0 is the graph's timing, None the in-process 0.4 ms computation delay."""
    return square_wave_run(JOINT, AMPLITUDE, LawFactory(arm_configs(1.0 / PERIOD)), PERIOD, HALF_PERIOD, n_half,
                           actuation_offset_s=actuation_offset_s)[1]


def arm_metrics(tr: ArmTrace) -> dict:
    """Fig 9 metrics of joint 3 (``experiments.step_metrics`` on tau_meas - g_cmd), and how the other
    joints hold: max encoder drift from q_home [rad] and max |tau_meas - g| [N m] (joints 1-2, 4-6)."""
    y = tr.tau_meas[:, JOINT] - tr.tau_gravity[:, JOINT]
    m = asdict(step_metrics(y, AMPLITUDE, HALF_PERIOD, PERIOD))
    others = [j for j in range(tr.q.shape[1]) if j != JOINT]
    drift = np.max(np.abs(tr.q[:, others] - tr.q_ref[:, others]), axis=0)
    hold = np.max(np.abs(tr.tau_meas[:, others] - tr.tau_gravity[:, others]), axis=0)
    m.update(joint=JOINT + 1, amplitude_nm=AMPLITUDE, max_abs_u_joint3_v=float(np.max(np.abs(tr.u[:, JOINT]))),
             others_drift_rad={f"joint{j + 1}": float(d) for j, d in zip(others, drift)},
             others_max_torque_error_nm={f"joint{j + 1}": float(h) for j, h in zip(others, hold)},
             max_drift_joints12_rad=float(np.max(drift[:2])), max_drift_wrist_rad=float(np.max(drift[2:])),
             meets_fig9_targets=bool(all(m[k] <= v for k, v in THRESHOLDS.items())))
    return m


def differences(a: ArmTrace, b: ArmTrace) -> dict:
    """Sample-for-sample differences of two runs (all joints): max |delta| of tau_meas [N m], U [V],
    q [rad], tau_cmd [N m], and whether the commands are bit-identical."""
    if a.u.shape != b.u.shape:
        raise ValueError(f"runs differ in length: {a.u.shape} vs {b.u.shape}")
    d = lambda x, y: float(np.max(np.abs(x - y)))
    return {"max_abs_diff_tau_meas_nm": d(a.tau_meas, b.tau_meas), "max_abs_diff_u_v": d(a.u, b.u),
            "max_abs_diff_q_rad": d(a.q, b.q), "max_abs_diff_tau_cmd_nm": d(a.tau_cmd, b.tau_cmd),
            "tau_cmd_equal": bool(np.array_equal(a.tau_cmd, b.tau_cmd))}


def plot(graph: ArmTrace, ip: ArmTrace, ip_delay: ArmTrace, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ts = graph.t + PERIOD                                   # tau_meas[k] is the sample at t_{k+1}
    sq = graph.tau_cmd[:, JOINT] - graph.tau_gravity[:, JOINT]
    y = lambda tr: tr.tau_meas[:, JOINT] - tr.tau_gravity[:, JOINT]
    fig, ax = plt.subplots(4, 1, figsize=(8, 12))
    ax[0].plot(ts, y(graph), label="graph (3 processes)")
    ax[0].plot(ts, y(ip), "--", lw=0.8, label="in-process, graph timing")
    ax[0].plot(ts, y(ip_delay), ":", lw=0.8, label="in-process, 0.4 ms delay")
    sl = (ts >= 0.24) & (ts < 0.34)
    ax[1].plot(ts[sl], y(graph)[sl], ".-", label="graph")
    ax[1].plot(ts[sl], y(ip_delay)[sl], ":", label="in-process, 0.4 ms delay")
    for a, s in ((ax[0], slice(None)), (ax[1], sl)):
        a.step(graph.t[s], sq[s], "k:", where="post", lw=0.8, label="command (square-wave part)")
        a.set_ylabel("joint 3: tau_meas - g [N m]")
    ax[2].step(graph.t, graph.u[:, JOINT], where="post", label="joint 3 U (graph)")
    ax[2].set_ylabel("amplifier command [V]")
    for j in range(graph.q.shape[1]):
        if j != JOINT:
            ax[3].plot(ts, graph.q[:, j] - graph.q_ref[:, j], label=f"joint {j + 1}")
    ax[3].set_ylabel("q - q_home [rad]")
    ax[0].set_title(f"Fig 9 on the PUMA, joint 3, +-{AMPLITUDE:g} N m on top of g(q), through the graph (lockstep)")
    ax[1].set_title(f"+-{AMPLITUDE:g} N m, expanded time scale")
    ax[2].set_title(f"joint 3 amplifier command for the +-{AMPLITUDE:g} N m square wave")
    ax[3].set_title(f"the other joints, commanded their gravity torque (no square wave) while joint 3 gets "
                    f"+-{AMPLITUDE:g} N m")
    for a in ax:
        a.set_xlabel("t [s]")
        a.legend(fontsize=7, loc="upper right")
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(n_half: int, out_dir: Path, domain_id: int | None = None) -> dict:
    """Graph run, both in-process runs, metrics.json, results.txt and fig9_arm_graph.png in ``out_dir``."""
    graph, info = run_graph(n_half, domain_id)
    ip, ip_delay = in_process(n_half, 0.0), in_process(n_half, None)
    rows = [{"source": "paper Sec. IV (joint 3 rig)", "rise_s": PAPER_FIG9["rise_s"],
             "overshoot": PAPER_FIG9["overshoot"], "steady_state_error": PAPER_FIG9["steady_state_error"]},
            {"source": "in-process, 0.4 ms actuation delay", **arm_metrics(ip_delay)},
            {"source": "in-process, graph timing", **arm_metrics(ip)},
            {"source": "graph (separate processes)", **arm_metrics(graph), **differences(graph, ip)}]
    report = {"definition": f"square wave +-{AMPLITUDE} N m on joint 3 on top of g(q), half period {HALF_PERIOD} s, "
                            f"{n_half} half periods, T = {PERIOD} s; joints 1-2, 4-6 commanded g(q); g from the "
                            "encoder angles of each sample; metrics on tau_meas - g by experiments.step_metrics; "
                            "drift = max |q - q_home|",
              "targets": THRESHOLDS, "rows": rows, "run": info}
    (out_dir / "metrics.json").write_text(json.dumps(report, indent=2, default=float))
    plot(graph, ip, ip_delay, out_dir / "fig9_arm_graph.png")
    keys = ["rise_s", "overshoot", "steady_state_error", "max_drift_joints12_rad", "max_drift_wrist_rad",
            "max_abs_diff_tau_meas_nm", "max_abs_diff_u_v"]
    f = lambda v: "" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))
    w = [max(len(k), *(len(f(r.get(k))) for r in rows)) for k in ["source", *keys]]
    text = ["  ".join(k.ljust(x) for k, x in zip(["source", *keys], w))]
    text += ["  ".join(f(r.get(k)).ljust(x) for k, x in zip(["source", *keys], w)) for r in rows]
    text.append(f"\n{info['samples']} lockstep periods in {info['loop_wall_s']:.1f} s wall "
                f"({info['wall_s']:.1f} s with start-up); tau_cmd bit-identical to the in-process run: "
                f"{rows[-1]['tau_cmd_equal']}; process warnings: {len(info['warnings'])}")
    (out_dir / "results.txt").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "fig9_arm_graph")
    ap.add_argument("--half-periods", type=int, default=6, help="square-wave half periods (default 6)")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    run(args.half_periods, out)
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

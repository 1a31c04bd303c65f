"""``make demo``: a force-control task through the whole graph, commanded by topic publishes.

Every node is its own process, in lockstep (sim time, deterministic): sim_plant (flexible PUMA 560,
a 1e4 N/m surface 5 mm below the tool), force_sensor_driver (Lord 15-50 at 416 Hz), torque_servo
(500 Hz), dynamics_coefficients (100 Hz) and opspace_controller (200 Hz), plus ``fgraph bag record``.
This script then acts as a user would: it publishes TaskSpec, PoseStamped and WrenchStamped
messages on ``/opspace/*`` at given plant times --

    free-space move -> approach and impact (eq 48 transition) -> regulate -10 N -> slide 4 cm along x
    (a minimum-jerk path of poses) while holding the force (hybrid: x motion, z force) -> force step to
    -20 N -> retreat

-- and ends with a one-screen summary (force error per phase, the lateral force on the motion-controlled x
and y axes -- its largest magnitude and its largest peak-to-peak swing -- bounces, tracking error, each joint's
share of amplifier commands at the limit and their spread, rates, paper figures beside ours) and PNG
plots.  Everything goes to ``--out`` (default ``out/demo``).

    .venv/bin/python -m experiments.demo.force_task [--out DIR] [--short]
"""
from __future__ import annotations

import argparse
import json
import shutil
import signal
import time
from dataclasses import dataclass

import numpy as np

from experiments.common.metrics import rise_time, saturation
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.graph_run import COMMAND_LEAD_S, PUMA_JOINTS, Q_PRESS, task_spec_msg, tip_height
from force_graph import dds_config
from force_graph import progress, qos
from force_graph import bag
from force_graph.bag import bag_info
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import Graph, fgraph_argv
from force_graph.node import Node
from robot_models import puma560_drives

PERIOD = 0.002
"""Plant control period [s] (the torque servo's 500 Hz)."""
GAP = 0.005
"""The surface lies this far below the tool tip at the start posture [m]."""
CONTROLLER_PARAMS = {"use_sim_time": True, "mode": "lockstep", "rate": 200.0, "coefficients_rate": 100.0,
                     "lockstep_wait": 10.0, "scheduled_commands": True, "blend_time": 0.0}
"""opspace_controller's parameters in the demo (a replay of its bag into a fresh controller uses the same).
``blend_time`` 0: a force command is the paper's step, applied at its stamp (the node's default blends it
in over 0.1 s, which alone makes a 10-90 % rise of ~70 ms)."""
PAPER = {"force_rise_s": 0.02, "steady_error": 0.12}
"""Khatib 1987 sec. IX: force rise < 0.02 s, steady error < 12 % (COSMOS on the PUMA 560)."""


@dataclass(frozen=True)
class Step:
    """One user action at plant time ``t`` [s]."""

    t: float
    what: str            # "task_motion", "task_force", "pose", "force"
    dx: tuple = (0.0, 0.0, 0.0)   # pose: offset from the start position [m]
    fz: float = 0.0      # force: commanded force on the surface, base z [N] (negative = pushing down)


SLIDE_S = 0.8
"""The slide's 4 cm are commanded as a minimum-jerk path over this long [s] (times 0.6 with --short), a
pose every ``SLIDE_DT``: as a user moves a tool along a surface.  One 4 cm pose step instead pulls the
tool from rest at the motion gains' full acceleration; the friction it has to break then swings the
normal force from -18 to -7.5 N."""
SLIDE_DT = 0.01
"""Pose command period along the slide [s] (100 Hz; the controller applies each at its stamp)."""


def slide(t0: float, duration: float, dx0, dx1) -> list[Step]:
    """Pose steps from offset ``dx0`` to ``dx1`` [m] along a minimum-jerk path, t0 .. t0 + duration [s]."""
    n = max(int(round(duration / SLIDE_DT)), 1)
    a, b = np.asarray(dx0, dtype=float), np.asarray(dx1, dtype=float)
    out = []
    for k in range(1, n + 1):
        u = k / n
        out.append(Step(t0 + (k - 1) * SLIDE_DT, "pose", dx=tuple(a + (b - a) * (10 * u**3 - 15 * u**4 + 6 * u**5))))
    return out


def script(short: bool) -> tuple[list[Step], dict[str, tuple[float, float]], float]:
    """(the user's steps, the phases to evaluate {name: (t0, t1)}, duration) [s]."""
    s = 0.6 if short else 1.0          # time scale
    steps = [Step(0.0, "task_motion"), Step(0.2 * s, "pose", dx=(0.03, 0.0, 0.0)),
             Step(1.0 * s, "task_force"), Step(1.0 * s, "force", fz=-10.0),
             *slide(2.6 * s, SLIDE_S * s, (0.03, 0.0, 0.0), (0.07, 0.0, 0.0)),
             Step(3.8 * s, "force", fz=-20.0),
             Step(4.8 * s, "task_motion"), Step(4.8 * s, "pose", dx=(0.07, 0.0, 0.04))]
    phases = {"free move": (0.2 * s + 0.4, 1.0 * s), "regulate -10 N": (1.0 * s + 0.8, 2.6 * s),
              "slide, hold -10 N": (2.6 * s + 0.2, 3.8 * s), "step to -20 N": (3.8 * s + 0.5, 4.8 * s),
              "retreat": (4.8 * s + 0.6, 5.6 * s)}
    return steps, phases, 5.6 * s


def _pose_msg(pub, p, quat):
    m = pub.msg_type()
    m.header.frame_id = "base_link"
    (m.pose.position.x, m.pose.position.y, m.pose.position.z) = map(float, p)
    (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = map(float, quat)
    return m


def _replace_old_bag(bag) -> None:
    """The demo rewrites its outputs: a bag of an earlier run in the output folder goes (anything else there
    that is not a bag stays, and the recorder then refuses to overwrite it, saying so)."""
    if bag.is_dir() and all(f.suffix in (".mcap", ".yaml") for f in bag.iterdir()):
        shutil.rmtree(bag)


def run(out, short: bool = False, domain_id: int | None = None, timeout: float = 240.0) -> dict:
    """Start the graph, play the user's script, record; returns the records by plant time."""
    domain = domain_id if domain_id is not None else dds_config.free_domain_id(60, 40)
    steps, phases, duration = script(short)
    n_ns = int(round(duration * 1e9))
    st, ct = {}, {}
    t0 = time.monotonic()
    with Graph(domain, log=lambda name, line: None) as g, \
            Node("demo_user", domain_id=domain, install_signal_handlers=False) as user:
        user.create_subscription("force_graph_msgs/msg/OpspaceState", "/opspace/state",
                                 lambda m: st.__setitem__(stamp_to_ns(m.header.stamp), m))
        user.create_subscription("force_graph_msgs/msg/ContactState", "/sim/contact",
                                 lambda m: ct.__setitem__(stamp_to_ns(m.header.stamp), m),
                                 qos.DEFAULT.replace(depth=100))
        pubs = {"task": user.create_publisher("force_graph_msgs/msg/TaskSpec", "/opspace/task_spec", qos.LATCHED),
                "pose": user.create_publisher("geometry_msgs/msg/PoseStamped", "/opspace/pose_command"),
                "force": user.create_publisher("geometry_msgs/msg/WrenchStamped", "/opspace/force_command")}
        user.spin_once(0.0)
        sim = {"use_sim_time": True}
        g.start("torque_servo", params={"mode": "lockstep", "robot": "puma560", "joints": PUMA_JOINTS,
                                        "rate": 1.0 / PERIOD, "lockstep_command_wait": 10.0})
        g.start("force_sensor_driver", params=sim)
        g.start("dynamics_coefficients", params={**sim, "mode": "lockstep", "rate": 100.0})
        g.start("opspace_controller", params=CONTROLLER_PARAMS)
        _replace_old_bag(out / "bag")
        rec = g.start_command(fgraph_argv("bag", "record", "-a", "-o", str(out / "bag")), "recorder")
        for topic in ("/joint_torque_command", "/dynamics/coefficients", "/ft_sensor/wrench", "/opspace/task_spec"):
            g.wait_for_topic(topic, publishers=1, subscribers=2, timeout=60)
        pubs["task"].publish(task_spec_msg(user, z_force=False))
        # the plant starts once its joint_states has all five readers (torque_servo, force_sensor_driver,
        # dynamics_coefficients, opspace_controller, the recorder): the bag holds sample 0 onwards
        plant = g.start("sim_plant", params={"mode": "lockstep", "q0": Q_PRESS.tolist(), "contact.enabled": True,
                                             "contact.height": tip_height(Q_PRESS) - GAP, "lockstep_timeout": 20.0,
                                             "lockstep_start_readers": 5})
        print(f"graph up on domain {domain}: sim_plant, force_sensor_driver, torque_servo, dynamics_coefficients, "
              f"opspace_controller, recorder ({time.monotonic() - t0:.1f} s)", flush=True)
        sent, start_pose, deadline = 0, None, time.monotonic() + timeout
        with progress.Bar(duration, "force task, plant time", "s", precision=2) as bar:
            while max(st, default=0) < n_ns:
                g.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"demo incomplete after {timeout} s: "
                                       f"plant time {max(st, default=0) * 1e-9:.2f} s")
                user.spin_once(0.02)
                if not st:
                    continue
                t_now = max(st) * 1e-9
                if start_pose is None:
                    m = st[min(st)].pose
                    start_pose = (np.array([m.position.x, m.position.y, m.position.z]),
                                  (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w))
                while sent < len(steps) and steps[sent].t <= t_now + COMMAND_LEAD_S:
                    s = steps[sent]
                    # every command is stamped with the plant time it takes effect at (scheduled_commands):
                    # the run is deterministic and its bag replays into a fresh controller identically
                    if s.what.startswith("task"):
                        m = task_spec_msg(user, z_force=(s.what == "task_force"))
                    elif s.what == "pose":
                        m = _pose_msg(pubs["pose"], start_pose[0] + np.array(s.dx), start_pose[1])
                    else:
                        m = pubs["force"].msg_type()
                        m.header.frame_id = "base_link"
                        m.wrench.force.z = s.fz
                    ns_to_stamp(int(round(s.t * 1e9)), m.header.stamp)
                    pubs["task" if s.what.startswith("task") else s.what].publish(m)
                    sent += 1
                last = st[max(st)]
                bar.set(t_now, note=lambda: f"phase {last.phase}, F_z {last.wrench_measured.force.z:6.2f} N")
        wall = time.monotonic() - t0
        plant.signal(signal.SIGINT)
        g.stop(plant)
        g.stop(rec, timeout=20.0)
    info = bag_info(out / "bag")
    recorder = {"messages": info.message_count, "lost": info.lost_messages, "bag": str(out / "bag")}
    return {"st": st, "ct": ct, "phases": phases, "steps": steps, "duration": duration, "wall_s": wall,
            "recorder": recorder, "start_pose": start_pose, "actuator": actuator_commands(out / "bag", n_ns)}


def actuator_commands(bag_dir, until_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """The recorded /actuator_command: (stamps [ns], voltages U [V], one row per command) stamped within
    the plant run."""
    a = bag.to_arrays(bag_dir, "/actuator_command")
    stamps = a["header.stamp.sec"].astype(np.int64) * 1_000_000_000 + a["header.stamp.nanosec"].astype(np.int64)
    keep = (stamps >= 0) & (stamps <= until_ns)
    return stamps[keep], np.asarray(a["voltage"], dtype=float)[keep]


def chatter(r: dict) -> dict:
    """Per joint, the share of amplifier commands at the +-U_max limit [-] and the std of U [V]: over
    the force task (from the force TaskSpec to the retreat) and over the whole run (issue 31)."""
    keys, volts = r["actuator"]
    limit = [d.amp_limit for d in puma560_drives()]
    t_force = min(s.t for s in r["steps"] if s.what == "task_force")
    t_motion = min(s.t for s in r["steps"] if s.what == "task_motion" and s.t > t_force)
    out = {"commands": int(len(keys)), "limit_v": limit}
    for name, sel in (("force_task", (keys >= t_force * 1e9) & (keys < t_motion * 1e9)),
                      ("whole_run", np.ones(len(keys), dtype=bool))):
        share, std = saturation(volts[sel], limit)
        out[name] = {"saturated_share": share.tolist(), "u_std_v": std.tolist(), "samples": int(sel.sum())}
    return out


def summarize(r: dict) -> dict:
    """Force error per phase, bounces, x tracking during the slide, contact truth."""
    st, ct = r["st"], r["ct"]
    keys = np.array(sorted(st))
    t = keys * 1e-9
    fz = np.array([st[k].wrench_measured.force.z for k in keys])
    fxy = np.array([(st[k].wrench_measured.force.x, st[k].wrench_measured.force.y) for k in keys])
    fcmd = np.array([st[k].force_command.force.z for k in keys])
    x = np.array([st[k].pose.position.x for k in keys])
    truth_keys = np.array(sorted(ct))
    contact = np.array([ct[k].in_contact for k in truth_keys])
    first = np.argmax(contact) if contact.any() else None
    bounces = int(np.sum(np.diff(contact[first:].astype(int)) == -1)) if first is not None else 0
    # contact losses between the first touch and the retreat command
    retreat = next(s.t for s in r["steps"] if s.what == "task_motion" and s.t > 0)
    during = (truth_keys * 1e-9 < retreat)
    losses = int(np.sum(np.diff(contact[during][first:].astype(int)) == -1)) if first is not None else 0
    phases = {}
    for name, (a, b) in r["phases"].items():
        sel = (t >= a) & (t < b)
        row = {"t0": a, "t1": b, "samples": int(sel.sum())}
        if sel.any() and "N" in name:
            f_ref = fcmd[sel].mean()
            row.update(force_ref_n=float(f_ref), force_mean_n=float(fz[sel].mean()),
                       steady_error=float(abs(fz[sel].mean() - f_ref) / abs(f_ref)), force_std_n=float(fz[sel].std()),
                       lateral_max_n=float(np.hypot(fxy[sel, 0], fxy[sel, 1]).max()),
                       lateral_swing_n=float(np.ptp(fxy[sel], axis=0).max()))
        phases[name] = row
    slide = r["phases"]["slide, hold -10 N"]
    x_goal = r["start_pose"][0][0] + 0.07
    sel = (t >= slide[1] - 0.3) & (t < slide[1])
    t_on = next(s.t for s in r["steps"] if s.what == "force" and s.fz == -20.0)
    on = t >= t_on
    rise = rise_time(t[on], fz[on], -10.0, -20.0) if on.any() else float("nan")
    rise = None if np.isnan(rise) else rise
    return {"phases": phases, "bounces_after_first_contact": losses, "contact_transitions": bounces,
            "slide_x_error_m": float(abs(x[sel].mean() - x_goal)) if sel.any() else None,
            "force_step_rise_s": rise, "wall_s": r["wall_s"], "plant_s": r["duration"],
            "real_time_factor": r["duration"] / r["wall_s"], "recorder": r["recorder"], "actuator": chatter(r),
            "paper": PAPER}


def plot(r: dict, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st, ct = r["st"], r["ct"]
    keys = sorted(st)
    t = np.array(keys) * 1e-9
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    retreat = next(s.t for s in r["steps"] if s.what == "task_motion" and s.t > 0)
    commanded = [st[k].force_command.force.z if k * 1e-9 < retreat else np.nan for k in keys]   # none after it
    ax[0].plot(t, commanded, "k--", lw=0.8, label="commanded (until the retreat)")
    ax[0].plot(t, [st[k].wrench_measured.force.z for k in keys], label="measured (F/T sensor)")
    tk = sorted(ct)
    ax[0].plot(np.array(tk) * 1e-9, [-ct[k].normal_force for k in tk], lw=0.8, label="true contact force")
    ax[0].set_ylabel("force on the surface, base z [N]")
    ax[1].plot(t, [st[k].pose.position.x for k in keys], label="x")
    ax[1].plot(t, [st[k].pose.position.z for k in keys], label="z")
    ax[1].set_ylabel("tool0 position [m]")
    ax[2].step(t, [st[k].phase for k in keys], where="post")
    ax[2].set_yticks([0, 1, 2, 3])
    ax[2].set_yticklabels(["free", "impact", "blend", "force"])
    ax[2].set_ylabel("control phase")
    ax[2].set_xlabel("plant time [s]")
    for name, (a, b) in r["phases"].items():
        for a_ in ax:
            a_.axvspan(a, b, alpha=0.06)
        ax[0].text(a, ax[0].get_ylim()[1], name, fontsize=7, va="top")
    for a_ in ax[:2]:
        a_.legend(fontsize=8)
        a_.grid(alpha=0.3)
    ax[0].set_title("Force task through the whole graph (lockstep): move, touch, -10 N, slide, -20 N, retreat")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def verdicts(s: dict) -> list[tuple[str, str, str, str]]:
    """(claim, paper's figure, ours, verdict) for the demo's three claims against Khatib 1987."""
    rise = s["force_step_rise_s"]
    errors = [p["steady_error"] for p in s["phases"].values() if "steady_error" in p]
    worst = max(errors) if errors else None
    bounces = s["bounces_after_first_contact"]
    return [
        ("force step -10 -> -20 N, 10-90 % rise", f"< {PAPER['force_rise_s'] * 1e3:.0f} ms",
         f"{rise * 1e3:.1f} ms" if rise else "not reached",
         "meets" if rise is not None and rise < PAPER["force_rise_s"] else "misses"),
        ("steady force error, worst phase", f"< {PAPER['steady_error']:.0%}",
         f"{worst:.1%}" if worst is not None else "-",
         "meets" if worst is not None and worst < PAPER["steady_error"] else "misses"),
        ("bounces after the first contact", "none", str(bounces), "meets" if bounces == 0 else "misses"),
    ]


def report(s: dict) -> str:
    lines = ["phase                   samples  F_ref [N]  F_mean [N]  steady error  F std [N]  |F_xy| max  F_xy swing"]
    for name, p in s["phases"].items():
        if "force_ref_n" in p:
            lines.append(f"{name:22s} {p['samples']:8d} {p['force_ref_n']:10.2f} {p['force_mean_n']:11.2f} "
                         f"{p['steady_error']:12.1%} {p['force_std_n']:10.3f} {p['lateral_max_n']:11.2f} "
                         f"{p['lateral_swing_n']:10.2f}")
        else:
            lines.append(f"{name:22s} {p['samples']:8d}")
    lines += [f"x tracking error at the end of the slide: {s['slide_x_error_m'] * 1e3:.2f} mm", "",
              "against the paper (Khatib 1987 sec. IX, COSMOS on the PUMA 560):",
              f"{'claim':38s} {'paper':>9s} {'ours':>10s}  verdict"]
    lines += [f"{claim:38s} {paper:>9s} {ours:>10s}  {verdict}" for claim, paper, ours, verdict in verdicts(s)]
    a = s["actuator"]
    lines += ["", f"amplifier commands (/actuator_command, {a['commands']} in the bag), joints 1-"
              f"{len(a['limit_v'])}:"]
    for name, label in (("force_task", "force task"), ("whole_run", "whole run")):
        lines += [f"  {label:10s} at +-U_max {' '.join(f'{x:6.1%}' for x in a[name]['saturated_share'])}",
                  f"  {'':10s} U std [V] {' '.join(f'{x:6.2f}' for x in a[name]['u_std_v'])}"]
    lines += ["",
              f"{s['plant_s']:.2f} s of plant time in {s['wall_s']:.1f} s wall (lockstep, real-time factor "
              f"{s['real_time_factor']:.2f}); bag: {s['recorder']['messages']} messages, "
              f"{s['recorder']['lost']} lost"]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "demo")
    ap.add_argument("--short", action="store_true", help="a shortened task (CI smoke, ~60 %% of the time)")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    r = run(out, short=args.short)
    s = summarize(r)
    plot(r, out / "force_task.png")
    text = report(s)
    print(text)
    (out / "summary.txt").write_text(text + "\n")
    (out / "summary.json").write_text(json.dumps(s, indent=2, default=float))
    progress.done([out / "force_task.png", out / "summary.txt", out / "summary.json", out / "bag"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

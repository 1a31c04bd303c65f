"""``fgraph up``: bring the whole force-control graph up without a launch system.

    fgraph up [--preset paper|modern] [--config graph.yaml] [--mode realtime|lockstep]
              [--record DIR] [--bridge] [--duration S] [--quiet]

Starts every node as its own OS process on ``ROS_DOMAIN_ID`` (sim_plant, force_sensor_driver,
torque_servo, dynamics_coefficients, opspace_controller, optionally ``fgraph bag record`` and the
Foxglove bridge), waits until each is alive and its topics are matched, shows a live status line
(rates, control phase, measured force) and every node's WARN and ERROR lines, and on Ctrl-C (or
``--duration`` after it is up) stops exactly what it started.  Presets
(``force_graph_bringup/presets/*.yaml``) and ``--config`` use the ROS 2 params-file layout
(``node: ros__parameters: {...}``); the config overrides the preset.
``--mode lockstep`` runs the graph on sim time, deterministic, as fast as the machine allows.
A torque_servo ``arm_token`` in the preset or config starts the servo disarmed (0 V); once the graph is
up, ``fgraph up`` arms it through ``/torque_servo/arm_with_token`` with that token and says so (the
token itself is never printed).
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from force_graph import dds_config, qos
from force_graph.launch import Graph, LaunchError, fgraph_argv
from force_graph.node import Node
from force_graph.ros_args import RosArgsError, load_params_file
from robot_models import PUMA560_Q_TOOL_DOWN, ToolParams, puma560
from robot_models.wrist_frames import WristFrames

PRESETS = Path(__file__).with_name("presets")
FORWARDED = ("[WARN]", "[ERROR]", "[FATAL]")
"""Node log lines ``fgraph up`` shows on its terminal, prefixed with the node (``--quiet``: none)."""
NODES = ("sim_plant", "force_sensor_driver", "torque_servo", "dynamics_coefficients", "opspace_controller")
CONTACT_GAP = 0.02
"""Default: the contact plane this far below the tool tip at the start posture [m]."""
Q_START = [float(q) for q in PUMA560_Q_TOOL_DOWN]
"""Start posture [rad] (robot data): Corke's qn with the wrist bent so the tool (tool0 z) points down."""
LOCKSTEP = {"sim_plant": {"mode": "lockstep", "lockstep_timeout": 10.0},
            "force_sensor_driver": {"use_sim_time": True},
            "torque_servo": {"mode": "lockstep", "lockstep_command_wait": 10.0},
            "dynamics_coefficients": {"mode": "lockstep", "use_sim_time": True},
            "opspace_controller": {"mode": "lockstep", "use_sim_time": True, "lockstep_wait": 10.0}}
REALTIME = {"sim_plant": {"mode": "realtime", "realtime_priority": 60},
            "force_sensor_driver": {"realtime_priority": 50},
            "torque_servo": {"mode": "realtime", "realtime_priority": 60},
            "dynamics_coefficients": {"mode": "realtime", "realtime_priority": 40},
            "opspace_controller": {"mode": "realtime", "realtime_priority": 50}}
"""Realtime: SCHED_FIFO priorities (force_graph.scheduling) -- the joint-torque loop (plant and
servo) first, the 200 Hz outer loop and the force sensor next, the 100 Hz coefficients last;
the recorder, bridge and this process stay on the normal scheduler (best effort)."""


def tip_height(q) -> float:
    """z [m] of tool0 in base_link at q (robot data)."""
    return float(WristFrames(puma560(with_motor_inertia=False), tip_offset=ToolParams().tip_offset).tip_pose(q)[1][2])


def graph_parameters(preset: str, config: Path | None, mode: str) -> dict[str, dict]:
    """Parameters per node: preset, then the mode's, then ``config`` (ROS 2 params-file layout)."""
    path = PRESETS / f"{preset}.yaml"
    if not path.exists():
        raise ValueError(f"unknown preset {preset!r} (have {sorted(p.stem for p in PRESETS.glob('*.yaml'))})")
    params = {n: load_params_file(str(path), n, "/") for n in NODES}
    for n, extra in (LOCKSTEP if mode == "lockstep" else REALTIME).items():
        params[n].update(extra)
    if config is not None:
        data = yaml.safe_load(Path(config).read_text()) or {}
        unknown = sorted(set(data) - set(NODES) - {"/**"})
        if unknown:
            raise ValueError(f"{config}: no node {', '.join(unknown)} in the graph (nodes: {', '.join(NODES)})")
        for n in NODES:
            params[n].update(load_params_file(str(config), n, "/"))
    sp = params["sim_plant"]
    sp.setdefault("q0", list(map(float, Q_START)))
    if sp.get("contact.enabled") and "contact.height" not in sp:
        sp["contact.height"] = round(tip_height(np.asarray(sp["q0"], dtype=float)) - CONTACT_GAP, 6)
    sr = 1.0 / float(sp.get("control_period", 0.002))
    params["torque_servo"].setdefault("rate", sr)
    if mode == "realtime":           # the realtime plant applies a command 0..1 period late: design for T/2
        params["torque_servo"].setdefault("transport_delay", round(0.5 / sr, 9))
    params["opspace_controller"].setdefault("coefficients_rate", params["dynamics_coefficients"].get("rate", 100.0))
    return params


def start_nodes(g: Graph, params: dict[str, dict], say=lambda line: None, timeout: float = 60.0) -> None:
    """Start the graph's nodes with ``params`` (``graph_parameters``) on ``g``: the controllers
    first, the plant last once they are matched (in lockstep it starts stepping at once)."""
    for name in [n for n in NODES if n != "sim_plant"] + ["sim_plant"]:
        if name == "sim_plant":
            g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=1, timeout=timeout)
            g.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=timeout)
        g.start(name, params=params[name])
        say(f"started {name}")


def wait_up(g: Graph, timeout: float = 60.0) -> None:
    """Until the plant's states reach the three controllers and the force sensor publishes."""
    g.wait_for_topic("/joint_states", publishers=1, subscribers=3, timeout=timeout)
    g.wait_for_topic("/ft_sensor/wrench", publishers=1, subscribers=1, timeout=timeout)


def arm_servo(params: dict[str, dict], node: Node, timeout: float = 10.0) -> str | None:
    """Arm torque_servo with the ``arm_token`` of its parameters (force_graph_msgs/srv/Arm on
    ``/torque_servo/arm_with_token``); None if no token is configured, else the line to print."""
    from force_graph.services import ServiceTimeout
    token = params.get("torque_servo", {}).get("arm_token", "")
    if not token:
        return None
    client = node.create_client("force_graph_msgs/srv/Arm", "/torque_servo/arm_with_token")
    try:
        resp = client.call(client.request_type(token=str(token)), timeout=timeout)
    except ServiceTimeout as exc:
        return f"could not arm torque_servo with the arm_token of the configuration: {exc}"
    if not resp.success:
        return f"torque_servo refused the arm_token of the configuration: {resp.message}"
    return "armed torque_servo with the arm_token of the configuration"


class Status:
    """The live status line: node rates from /diagnostics, phase and force from /opspace/state."""

    PHASES = {0: "free", 1: "impact", 2: "blend", 3: "force", 255: "fault"}

    def __init__(self, node: Node):
        self.diag: dict[str, dict] = {}
        self.state = None
        self._misses = ((0, 0), (0, 0))          # (steps, late_command_periods) of the last two reports
        node.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: self.diag.update(
            {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}))
        # polled when the line is drawn: no wake-up per 200 Hz (1 kHz modern) state message
        self._state = node.create_subscription("force_graph_msgs/msg/OpspaceState", "/opspace/state", None,
                                               qos.DEFAULT.replace(depth=1), polled=True)

    def summary(self) -> str | None:
        """Realtime: the torque loop's deadline misses over the whole run (None in lockstep)."""
        sp = self.diag.get("/sim_plant", {})
        if sp.get("mode") != "realtime" or not int(sp.get("steps", 0)):
            return None
        steps, late = int(sp["steps"]), int(sp.get("late_command_periods", 0))
        return (f"torque loop: {late} deadline misses in {steps} plant periods ({100 * late / steps:.2f} %, "
                f"start-up included), plant real-time factor {float(sp.get('real_time_factor', 'nan')):.3f}")

    def line(self, t: float) -> str:
        self.state = self._state.take_latest() or self.state
        def rate(name: str) -> str:
            v = self.diag.get(f"/{name}", {}).get("rate_achieved_hz")
            return f"{float(v):.0f} Hz" if v not in (None, "nan") else "-"
        def p99(name: str) -> str:                 # sensor sample -> command [ms]
            v = self.diag.get(f"/{name}", {}).get("latency_p99_s")
            return f" (p99 {1e3 * float(v):.1f} ms)" if v not in (None, "nan") else ""
        parts = [f"t {t:6.1f} s", f"torque_servo {rate('torque_servo')}{p99('torque_servo')}",
                 f"opspace {rate('opspace_controller')}{p99('opspace_controller')}",
                 f"coeffs {rate('dynamics_coefficients')}"]
        sp = self.diag.get("/sim_plant", {})
        if "real_time_factor" in sp:
            parts.append(f"plant RTF {float(sp['real_time_factor']):.2f}")
        if sp.get("mode") == "realtime":           # the torque loop's deadline misses, last diagnostics period
            now = (int(sp.get("steps", 0)), int(sp.get("late_command_periods", 0)))
            if now[0] != self._misses[1][0]:
                self._misses = (self._misses[1], now)
            (s0, l0), (s1, l1) = self._misses
            if s1 > s0:
                parts.append(f"misses {100 * (l1 - l0) / (s1 - s0):.1f} %")
        waits = [f"{name.lstrip('/')} for {d['waiting_for']}" for name, d in sorted(self.diag.items())
                 if d.get("waiting_for")]                 # lockstep: what a stalled graph waits for
        if waits:
            parts.append("waiting: " + "; ".join(waits))
        if self.state is not None:
            f = self.state.wrench_measured.force
            parts.append(f"phase {self.PHASES.get(self.state.phase, self.state.phase)}")
            parts.append(f"F [{f.x:6.2f} {f.y:6.2f} {f.z:6.2f}] N")
        return " | ".join(parts)


def up(args) -> int:
    domain = dds_config.default_domain_id()
    try:
        params = graph_parameters(args.preset, args.config, args.mode)
    except (ValueError, RosArgsError, yaml.YAMLError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    stop = {"now": False}
    signal.signal(signal.SIGINT, lambda *a: stop.update(now=True))
    signal.signal(signal.SIGTERM, lambda *a: stop.update(now=True))
    logs: list[str] = []
    t0, tty = time.monotonic(), sys.stdout.isatty()

    def log(name: str, line: str) -> None:
        logs.append(f"[{name}] {line}")
        if "realtime_priority" in line:            # refused SCHED_FIFO: the loop will not hold its rates
            print(f"warning: {name}: {line.split(']: ', 1)[-1]}", flush=True)
        elif not args.quiet and line.startswith(FORWARDED):     # a refused command, a fault: say it here
            print(("\r\033[K" if tty else "") + f"[{name}] {line}", flush=True)
    try:
        with Graph(domain, log=log) as g, \
                Node("fgraph_up", domain_id=domain, install_signal_handlers=False) as probe:
            status = Status(probe)
            start_nodes(g, params, lambda line: print(line, flush=True))
            if args.record:
                g.start_command(fgraph_argv("bag", "record", "-a", "-o", str(args.record)), "recorder")
                print(f"recording to {args.record}", flush=True)
            if args.bridge:
                g.start_command(fgraph_argv("bridge"), "bridge")
                print("Foxglove bridge on ws://localhost:8765", flush=True)
            wait_up(g)
            armed = arm_servo(params, probe)
            if armed:
                print(armed, flush=True)
            print(f"graph up on domain {domain} ({args.preset}, {args.mode}); command it with e.g.\n"
                  "  fgraph topic pub /opspace/force_command geometry_msgs/msg/WrenchStamped "
                  "\"{header: {frame_id: base_link}, wrench: {force: {z: -10.0}}}\"\n"
                  "Ctrl-C stops everything started here.", flush=True)
            last, t_up = 0.0, time.monotonic()            # --duration counts from here: the graph is up
            while not stop["now"] and (args.duration is None or time.monotonic() - t_up < args.duration):
                g.check_alive()
                probe.spin_once(0.05)
                if time.monotonic() - last >= 0.5:
                    last = time.monotonic()
                    print(("\r" if tty else "") + status.line(last - t0), end="" if tty else "\n", flush=True)
            summary = status.summary()
            print("\n" + (summary + "\n" if summary else "") + "stopping ...", flush=True)
    except LaunchError as exc:
        print(f"\nerror: {exc}", file=sys.stderr)
        print("\n".join(logs[-20:]), file=sys.stderr)
        return 1
    print(f"stopped; ran {time.monotonic() - t0:.1f} s" + (f"; bag in {args.record}" if args.record else ""))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("up", help="start the whole force-control graph (Ctrl-C stops it)",
                       description=__doc__.split("\n\n")[1])
    p.add_argument("--preset", default="paper", help="paper (416/500/200/100 Hz) or modern (1 kHz; 500 Hz)")
    p.add_argument("--config", type=Path, help="params file (ROS 2 layout) overriding the preset per node")
    p.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime", help="default realtime")
    p.add_argument("--record", type=Path, help="also record every topic to this bag folder")
    p.add_argument("--bridge", action="store_true", help="also run the Foxglove bridge (ws://localhost:8765)")
    p.add_argument("--quiet", action="store_true", help="do not show the nodes' WARN and ERROR lines")
    p.add_argument("--duration", type=float,
                   help="stop this many seconds after the graph is up (default: until Ctrl-C)")
    p.set_defaults(func=up)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="fgraph")
    sub = ap.add_subparsers(dest="verb", required=True)
    add_parser(sub)
    args = ap.parse_args(["up", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())

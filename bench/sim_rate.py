"""Simulation rate of sim_plant in-process (no middleware).

Prints internal steps per second, microseconds per step and the real-time
factor at the configured internal rate (default 5 kHz) for: the 6-joint
flexible PUMA in free space, the same in contact with a 1e6 N/m plane, the
rigid PUMA, and the single-joint rig.  Never asserts timing.

    .venv/bin/python bench/sim_rate.py [--seconds 2.0] [--period 0.002] [--graph]

--graph adds the in-graph figures: the ``sim_plant`` node as its own process in
lockstep against a minimal responder (a Node in this process answering each
/joint_states with gravity-compensating volts from its DDS listener thread), and in
realtime mode (real-time factor, overruns from its /diagnostics).  Runs on domain
$ROS_DOMAIN_ID, else 150 + pid % 50.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

import numpy as np

from force_graph import dds_config, progress  # noqa: E402


from sim_plant import (ContactEnvironment, Plane, Plant, PlantConfig,  # noqa: E402
                       SingleJointRig)
from robot_models import PUMA560_JOINTS  # noqa: E402


def _time(step, n_periods: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n_periods):
        step()
    return time.perf_counter() - t0


def _report(name: str, wall: float, sim_s: float, rate_hz: float) -> None:
    steps = sim_s * rate_hz
    progress.echo(f"{name:34s} {steps / wall:10.0f} steps/s {wall / steps * 1e6:7.1f} us/step "
                  f"real-time factor {sim_s / wall:5.2f}x at {rate_hz / 1e3:g} kHz")


def _graph(args, u_gc: np.ndarray) -> None:
    """sim_plant as a process: lockstep against a responder, then realtime."""
    from force_graph import qos
    from force_graph.launch import Graph
    from force_graph.node import Node

    domain = dds_config.free_domain_id(150, 50)
    n = int(round(args.seconds / args.period))
    params = {"control_period": args.period, "rate_hz": args.rate, "diagnostics_period": 0.25,
              "lockstep_timeout": 5.0}
    diag: dict = {}
    with Graph(domain, log=lambda name, line: None) as g, \
            Node("sim_rate_responder", domain_id=domain, install_signal_handlers=False) as me:
        me.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.update(
            {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}))
        pub = me.create_publisher("force_graph_msgs/msg/ActuatorCommand", "/actuator_command")
        names = list(PUMA560_JOINTS)
        t_first, count = [], [0]

        def answer(js) -> None:           # listener thread: lowest-latency reply
            if not t_first:
                t_first.append(time.perf_counter())
            count[0] += 1
            if count[0] <= n:
                cmd = pub.msg_type(name=names, voltage=u_gc.tolist(), sequence=count[0])
                cmd.header.stamp = js.header.stamp
                pub.publish(cmd)
            else:
                t_first.append(time.perf_counter())
        me.create_subscription("sensor_msgs/msg/JointState", "/joint_states", answer, qos.DEFAULT, inline=True)
        proc = g.start("sim_plant", params={**params, "mode": "lockstep"})
        g.wait(lambda: pub.matched_count > 0, 30, "sim_plant subscribed")
        me.spin(until=lambda: len(t_first) >= 2 or not proc.alive, timeout=60 + 20 * args.seconds)
        me.spin(until=lambda: int(diag.get("/sim_plant", {}).get("steps", 0)) >= n, timeout=5)
        if len(t_first) >= 2:
            wall = t_first[1] - t_first[0]
            d = diag.get("/sim_plant", {})
            _report("in graph, lockstep (DDS round trip)", wall, args.seconds, args.rate)
            progress.echo(f"{'':34s} {n / wall:10.0f} control periods/s; node step_load "
                          f"{d.get('step_load', '?')}, node RTF {d.get('real_time_factor', '?')}")
        else:
            progress.echo("in graph, lockstep: no complete run\n" + "\n".join(proc.lines[-10:]))
        g.stop(proc)
        diag.clear()
        count[0] = n + 1                    # the responder stays silent in realtime mode
        proc = g.start("sim_plant", params={**params, "mode": "realtime"})
        me.spin(until=lambda: float(diag.get("/sim_plant", {}).get("sim_time", 0)) >= args.seconds,
                timeout=30 + 2 * args.seconds)
        d = diag.get("/sim_plant", {})
        progress.echo(f"{'in graph, realtime':34s} real-time factor {d.get('real_time_factor', '?')}, "
                      f"step_load {d.get('step_load', '?')}, overruns {d.get('overruns', '?')} periods, "
                      f"dropped {d.get('dropped_periods', '?')} over {d.get('sim_time', '?')} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per case [s]")
    ap.add_argument("--period", type=float, default=0.002, help="control period [s]")
    ap.add_argument("--rate", type=float, default=5000.0, help="internal rate [Hz]")
    ap.add_argument("--profile", action="store_true", help="print where the time goes")
    ap.add_argument("--graph", action="store_true", help="also run the sim_plant node through DDS")
    args = ap.parse_args()
    n = int(round(args.seconds / args.period))
    bar = progress.Bar(4 + args.graph, "plant cases", "case")

    plant = Plant(PlantConfig(rate_hz=args.rate))
    q0 = plant.config.robot.q_home
    u = plant.gravity_comp_voltage(q0)
    _report("flexible PUMA, free space", _time(lambda: plant.step_control_period(u, args.period), n),
            args.seconds, args.rate)
    bar.update()

    tip = plant.tool_tip_position()
    env = ContactEnvironment([Plane(point=(0, 0, tip[2]), stiffness=1e6, damping=2e3)])
    touching = Plant(PlantConfig(rate_hz=args.rate, contact=env))
    jac = touching.contact_jacobian(q0)
    a = touching._arrays
    u_push = (touching.gravity_torque(q0) - jac.T @ np.array([0.0, 0.0, 10.0])) / (a.n * a.kmga)
    hits = []
    wall = _time(lambda: hits.append(touching.step_control_period(u_push, args.period).in_contact), n)
    _report("flexible PUMA, 1e6 N/m contact", wall, args.seconds, args.rate)
    progress.echo(f"{'':34s} (in contact {100 * np.mean(hits):.0f} % of periods)")
    bar.update()

    rigid = Plant(PlantConfig(rate_hz=args.rate, rigid=True))
    _report("rigid PUMA, free space", _time(lambda: rigid.step_control_period(u, args.period), n),
            args.seconds, args.rate)
    bar.update()

    rig = SingleJointRig(rate_hz=args.rate)
    _report("single-joint rig (Pfeffer)", _time(lambda: rig.step_control_period(1.0, args.period), n),
            args.seconds, args.rate)
    bar.update()

    if args.graph:
        _graph(args, u)
        bar.update()
    bar.close()

    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        _time(lambda: plant.step_control_period(u, args.period), n // 4)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)
    progress.done(None, file=sys.stderr)


if __name__ == "__main__":
    main()

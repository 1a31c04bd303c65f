"""Simulation rate of sim_plant in-process (no middleware).

Prints internal steps per second, microseconds per step and the real-time
factor at the configured internal rate (default 5 kHz) for: the 6-joint
flexible PUMA in free space, the same in contact with a 1e6 N/m plane, the
rigid PUMA, and the single-joint rig.  Never asserts timing.

    .venv/bin/python bench/sim_rate.py [--seconds 2.0] [--period 0.002]

The in-graph half (through the node and DDS) belongs with sim_plant/node.py.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim_plant import (ContactEnvironment, Plane, Plant, PlantConfig,  # noqa: E402
                       SingleJointRig)


def _time(step, n_periods: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n_periods):
        step()
    return time.perf_counter() - t0


def _report(name: str, wall: float, sim_s: float, rate_hz: float) -> None:
    steps = sim_s * rate_hz
    print(f"{name:34s} {steps / wall:10.0f} steps/s {wall / steps * 1e6:7.1f} us/step "
          f"real-time factor {sim_s / wall:5.2f}x at {rate_hz / 1e3:g} kHz")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per case [s]")
    ap.add_argument("--period", type=float, default=0.002, help="control period [s]")
    ap.add_argument("--rate", type=float, default=5000.0, help="internal rate [Hz]")
    ap.add_argument("--profile", action="store_true", help="print where the time goes")
    args = ap.parse_args()
    n = int(round(args.seconds / args.period))

    plant = Plant(PlantConfig(rate_hz=args.rate))
    q0 = plant.config.robot.q_home
    u = plant.gravity_comp_voltage(q0)
    _report("flexible PUMA, free space", _time(lambda: plant.step_control_period(u, args.period), n),
            args.seconds, args.rate)

    tip = plant.tool_tip_position()
    env = ContactEnvironment([Plane(point=(0, 0, tip[2]), stiffness=1e6, damping=2e3)])
    touching = Plant(PlantConfig(rate_hz=args.rate, contact=env))
    jac = touching.contact_jacobian(q0)
    a = touching._arrays
    u_push = (touching.gravity_torque(q0) - jac.T @ np.array([0.0, 0.0, 10.0])) / (a.n * a.kmga)
    hits = []
    wall = _time(lambda: hits.append(touching.step_control_period(u_push, args.period).in_contact), n)
    _report("flexible PUMA, 1e6 N/m contact", wall, args.seconds, args.rate)
    print(f"{'':34s} (in contact {100 * np.mean(hits):.0f} % of periods)")

    rigid = Plant(PlantConfig(rate_hz=args.rate, rigid=True))
    _report("rigid PUMA, free space", _time(lambda: rigid.step_control_period(u, args.period), n),
            args.seconds, args.rate)

    rig = SingleJointRig(rate_hz=args.rate)
    _report("single-joint rig (Pfeffer)", _time(lambda: rig.step_control_period(1.0, args.period), n),
            args.seconds, args.rate)

    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        _time(lambda: plant.step_control_period(u, args.period), n // 4)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()

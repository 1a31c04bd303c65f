"""CPU time of Khatib's two levels: one servo step (opspace_controller.servo, eq. (47)) and one coefficient
update (opspace_controller.dynamics: J, A, Lambda, Jbar, B~, C~, g), PUMA 560, median and p99, beside
the 1993 MC3200 figures of Volpe & Khosla Fig. 3; then the dynamics_coefficients node as a process:
the coefficient rate it sustains when asked for 500 Hz and 1 kHz (realtime mode, a probe publishing
/joint_states at 1 kHz).  Prints a table, never asserts.  Targets (issue 11): servo step < 50 us and
coefficient update < 100 us at p50; >= 500 Hz as a process.  Figures on a loaded machine are loaded.

    .venv/bin/python bench/opspace_step.py [--n 2000] [--seconds 3]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from force_graph import dds_config, progress
from force_graph.clock import ns_to_stamp
from force_graph.launch import Graph
from force_graph.node import Node
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.servo import OpspaceServo, ServoConfig
from opspace_controller.task import TaskSelection, TaskGains
from robot_models import PUMA560_JOINTS, PUMA560_QN

MC3200_US = {"inverse dynamics": 714.0, "xfct (forward kinematics + Jacobian)": 1261.0, "fkj": 43.0}
"""Volpe & Khosla 1993 Fig. 3, Ironics MC3200 (68020 + 68881) routine times [us]."""


def _pct(x):
    x = np.asarray(x) * 1e6
    return float(np.median(x)), float(np.percentile(x, 99))


def in_process(n: int) -> dict:
    dyn = make_dynamics("puma560", "tool0", [0, 1, 2, 3, 4, 5], 0.02)
    servo = OpspaceServo(dyn, ServoConfig())
    servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    servo.set_force(0.0, np.array([0, 0, -10.0, 0, 0, 0]))
    rng = np.random.default_rng(0)
    qs = PUMA560_QN + rng.uniform(-0.1, 0.1, (n, 6))
    qds = rng.uniform(-0.5, 0.5, (n, 6))
    tc, ts = [], []
    c = dyn(qs[0], qds[0])
    f = np.array([0, 0, -9.0, 0, 0, 0])
    for k in range(n):
        t0 = time.perf_counter()
        c = dyn(qs[k], qds[k])
        t1 = time.perf_counter()
        servo.step(k * 0.005, qs[k], qds[k], c, 0.0, f, 0.0)
        t2 = time.perf_counter()
        tc.append(t1 - t0), ts.append(t2 - t1)
    return {"coefficient_update_us": _pct(tc), "servo_step_us": _pct(ts)}


def node_rate(rate: float, seconds: float, domain: int) -> float:
    got = []
    with Graph(domain, log=lambda n, l: None) as g, Node("bench_probe", domain_id=domain,
                                                         install_signal_handlers=False) as probe:
        probe.create_subscription("force_graph_msgs/msg/DynamicsCoefficients", "dynamics/coefficients",
                                  lambda m: got.append(time.monotonic()))
        pub = probe.create_publisher("sensor_msgs/msg/JointState", "joint_states")
        g.start("dynamics_coefficients", params={"rate": rate})
        g.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=30)
        k, t_end = 0, None
        names = list(PUMA560_JOINTS)
        start = time.monotonic()
        while t_end is None or time.monotonic() < t_end:
            m = pub.msg_type(name=names, position=(PUMA560_QN + 0.01 * np.sin(k * 1e-3)).tolist(), velocity=[0.0] * 6)
            ns_to_stamp(k * 1_000_000, m.header.stamp)
            pub.publish(m)
            k += 1
            probe.spin_once(0.001)
            if t_end is None and got:
                t_end = time.monotonic() + seconds
            if time.monotonic() - start > 30 + seconds:
                break
        lo = t_end - seconds if t_end else 0
        return len([x for x in got if x >= lo]) / seconds


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args(argv)
    bar = progress.Bar(3, "opspace step", "part")
    r = in_process(a.n)
    bar.update()
    progress.echo(f"{'routine':44s} {'p50 [us]':>10s} {'p99 [us]':>10s}   target / 1993 MC3200")
    progress.echo(f"{'coefficient update (J A Lambda Jbar B~ C~ g)':44s} {r['coefficient_update_us'][0]:10.1f} "
                  f"{r['coefficient_update_us'][1]:10.1f}   < 100 us p50")
    progress.echo(f"{'servo step (eq. 47, force + motion)':44s} {r['servo_step_us'][0]:10.1f} "
                  f"{r['servo_step_us'][1]:10.1f}   < 50 us p50")
    for k, v in MC3200_US.items():
        progress.echo(f"{'MC3200 ' + k:44s} {v:10.0f}")
    domain = dds_config.free_domain_id(150, 50)
    for rate in (500.0, 1000.0):
        achieved = node_rate(rate, a.seconds, domain)
        bar.update()
        progress.echo(f"dynamics_coefficients process asked for {rate:.0f} Hz: {achieved:.0f} Hz received")
    bar.close()
    progress.done(None, file=sys.stderr)


if __name__ == "__main__":
    main()

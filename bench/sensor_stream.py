"""Benchmark: Lord 15-50 stream and sgtoft() driver cost (Volpe & Khosla 1993, sec. 5.3, 5.5).

In-process figures (no middleware):
  1. the emulated schedule: set rate, transfers/s, inter-set jitter p50/p99,
     clumping (mean gap, clump length, duty) for the paper and modern presets;
  2. CPU time per set of SgtoftDriver.process (p50/p99) and of LordStream.acquire,
     against the paper's 60 us for sgtoft() on the MC3200 (Fig 3) and the 25 %
     of the 68020 spent servicing 3328 transfers/s (sec. 5.5);
  3. a wall-clock paced run: sets produced and converted in real time at
     416 Hz (sleep to each set's stamp), achieved rate and wake-up jitter.

Graph run (the ``force_sensor_driver`` node as its own process, over DDS):
  4. a probe plays sim_plant (/joint_states and /sim/wrench at 500 Hz) and
     consumes /ft_sensor/gauges and /ft_sensor/wrench: achieved set rate and
     transfers/s at the consumer, inter-arrival jitter p50/p99 (|interval - T|),
     wrench rate and age (arrival - acquisition stamp), and the node's CPU per
     set: inside its timer callback (thread CPU: emulation, sgtoft(), two
     publishes) and for the whole process (/proc, every thread, idle polling).

Figures are printed, never asserted. Rerun:
    .venv/bin/python bench/sensor_stream.py [--sets N] [--realtime S]     (from the repository root)
        [--graph S] [--domain ID]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from force_graph import progress
from force_sensor_driver import (LordStream, LordStreamConfig, LowPassConfig, SgtoftConfig,
                                 SgtoftDriver, schedule_stats, tool_weight_wrench)
from proc_stat import cpu_seconds  # noqa: E402 (bench/, the script's folder)

PAPER_SGTOFT_US = 60.0          # Fig 3, MC3200
PAPER_TRANSFER_US = 20.0 + 60.0  # sec. 5.5: ~20 us handler + 60 us overhead per value
PAPER_INTERRUPT_LOAD = 0.25     # sec. 5.5: "at least 25 %"


def schedule_rows(seconds: float):
    rows = []
    for name, cfg in (("paper 416 Hz", LordStreamConfig()),
                      ("modern 1 kHz", LordStreamConfig.modern(1000.0)),
                      ("modern 7 kHz", LordStreamConfig.modern(7000.0))):
        stream = LordStream(cfg)
        sets = []
        while stream.next_stamp() < seconds:
            sets.append(stream.acquire(np.zeros(6)))
        st = schedule_stats(np.array([s.stamp_s for s in sets]),
                            np.array([s.transfer_times_s for s in sets]), cfg.period_s)
        rows.append((name, cfg, st))
    return rows


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def cpu_per_set(n_sets: int, order: int):
    """p50/p99 wall time (us) of acquire and process over n_sets, single thread."""
    stream = LordStream(LordStreamConfig(seed=1))
    drv = SgtoftDriver(SgtoftConfig.from_calibration(
        stream.calibration, tare_sets=32,
        lowpass=LowPassConfig(order=order, cutoff_hz=30.0)))
    r = _rot_x(0.3)
    while drv.taring:
        drv.process_set(stream.acquire(tool_weight_wrench(r)), r_world_sensor=r)
    r_out, p_out = _rot_x(-0.1), np.array([0.0, 0.0, 0.12])
    t_acq = np.empty(n_sets)
    t_drv = np.empty(n_sets)
    for k in range(n_sets):
        rk = _rot_x(0.3 + 1e-4 * k)
        w = tool_weight_wrench(rk)
        t0 = time.perf_counter_ns()
        s = stream.acquire(w)
        t1 = time.perf_counter_ns()
        res = drv.process_set(s, r_world_sensor=rk, r_out_sensor=r_out, p_out_sensor=p_out)
        t2 = time.perf_counter_ns()
        t_acq[k], t_drv[k] = (t1 - t0) * 1e-3, (t2 - t1) * 1e-3
        if not res.valid:
            raise RuntimeError(f"unexpected invalid set: {res.flags}")
    return (np.percentile(t_acq, [50, 99]), np.percentile(t_drv, [50, 99]), drv.lag_s)


def paced_run(seconds: float):
    """Produce and convert sets in real time; returns (rate, wake p50/p99, interval p50/p99)."""
    cfg = LordStreamConfig(seed=2)
    t0 = time.monotonic() + 0.01
    stream = LordStream(cfg, t0_s=t0)
    drv = SgtoftDriver(SgtoftConfig.from_calibration(stream.calibration, compensate_tool=False))
    wakes, late = [], []
    while stream.next_stamp() < t0 + seconds:
        due = stream.next_stamp()
        delay = due - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)
        now = time.monotonic()
        drv.process_set(stream.acquire(np.zeros(6)))
        wakes.append(now)
        late.append(now - due)
    wakes = np.array(wakes)
    dev = np.abs(np.diff(wakes) - cfg.period_s)
    rate = (wakes.size - 1) / (wakes[-1] - wakes[0])
    return (rate, np.percentile(late, [50, 99]), np.percentile(dev, [50, 99]), wakes.size)


GRAPH_CASES = (("lord1993 416 Hz, all", dict(preset="lord1993", decimation="all")),
               ("lord1993 416 Hz, 300hz", dict(preset="lord1993", decimation="300hz")),
               ("modern 1 kHz, all", dict(preset="modern", set_rate=1000.0, decimation="all")),
               ("modern 2 kHz, all", dict(preset="modern", set_rate=2000.0, decimation="all")))


def graph_run(seconds: float, domain_id: int, params: dict) -> dict:
    """Run the node process for ``seconds`` of steady state; figures at the consumer."""
    import os
    from force_graph import dds_config, qos
    from force_graph.clock import ns_to_stamp, stamp_to_ns
    from force_graph.launch import Graph
    from robot_models import puma560
    from robot_models.wrist_frames import WristFrames
    from force_graph.node import Node

    os.environ[dds_config.ENV_DOMAIN] = str(domain_id)
    wrist = WristFrames(puma560(with_motor_inertia=False))
    q = np.array([0.0, -0.6, 0.9, 0.0, 0.5, 0.0])
    r, _ = wrist.sensor_pose(q)
    truth = tool_weight_wrench(r, gravity_world=wrist.gravity).tolist()
    gauges, wrenches, diags = [], [], []
    with Graph(domain_id, log=lambda name, line: None) as graph, \
            Node("bench_probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        js = probe.create_publisher("sensor_msgs/msg/JointState", "/joint_states")
        wp = probe.create_publisher("geometry_msgs/msg/WrenchStamped", "/sim/wrench")

        def plant_tick():
            js.publish(js.msg_type(name=list(wrist.joint_names), position=q.tolist()))
            msg = wp.msg_type()
            ns_to_stamp(time.time_ns(), msg.header.stamp)
            msg.header.frame_id = "ft_sensor"
            f, t = msg.wrench.force, msg.wrench.torque
            f.x, f.y, f.z, t.x, t.y, t.z = truth
            wp.publish(msg)
        probe.create_timer(0.002, plant_tick)
        for topic, store in (("/ft_sensor/gauges", gauges), ("/ft_sensor/wrench", wrenches)):
            probe.create_subscription("force_graph_msgs/msg/StrainGauges" if "gauges" in topic else
                                      "geometry_msgs/msg/WrenchStamped", topic,
                                      lambda m, s=store: s.append((time.time_ns(), stamp_to_ns(m.header.stamp))),
                                      qos.SENSOR_DATA, inline=True)
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", diags.append)
        proc = graph.start("force_sensor_driver", params={"diagnostics_period": 0.5, **params})
        probe.spin(until=lambda: len(wrenches) > 50 or not proc.alive, timeout=30.0)
        if not wrenches:
            raise RuntimeError("node produced no wrench:\n" + proc.output())
        g0, w0, c0, t0 = len(gauges), len(wrenches), cpu_seconds(proc.popen.pid), time.time_ns()
        probe.spin(timeout=seconds)
        g1, w1, c1, t1 = len(gauges), len(wrenches), cpu_seconds(proc.popen.pid), time.time_ns()
        probe.spin(until=lambda: len(diags) > 0 and time.time_ns() - t1 > 0.6e9, timeout=2.0)
        values = {kv.key: kv.value for st in diags[-1].status if st.name == "/force_sensor_driver"
                  for kv in st.values}
    wall = (t1 - t0) * 1e-9
    arrivals = np.array([a for a, _ in gauges[g0:g1]]) * 1e-9
    stamps = np.array([s for _, s in gauges[g0:g1]]) * 1e-9
    period = 1.0 / float(values.get("set_rate_hz", "416"))
    dev = np.abs(np.diff(arrivals) - period)
    age = np.array([a - s for a, s in wrenches[w0:w1]]) * 1e-9
    n = g1 - g0
    return dict(rate=n / wall, stamp_rate=(n - 1) / (stamps[-1] - stamps[0]), transfers=8 * n / wall,
                jit=np.percentile(dev, [50, 99]), wrench_rate=(w1 - w0) / wall,
                age=np.percentile(age, [50, 99]), cpu_tick_us=float(values.get("cpu_per_set_us", "nan")),
                cpu_proc_us=(c1 - c0) / max(n, 1) * 1e6, load=(c1 - c0) / wall,
                overruns=values.get("timer0.overruns", "?"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=20000, help="sets timed for CPU cost")
    ap.add_argument("--sim-seconds", type=float, default=5.0, help="emulated schedule span, s")
    ap.add_argument("--realtime", type=float, default=2.0, help="paced wall-clock run, s (0: skip)")
    ap.add_argument("--graph", type=float, default=5.0, help="steady-state span per node-process case, s (0: skip)")
    ap.add_argument("--domain", type=int, default=187, help="private DDS domain id for the graph run")
    args = ap.parse_args(argv)
    bar = progress.Bar(3 + (args.realtime > 0.0) + (len(GRAPH_CASES) if args.graph > 0.0 else 0), "sensor stream",
                       "part")

    progress.echo("== emulated schedule (%.1f s of sensor clock) ==" % args.sim_seconds)
    progress.echo(f"{'preset':<14}{'sets/s':>10}{'transfers/s':>13}{'jit p50 us':>12}{'jit p99 us':>12}"
                  f"{'gap us':>9}{'clump us':>10}{'duty':>7}")
    for name, cfg, st in schedule_rows(args.sim_seconds):
        progress.echo(f"{name:<14}{st.set_rate_hz:>10.2f}{st.transfers_per_s:>13.1f}"
                      f"{st.jitter_p50_s * 1e6:>12.3f}{st.jitter_p99_s * 1e6:>12.3f}"
                      f"{st.mean_gap_s * 1e6:>9.1f}{st.mean_clump_s * 1e6:>10.1f}{st.duty:>7.2f}")
    progress.echo("paper (Figs 5-6, sec. 5.5): 416 sets/s, 3328 transfers/s, gap A+B+C+D = 120-245 us")
    bar.update()

    progress.echo("\n== CPU per set, %d sets, this machine, one thread ==" % args.sets)
    progress.echo(f"{'routine':<34}{'p50 us':>9}{'p99 us':>9}{'load @416Hz':>13}{'load @7kHz':>12}")
    for order in (0, 2):
        acq, drv, lag = cpu_per_set(args.sets, order)
        bar.update()
        label = f"SgtoftDriver.process (filter {order})"
        progress.echo(f"{label:<34}{drv[0]:>9.1f}{drv[1]:>9.1f}{drv[0] * 416e-6:>12.2%}"
                      f"{drv[0] * 7000e-6:>12.2%}")
        if order == 0:
            progress.echo(f"{'LordStream.acquire (emulator)':<34}{acq[0]:>9.1f}{acq[1]:>9.1f}"
                          f"{acq[0] * 416e-6:>12.2%}{acq[0] * 7000e-6:>12.2%}")
        else:
            progress.echo(f"  (2nd-order 30 Hz low-pass adds a DC lag of {lag * 1e3:.2f} ms)")
    progress.echo(f"{'paper sgtoft() on MC3200 (Fig 3)':<34}{PAPER_SGTOFT_US:>9.1f}{'':>9}"
                  f"{PAPER_SGTOFT_US * 416e-6:>12.2%}")
    progress.echo(f"{'paper interrupts on 68020 (5.5)':<34}{PAPER_TRANSFER_US:>9.1f}{'/xfer':>9}"
                  f"{PAPER_TRANSFER_US * 3328e-6:>12.2%}   (paper: 'at least {PAPER_INTERRUPT_LOAD:.0%}')")

    if args.realtime > 0.0:
        rate, late, dev, n = paced_run(args.realtime)
        bar.update()
        progress.echo("\n== paced wall-clock run, %.1f s, %d sets ==" % (args.realtime, n))
        progress.echo(f"achieved set rate     {rate:10.2f} Hz   (target 416)")
        progress.echo(f"wake-up lateness      p50 {late[0] * 1e6:8.1f} us   p99 {late[1] * 1e6:8.1f} us")
        progress.echo(f"inter-set jitter      p50 {dev[0] * 1e6:8.1f} us   p99 {dev[1] * 1e6:8.1f} us")

    if args.graph > 0.0:
        progress.echo("\n== graph run: force_sensor_driver process over DDS, %.1f s per case ==" % args.graph)
        progress.echo(f"{'case':<22}{'sets/s':>8}{'stamp/s':>9}{'xfer/s':>8}{'jit p50':>9}{'jit p99':>9}"
                      f"{'wrench/s':>9}{'age p50':>9}{'age p99':>9}{'cpu/set':>9}{'proc/set':>9}{'load':>6}")
        progress.echo(f"{'':<22}{'':>8}{'':>9}{'':>8}{'us':>9}{'us':>9}{'':>9}{'ms':>9}{'ms':>9}{'us':>9}{'us':>9}{'':>6}")
        for label, params in GRAPH_CASES:
            r = graph_run(args.graph, args.domain, params)
            bar.update()
            progress.echo(f"{label:<22}{r['rate']:>8.1f}{r['stamp_rate']:>9.1f}{r['transfers']:>8.0f}"
                          f"{r['jit'][0] * 1e6:>9.0f}{r['jit'][1] * 1e6:>9.0f}{r['wrench_rate']:>9.1f}"
                          f"{r['age'][0] * 1e3:>9.2f}{r['age'][1] * 1e3:>9.2f}{r['cpu_tick_us']:>9.1f}"
                          f"{r['cpu_proc_us']:>9.1f}{r['load']:>6.0%}")
        progress.echo(f"paper: 416 sets/s, 3328 transfers/s, sgtoft() {PAPER_SGTOFT_US:.0f} us/set on the MC3200, "
                      f"interrupt load >= {PAPER_INTERRUPT_LOAD:.0%} of the 68020")
        progress.echo("cpu/set: node timer callback (thread CPU); proc/set and load: the whole node process")

    bar.close()
    progress.echo("\nrerun (from the repository root): .venv/bin/python bench/sensor_stream.py "
                  + " ".join(sys.argv[1:]))
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

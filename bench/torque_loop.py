"""The torque loop in the running graph, realtime mode: sim_plant + torque_servo + commander processes.

For each scheduling of the loop (normal, or SCHED_FIFO as ``fgraph up``) and control rate (500 Hz,
1 kHz, 2 kHz) starts sim_plant (rig_free, realtime, that control period), torque_servo (realtime,
redesign for that rate) and the square-wave commander (answers each /joint_states), lets it
settle, measures for ``--seconds`` and prints:

- from torque_servo's /diagnostics: achieved rate, timer jitter p50/p99, overruns, and its
  sensor-to-command latency (sensor sample written by sim_plant -> ActuatorCommand written,
  DDS source time stamps);
- from a probe in this process: end-to-end latency (probe receives the sensor sample with stamp s
  -> probe receives the ActuatorCommand stamped s), the share of plant periods answered;
- from sim_plant's /diagnostics: real-time factor, deadline misses (``late_command_periods``) and
  stale-command (zero-volt) periods.

Never asserts timing.  Domain $ROS_DOMAIN_ID, else 150 + pid % 50.

    .venv/bin/python bench/torque_loop.py [--seconds 5] [--rates 500 1000 2000]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np


from force_graph import dds_config, progress  # noqa: E402
from force_graph_bringup.up import REALTIME  # noqa: E402
from force_graph.clock import stamp_to_ns  # noqa: E402
from force_graph.launch import Graph  # noqa: E402
from force_graph.node import Node  # noqa: E402
from force_graph_bringup.commanders import commander_argv  # noqa: E402


TRIGGERS = {
    # realtime mode: the servo answers each torque-sensor sample as it arrives, on the normal scheduler
    "normal": {"mode": "realtime"},
    # the same with the SCHED_FIFO priorities `fgraph up` gives the torque loop (plant and servo)
    "fifo": {"mode": "realtime", "realtime_priority": REALTIME["torque_servo"]["realtime_priority"]},
}


def measure(domain: int, rate: float, seconds: float, settle: float = 1.5, trigger: str = "normal",
            sensor_timeout: float = 0.0) -> dict:
    period = 1.0 / rate
    with Graph(domain, log=lambda name, line: None) as g, \
            Node("bench_probe", domain_id=domain, install_signal_handlers=False) as probe:
        diag, raw_t, cmd_t = {}, {}, {}
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.update(
            {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}))
        probe.create_subscription("force_graph_msgs/msg/TorqueSensorVoltages", "/joint_torque_sensors/raw",
                                  lambda m: raw_t.setdefault(stamp_to_ns(m.header.stamp), time.monotonic()),
                                  inline=True)
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command",
                                  lambda m: cmd_t.setdefault(stamp_to_ns(m.header.stamp), time.monotonic()),
                                  inline=True)
        g.start("torque_servo", params={**TRIGGERS[trigger], "rate": rate, "diagnostics_period": 1.0,
                                        "sensor_timeout": sensor_timeout})
        g.start_command(commander_argv("/", {"control_period": period}), "commander")
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=1, timeout=30)
        prio = {"realtime_priority": REALTIME["sim_plant"]["realtime_priority"]} if trigger == "fifo" else {}
        g.start("sim_plant", params={"mode": "realtime", "robot": "rig_free", "control_period": period, **prio,
                                     "rate_hz": 5000.0 if rate <= 1000 else 10000.0, "diagnostics_period": 1.0})
        probe.spin(until=lambda: len(raw_t) > 10, timeout=30)
        g.check_alive()
        probe.spin(timeout=settle)
        probe.spin(until=lambda: "/torque_servo" in diag, timeout=3)
        trips0 = int(diag.get("/torque_servo", {}).get("watchdog_trips", 0))
        diag.clear()
        t0_stamps, t0 = set(raw_t), time.monotonic()
        probe.spin(timeout=seconds)
        probe.spin(until=lambda: "/torque_servo" in diag and "/sim_plant" in diag, timeout=3)
        trips_per_s = (int(diag["/torque_servo"].get("watchdog_trips", 0)) - trips0) / (time.monotonic() - t0)
        g.check_alive()
    window = sorted(s for s in raw_t if s not in t0_stamps)
    lat = np.array([cmd_t[s] - raw_t[s] for s in window if s in cmd_t])
    ds, dp = diag.get("/torque_servo", {}), diag.get("/sim_plant", {})
    return {"rate_hz": rate, "servo": ds, "plant": dp, "answered": lat.size / max(len(window), 1),
            "trips_per_s": trips_per_s,
            "e2e_p50_s": float(np.percentile(lat, 50)) if lat.size else float("nan"),
            "e2e_p99_s": float(np.percentile(lat, 99)) if lat.size else float("nan")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="measurement window per rate [s]")
    ap.add_argument("--rates", type=float, nargs="+", default=[500.0, 1000.0, 2000.0], help="control rates [Hz]")
    ap.add_argument("--triggers", nargs="+", choices=sorted(TRIGGERS), default=["normal", "fifo"],
                    help="scheduling of the torque loop: normal, or SCHED_FIFO as fgraph up runs it")
    ap.add_argument("--sensor-timeout", type=float, default=0.0,
                    help="torque_servo sensor_timeout [s] (0: its default, 10 periods and at least 10 ms)")
    args = ap.parse_args()
    domain = dds_config.free_domain_id(150, 50)
    print(f"command: {' '.join([Path(sys.executable).name, *sys.argv])}  (domain {domain}, {os.cpu_count()} cores)")
    head = (f"{'trigger':>7} {'rate':>6} {'achieved':>9} {'jit p50':>8} {'jit p99':>8} {'overruns':>8} {'lat p50':>8} "
            f"{'lat p99':>8} {'e2e p50':>8} {'e2e p99':>8} {'answered':>8} {'late':>6} "
            f"{'plant RTF':>9} {'stale':>6} {'trips/s':>7}")
    rows = []
    bar = progress.Bar(len(args.triggers) * len(args.rates), "torque loop", "run")
    for trigger in args.triggers:
      for rate in args.rates:
        r = measure(domain, rate, args.seconds, trigger=trigger, sensor_timeout=args.sensor_timeout)
        s, p = r["servo"], r["plant"]
        ms = lambda key: f"{float(s.get(key, 'nan')) * 1e3:8.3f}"
        rows.append(f"{trigger:>7} {rate:6.0f} {float(s.get('rate_achieved_hz', 'nan')):9.1f} {ms('jitter_p50_s')} "
                    f"{ms('jitter_p99_s')} {s.get('overruns', '?'):>8} {ms('latency_p50_s')} {ms('latency_p99_s')} "
                    f"{r['e2e_p50_s'] * 1e3:8.3f} {r['e2e_p99_s'] * 1e3:8.3f} {r['answered']:8.1%} "
                    f"{p.get('late_command_periods', '?'):>6} "
                    f"{float(p.get('real_time_factor', 'nan')):9.3f} {p.get('stale_command_periods', '?'):>6} "
                    f"{r['trips_per_s']:7.2f}")
        bar.update()
        progress.echo(rows[-1] if len(rows) > 1 else head + "\n" + rows[-1], flush=True)
    bar.close()
    print("times in ms; lat = servo's sensor-sample-written -> command-written (DDS source stamps); "
          "e2e = probe receives sample -> probe receives its command; late (plant periods without the answer "
          "to their own state) and stale are counts since start; "
          "trips/s = torque_servo watchdog trips per second in the window")
    progress.done(None, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

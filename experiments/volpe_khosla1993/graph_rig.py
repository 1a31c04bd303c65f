"""The Volpe & Khosla 1993 comparison through the whole graph: every node its own process, lockstep.

    sim_plant (flexible PUMA 560, 1e4 N/m plane 5 mm below the tool) --> force_sensor_driver (Lord 15-50,
    416 Hz, ~0.1 N noise, decimated 3 of 4 as in sec. 6.2) --> opspace_controller (250 Hz, the strategy
    of TaskSpec.strategy) <-- dynamics_coefficients (125 Hz); opspace_controller --> torque_servo (500 Hz)
    --> sim_plant

The probe (this process) publishes the TaskSpec (z force-controlled, the 2 N / 1 N switch of sec. 6.4)
and 10 N at once; the arm approaches at ``approach_speed``.  Once /sim/contact reports the first
contact at t_c, the force profile ``profile(t - t_c)`` is published ahead of time, every 10 ms,
stamped with the plant time it takes effect at (the controller's ``scheduled_commands``): the run is
deterministic.  The controller never sees the plant: only the probe reads /sim/contact.

Rates: the paper ran its strategies at 300 Hz; our lockstep grid needs a divisor of the 500 Hz plant
period, so the controller runs at 250 Hz (the closest) and the coefficients at 125 Hz.
"""
from __future__ import annotations

import signal
import time

import numpy as np

from experiments.khatib1987.graph_run import PUMA_JOINTS, Q_PRESS, task_spec_msg, tip_height
from force_graph import dds_config
from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import Graph
from force_graph.node import Node

PLANT_HZ, SERVO_HZ, COEFF_HZ = 500.0, 250.0, 125.0
"""Torque servo / plant, opspace_controller and dynamics_coefficients rates [Hz]."""
GAP = 0.005
"""Plane this far below the tool tip at the start posture [m]."""
COMMAND_STEP = 0.01
"""Spacing of the published force commands [s] (ramp and sine)."""
LEAD = 0.2
"""Commands are published this far [s of plant time] ahead of the latest state."""


def run(strategy: int, profile, duration: float, approach_speed: float, gains: dict | None = None,
        controller: dict | None = None, domain_id: int | None = None, seed: int = 0, timeout: float = 300.0,
        progress=None, log=None) -> dict:
    """One run of ``duration`` s of plant time after the first contact; returns the trace dict of
    ``comparison.tracking_metrics`` (t, f_true, f_cmd, f_meas [N, positive = pushing], first_contact_t,
    contact_losses, diverged, phase) plus 'info'.  profile(tc) -> commanded push [N] (tc None: before
    contact); gains: task_spec_msg keywords (kf_p, kf_i, kv_f, ...); controller: node parameters."""
    domain = domain_id if domain_id is not None else dds_config.free_domain_id(60, 40)
    period_ns = int(round(1e9 / PLANT_HZ))
    st, ct, lines = {}, {}, []
    t0 = time.monotonic()
    def record(name, line):
        lines.append(f"[{name}] {line}")
        if log:
            log(name, line)
    with Graph(domain, log=record) as g, \
            Node("vk_probe", domain_id=domain, install_signal_handlers=False) as probe:
        probe.create_subscription("force_graph_msgs/msg/OpspaceState", "opspace/state",
                                  lambda m: st.__setitem__(stamp_to_ns(m.header.stamp), m), qos.DEFAULT)
        probe.create_subscription("force_graph_msgs/msg/ContactState", "sim/contact",
                                  lambda m: ct.__setitem__(stamp_to_ns(m.header.stamp), m), qos.DEFAULT)
        pub_task = probe.create_publisher("force_graph_msgs/msg/TaskSpec", "opspace/task_spec", qos.LATCHED)
        pub_f = probe.create_publisher("geometry_msgs/msg/WrenchStamped", "opspace/force_command", qos.COMMANDS)
        sim = {"use_sim_time": True}
        g.start("torque_servo", params={"mode": "lockstep", "robot": "puma560", "joints": PUMA_JOINTS,
                                        "preset": "redesigned", "rate": PLANT_HZ, "lockstep_command_wait": 10.0})
        g.start("force_sensor_driver", params={**sim, "decimation": "300hz", "seed": seed})
        g.start("dynamics_coefficients", params={**sim, "mode": "lockstep", "rate": COEFF_HZ})
        cp = {**sim, "mode": "lockstep", "rate": SERVO_HZ, "coefficients_rate": COEFF_HZ, "lockstep_wait": 10.0,
              "scheduled_commands": True, "coefficients_max_age": 3.0 / COEFF_HZ, "strategy": int(strategy),
              "approach_speed": float(approach_speed), "blend_time": 0.005,
              "lockstep_wrench_delay": 0.010}     # the 3-of-4 decimation leaves 4.8 ms gaps (6 ms would stall)
        cp.update(controller or {})
        g.start("opspace_controller", params=cp)
        for topic in ("/joint_torque_command", "/dynamics/coefficients", "/ft_sensor/wrench", "/opspace/task_spec",
                      "/opspace/force_command"):
            g.wait_for_topic(topic, publishers=1, subscribers=1, timeout=60)
        pub_task.publish(task_spec_msg(probe, strategy=strategy, switch=(2.0, 1.0), **(gains or {})))

        def force(ts: float, push: float) -> None:
            w = pub_f.msg_type()
            w.header.frame_id = "base_link"
            ns_to_stamp(int(round(ts * 1e9)), w.header.stamp)
            w.wrench.force.z = -float(push)                        # the tool pushes down: -z
            pub_f.publish(w)
        force(0.0, profile(None))
        g.wait_for_topic("/sim/wrench", publishers=0, subscribers=1, timeout=60)
        plant = g.start("sim_plant", params={"mode": "lockstep", "robot": "puma560", "control_period": 1 / PLANT_HZ,
                                             "contact.enabled": True, "contact.height": tip_height(Q_PRESS) - GAP,
                                             "contact.stiffness": 1e4, "lockstep_timeout": 20.0, "seed": seed,
                                             "q0": Q_PRESS.tolist()})
        tc, sent_until, end_ns = None, None, None
        deadline = time.monotonic() + timeout
        while end_ns is None or max(st, default=0) < end_ns:
            g.check_alive()
            if time.monotonic() > deadline:
                raise TimeoutError(f"graph run incomplete after {timeout} s: {len(st)} states")
            if tc is None:
                touching = [k for k in sorted(ct) if ct[k].in_contact]
                if touching:
                    tc = touching[0] * 1e-9
                    sent_until = tc + COMMAND_STEP
                    end_ns = int(round((tc + duration) / (period_ns * 1e-9))) * period_ns
                elif max(st, default=0) * 1e-9 > 3.0:
                    raise RuntimeError("no contact within 3 s of plant time")
            if tc is not None:
                t_now = max(st, default=0) * 1e-9
                while sent_until <= min(t_now + LEAD, tc + duration):
                    force(sent_until, profile(sent_until - tc))
                    sent_until += COMMAND_STEP
                if progress:
                    progress(min(1.0, (t_now - tc) / duration))
            probe.spin_once(0.02)
        plant.signal(signal.SIGINT)
        g.stop(plant)
    keys = sorted(k for k in st if k <= end_ns)
    ck = sorted(k for k in ct if k <= end_ns)
    contact = np.array([bool(ct[k].in_contact) for k in ck])
    first = int(np.argmax(contact)) if contact.any() else None
    losses = int(np.sum(np.diff(contact[first:].astype(int)) == -1)) if first is not None else 0
    # the true force at the controller's samples (the plant's stamps include every controller stamp)
    f_true = np.array([ct[k].normal_force if k in ct else np.nan for k in keys])
    f_meas = -np.array([st[k].wrench_measured.force.z for k in keys])
    f_cmd = -np.array([st[k].force_command.force.z for k in keys])
    diverged = bool(np.any(~np.isfinite(f_meas)) or np.nanmax(np.abs(f_true), initial=0.0) > 500.0)
    return {"t": np.array(keys) * 1e-9, "f_true": f_true, "f_cmd": f_cmd, "f_meas": f_meas,
            "phase": np.array([st[k].phase for k in keys]), "strategy": np.array([st[k].strategy for k in keys]),
            "first_contact_t": tc, "contact_losses": losses,
            "diverged": diverged, "t_plant": np.array(ck) * 1e-9,
            "f_true_plant": np.array([ct[k].normal_force for k in ck]),
            "info": {"wall_s": time.monotonic() - t0, "states": len(keys),
                     "warnings": [x for x in lines if "WARN" in x or "ERROR" in x or "Traceback" in x][:30]}}

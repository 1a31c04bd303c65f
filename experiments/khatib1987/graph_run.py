"""The whole force-control graph in lockstep, as separate processes (Khatib 1987 two-level architecture).

    sim_plant (flexible PUMA, contact plane) --joint_states, torque sensors, /sim/wrench, /clock-->
    force_sensor_driver (Lord 15-50, 416 Hz, sim time) --/ft_sensor/wrench--> opspace_controller
    dynamics_coefficients (lockstep, 100 Hz grid) --/dynamics/coefficients--> opspace_controller
    opspace_controller (lockstep, 200 Hz grid) --/joint_torque_command--> torque_servo (500 Hz) --> sim_plant

The probe of this process publishes the TaskSpec (latched) and the force commands -- stamped with
the plant time they take effect at, applied by the controller at that stamp
(``scheduled_commands``) -- and records /opspace/state and /sim/contact by stamp.
"""
from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field

import numpy as np

from force_graph import progress, qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import Graph
from force_graph.node import Node
from robot_models import PUMA560_JOINTS, PUMA560_Q_TOOL_DOWN

PERIOD = 0.002
"""Plant control period [s] (500 Hz, the torque servo's)."""
PUMA_JOINTS = list(PUMA560_JOINTS)
"""The PUMA's joint names as a parameter value (a list: YAML has no tuple)."""
Q_PRESS = PUMA560_Q_TOOL_DOWN.copy()
"""Pressing posture [rad] (robot data): Corke's qn with the wrist bent the other way, so the tool (tool0 z) points
straight down and the contact force passes through the wrist centre (no moment on joint 5; a press with
the tool horizontal, which loads joint 5 through the tool's lever, settles too since issue 31, see
docs/experiments/khatib1987.md)."""
COMMAND_LEAD_S = 0.5
"""A command is published this much plant time before its stamp [s]: the controller schedules it and
applies it exactly at the stamp.  One that arrives after the controller passed its stamp is applied on
arrival -- when depends on the machine's speed (a 20 ms lead was too short for the demo on a quiet
machine; 50 ms here let a loaded suite run apply a square-wave step late: 66 % steady error)."""
SURFACE_GAP = 0.005
"""Plane placed this far below the tool tip at q_home [m]."""


def tip_height(q=None) -> float:
    """z [m] of tool0 at q (robot data, Pinocchio)."""
    from opspace_controller.coeff_msg import make_dynamics

    d = make_dynamics("puma560", "tool0", [0, 1, 2], 0.02)
    import pinocchio as pin
    pin.framesForwardKinematics(d.model, d.data, np.asarray(Q_PRESS if q is None else q, dtype=float))
    return float(d.data.oMf[d.frame_id].translation[2])


@dataclass
class GraphRun:
    """One run's records by plant time."""

    t: np.ndarray
    f_meas: np.ndarray            # measured force the tool exerts, base z [N] (/opspace/state)
    f_cmd: np.ndarray             # force reference in use, base z [N]
    f_true: np.ndarray            # ground-truth normal force [N] (/sim/contact)
    in_contact: np.ndarray
    phase: np.ndarray
    x: np.ndarray                 # tool0 position [m]
    coeff_age: np.ndarray
    holding: np.ndarray
    t_plant: np.ndarray = None    # every plant sample [s]
    f_true_plant: np.ndarray = None  # ground-truth normal force at every plant sample [N]
    contact_plant: np.ndarray = None
    info: dict = field(default_factory=dict)


def task_spec_msg(probe: Node, z_force: bool = True, kf_p=1.0, kf_i=30.0, kv_f=80.0, kp=400.0, kv=40.0,
                  strategy: int = 0, switch=(0.0, 0.0)):
    """TaskSpec: base_link axes, z force-controlled (Omega~ = e_z e_z^T), the rest motion-controlled.
    strategy: TaskSpec.STRATEGY_*; switch: (on, off) hybrid switching thresholds [N] ((0, 0): Khatib's
    unidirectional contact at the controller's contact_force; Volpe & Khosla: (2, 1))."""
    cls = probe_msg("force_graph_msgs/msg/TaskSpec")
    m = cls()
    m.header.frame_id = "base_link"
    m.s_f = np.eye(3).ravel().tolist()
    m.s_tau = np.eye(3).ravel().tolist()
    m.sigma_f = [True, True, not z_force]
    m.sigma_tau = [True, True, True]
    m.strategy = int(strategy)
    m.kp, m.kv = [float(kp)] * 6, [float(kv)] * 6
    m.kf_p, m.kf_i, m.kv_f = [float(kf_p)] * 6, [float(kf_i)] * 6, [float(kv_f)] * 6
    m.switch_on_force, m.switch_off_force = (float(v) for v in switch)
    return m


def probe_msg(t: str):
    from force_graph import msgs
    return msgs.get(t)


def run(force_schedule, duration: float, domain_id: int | None = None, servo_rate: float = 200.0,
        coeff_rate: float = 100.0, torque_rate: float = 500.0, stiffness: float = 1e4, controller: dict | None = None,
        task: dict | None = None, gap: float = SURFACE_GAP, timeout: float = 300.0, log=None) -> GraphRun:
    """Run the whole graph for ``duration`` s of plant time.  force_schedule: [(t [s], f_z [N])] force
    commands (base z, the tool's push on the surface; negative = down)."""
    domain = domain_id if domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "77"))
    period = 1.0 / torque_rate
    n = int(round(duration / period))
    lines = []
    sink = log or (lambda name, line: None)

    def record(name, line):
        lines.append(f"[{name}] {line}")
        sink(name, line)
    st, ct = {}, {}
    t0 = time.monotonic()
    with Graph(domain, log=record) as g, Node("khatib_probe", domain_id=domain, install_signal_handlers=False) as probe:
        probe.create_subscription("force_graph_msgs/msg/OpspaceState", "opspace/state",
                                  lambda m: st.__setitem__(stamp_to_ns(m.header.stamp), m), qos.DEFAULT)
        probe.create_subscription("force_graph_msgs/msg/ContactState", "sim/contact",
                                  lambda m: ct.__setitem__(stamp_to_ns(m.header.stamp), m), qos.DEFAULT)
        pub_task = probe.create_publisher("force_graph_msgs/msg/TaskSpec", "opspace/task_spec", qos.LATCHED)
        pub_f = probe.create_publisher("geometry_msgs/msg/WrenchStamped", "opspace/force_command", qos.DEFAULT)
        probe.spin_once(0.0)
        sim = {"use_sim_time": True}
        g.start("torque_servo", params={"mode": "lockstep", "robot": "puma560", "joints": PUMA_JOINTS,
                                        "preset": "redesigned", "rate": torque_rate, "lockstep_command_wait": 10.0})
        g.start("force_sensor_driver", params={**sim})
        g.start("dynamics_coefficients", params={**sim, "mode": "lockstep", "rate": coeff_rate})
        cp = {**sim, "mode": "lockstep", "rate": servo_rate, "coefficients_rate": coeff_rate, "lockstep_wait": 10.0,
              "scheduled_commands": True, "coefficients_max_age": max(0.05, 3.0 / coeff_rate)}
        cp.update(controller or {})
        g.start("opspace_controller", params=cp)
        g.wait_for_topic("/joint_torque_command", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/ft_sensor/wrench", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/opspace/task_spec", publishers=1, subscribers=1, timeout=60)
        g.wait_for_topic("/opspace/force_command", publishers=1, subscribers=1, timeout=60)
        pub_task.publish(task_spec_msg(probe, **(task or {})))
        g.wait_for_topic("/sim/wrench", publishers=0, subscribers=1, timeout=60)
        height = tip_height() - gap
        plant = g.start("sim_plant", params={"mode": "lockstep", "robot": "puma560", "control_period": period,
                                             "contact.enabled": True, "contact.height": height,
                                             "contact.stiffness": stiffness, "lockstep_timeout": 20.0, "seed": 0,
                                             "q0": Q_PRESS.tolist()})
        sent = 0
        deadline = time.monotonic() + timeout
        t_loop = time.monotonic()
        with progress.Bar(n * period, "whole graph, plant time", "s", precision=2) as bar:
            while len([k for k in st if k <= n * int(period * 1e9)]) < int(duration * servo_rate) or \
                    max(st, default=0) < (n - 1) * int(period * 1e9):
                g.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"graph run incomplete after {timeout} s: {len(st)} states")
                # publish the commands of the next COMMAND_LEAD_S ahead (stamped: applied at their stamp)
                t_now = max(st, default=0) * 1e-9
                while sent < len(force_schedule) and force_schedule[sent][0] <= t_now + COMMAND_LEAD_S:
                    ts, fz = force_schedule[sent]
                    w = pub_f.msg_type()
                    w.header.frame_id = "base_link"
                    ns_to_stamp(int(round(ts * 1e9)), w.header.stamp)
                    w.wrench.force.z = float(fz)
                    pub_f.publish(w)
                    sent += 1
                probe.spin_once(0.02)
                bar.set(t_now)
        loop_wall = time.monotonic() - t_loop
        plant.signal(signal.SIGINT)
        g.stop(plant)
    keys = sorted(k for k in st if k <= n * int(period * 1e9))
    ck = lambda k: ct.get(k)
    f = lambda m: (m.wrench_measured.force.z, m.force_command.force.z)
    return GraphRun(t=np.array(keys) * 1e-9, f_meas=np.array([f(st[k])[0] for k in keys]),
                    f_cmd=np.array([f(st[k])[1] for k in keys]),
                    f_true=np.array([ck(k).normal_force if ck(k) else np.nan for k in keys]),
                    in_contact=np.array([bool(ck(k).in_contact) if ck(k) else False for k in keys]),
                    phase=np.array([st[k].phase for k in keys]),
                    x=np.array([[st[k].pose.position.x, st[k].pose.position.y, st[k].pose.position.z] for k in keys]),
                    coeff_age=np.array([st[k].coefficients_age for k in keys]),
                    holding=np.array([st[k].holding for k in keys]),
                    t_plant=np.array(sorted(ct)) * 1e-9,
                    f_true_plant=np.array([ct[k].normal_force for k in sorted(ct)]),
                    contact_plant=np.array([bool(ct[k].in_contact) for k in sorted(ct)]),
                    info={"wall_s": time.monotonic() - t0, "loop_wall_s": loop_wall, "samples": n,
                          "warnings": [x for x in lines if "WARN" in x or "ERROR" in x or "Traceback" in x][:50]})

"""opspace_controller gone -> torque_servo's safe hold (issue 17 item 2), on the full PUMA 560 graph in
lockstep (plant time, deterministic):

- ``stale_command_action: gravity_hold`` (the PUMA's default): from (command_timeout + 1) T after
  the last command the servo blends over ramp_time into g(q) - D q_dot and holds; over 1 s of plant
  time after the last command the tool tip (tool0) moves less than ``HOLD_BOUND_M`` and every joint
  less than ``HOLD_JOINT_BOUND``; /diagnostics: watchdog ``safe_hold``, watchdog_trips = safe_holds = 1.
  A restarted opspace_controller drives it again (watchdog back to ``ok``), nothing else restarted.
- ``stale_command_action: zero`` (the old behaviour): the servo ramps to 0 V and the same arm falls:
  the tool tip drops more than ``FALL_M`` in that second -- the hold test can fail.
"""
import signal

import numpy as np
import pytest

from force_graph.clock import stamp_to_ns
from force_graph.node import Node
from robot_models import PUMA560_JOINTS, ToolParams, puma560
from robot_models.wrist_frames import WristFrames

PUMA_JOINTS = list(PUMA560_JOINTS)
T_NS = 2_000_000
HOLD_BOUND_M = 0.01        # tool-tip motion [m] allowed over 1 s of safe hold
HOLD_JOINT_BOUND = 0.02    # joint motion [rad] allowed over 1 s of safe hold
FALL_M = 0.05              # tool-tip drop [m] that the old behaviour exceeds in the same second
STATED_HOLD_NS = int(round(((3.0 + 1) * 0.002 + 0.05) * 1e9))   # (command_timeout + 1) T + ramp_time


def _diag_of(latest: dict, node: str) -> dict:
    return next((v for k, v in latest.items() if k.endswith(node)), {})


def _start_graph(graph, action: str) -> dict:
    sim = {"use_sim_time": True, "diagnostics_period": 0.2}
    procs = {
        "torque_servo": graph.start("torque_servo", params={
            "mode": "lockstep", "robot": "puma560", "joints": PUMA_JOINTS, "rate": 500.0,
            "lockstep_command_wait": 0.5, "diagnostics_period": 0.2, "stale_command_action": action}),
        "force_sensor_driver": graph.start("force_sensor_driver", params=sim),
        "dynamics_coefficients": graph.start("dynamics_coefficients", params={**sim, "mode": "lockstep"}),
        "opspace_controller": graph.start("opspace_controller", params=_opspace_params()),
    }
    graph.wait_for_topic("/joint_torque_command", publishers=1, subscribers=1, timeout=90)
    graph.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=1, timeout=90)
    graph.wait_for_topic("/ft_sensor/wrench", publishers=1, subscribers=1, timeout=90)
    graph.wait_for_topic("/sim/wrench", publishers=0, subscribers=1, timeout=90)
    procs["sim_plant"] = graph.start("sim_plant", params={"mode": "lockstep", "lockstep_timeout": 20.0,
                                                          "diagnostics_period": 0.2})
    return procs


def _opspace_params() -> dict:
    return {"use_sim_time": True, "diagnostics_period": 0.2, "mode": "lockstep", "force_axes": [2],
            "lockstep_wait": 0.5}


@pytest.mark.parametrize("action", ["gravity_hold", "zero"])
def test_kill_opspace_controller_servo_holds_gravity_or_the_arm_falls(graph, domain_id, action):
    frames = WristFrames(puma560(with_motor_inertia=False), tip_offset=ToolParams().tip_offset)
    states, cmds, act, diag = [], [], [], {}
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states",
                                  lambda m: states.append((stamp_to_ns(m.header.stamp), np.array(m.position))))
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command",
                                  lambda m: cmds.append(stamp_to_ns(m.header.stamp)))
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command",
                                  lambda m: act.append((stamp_to_ns(m.header.stamp), tuple(m.voltage))))
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.update(
            {s.name: dict(level=s.level, **{kv.key: kv.value for kv in s.values}) for s in m.status}))
        procs = _start_graph(graph, action)
        now = lambda: states[-1][0] if states else 0      # noqa: E731  plant time [ns]
        probe.spin(until=lambda: now() > 400 * T_NS, timeout=180)
        graph.check_alive()
        assert _diag_of(diag, "torque_servo").get("watchdog") == "ok", diag
        procs["opspace_controller"].signal(signal.SIGKILL)
        procs["opspace_controller"].popen.wait(10)
        # the last command the servo got: commands still in flight to a loaded probe at the kill
        # arrive while the graph runs on (reliable), so take the newest again once it ran past it
        probe.spin(until=lambda: now() > max(cmds) + 1_000_000_000 + 10 * T_NS, timeout=240)
        t_last = max(cmds)
        probe.spin(until=lambda: now() > t_last + 1_000_000_000 + 10 * T_NS, timeout=60)
        q_last = next(q for s, q in states if s >= t_last)
        window = [(s, q) for s, q in states if t_last <= s <= t_last + 1_000_000_000]
        z0 = frames.tip_pose(q_last)[1][2]
        tip = np.array([np.linalg.norm(frames.tip_pose(q)[1] - frames.tip_pose(q_last)[1]) for _, q in window])
        drop = z0 - min(frames.tip_pose(q)[1][2] for _, q in window)
        joint_motion = max(np.max(np.abs(q - q_last)) for _, q in window)
        after = [u for s, u in act if s > t_last + STATED_HOLD_NS]
        assert len(window) > 450 and len(after) > 400
        probe.spin(until=lambda: _diag_of(diag, "torque_servo").get("watchdog") in ("safe_hold", "stopped"),
                   timeout=30)
        d = _diag_of(diag, "torque_servo")
        if action == "gravity_hold":
            per_joint = np.max([np.abs(q - q_last) for _, q in window], axis=0)
            assert tip.max() < HOLD_BOUND_M and joint_motion < HOLD_JOINT_BOUND, (tip.max(), per_joint, d)
            assert any(u != (0.0,) * 6 for u in after)               # holding: the amplifiers are driven
            assert d["watchdog"] == "safe_hold" and int(d["watchdog_trips"]) == 1 and int(d["safe_holds"]) == 1, d
            assert int(d["safe_hold_ramps"]) == 0, d
            # a restarted commander drives the arm again; the servo and the plant never restarted
            procs["opspace_controller"] = graph.start("opspace_controller", params=_opspace_params())
            n_cmds = len(cmds)
            probe.spin(until=lambda: len(cmds) > n_cmds + 50
                       and _diag_of(diag, "torque_servo").get("watchdog") == "ok", timeout=180)
            assert int(_diag_of(diag, "torque_servo")["watchdog_trips"]) == 1
        else:
            assert drop > FALL_M, (drop, tip.max())
            assert all(u == (0.0,) * 6 for u in after), after[:3]
            assert d["watchdog"] == "stopped" and int(d["watchdog_trips"]) == 1 and int(d["safe_holds"]) == 0, d
        print(f"\n{action}: tip motion max {tip.max() * 1e3:.2f} mm, drop {drop * 1e3:.2f} mm, "
              f"joints max {joint_motion:.4f} rad over 1 s of plant time after the last command")
        for name, p in procs.items():
            assert p.alive or (name == "opspace_controller" and action == "zero"), (name, p.output()[-1500:])

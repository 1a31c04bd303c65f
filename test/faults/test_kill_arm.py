"""SIGKILL each node of the full PUMA 560 graph in turn during a lockstep run (issue 17 item 2):

- dynamics_coefficients gone -> opspace_controller holds (gravity compensation with damping) once
  the coefficients it has are older than ``coefficients_max_age`` (plant time);
- force_sensor_driver gone (z force-controlled) -> it holds once the wrench is older than
  ``wrench_max_age``;
- opspace_controller gone -> torque_servo's watchdog blends into its safe hold (gravity compensation
  with damping, the PUMA's default ``stale_command_action``) within (command_timeout + 1) T +
  ramp_time after the last command (plant time) and keeps driving the amplifiers; the arm stays up
  (bounds and the old zero-volt behaviour, which lets it fall: test_safe_hold.py).
The other nodes stay up in every case.
"""
import math
import signal

import pytest

from force_graph import qos
from force_graph.clock import stamp_to_ns
from force_graph.node import Node
from robot_models import PUMA560_JOINTS

PUMA_JOINTS = list(PUMA560_JOINTS)
T_NS = 2_000_000
MAX_AGE = 0.05                                      # coefficients_max_age, wrench_max_age [s] (defaults)
STATED_NS = int(round(((3.0 + 1) * 0.002 + 0.05) * 1e9))


@pytest.mark.parametrize("victim", ["dynamics_coefficients", "force_sensor_driver", "opspace_controller"])
def test_kill_a_node_of_the_arm_graph(graph, domain_id, victim):
    sim = {"use_sim_time": True, "diagnostics_period": 0.2}
    states, coeffs, wrenches, cmds, act = [], [], [], [], []
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        probe.create_subscription("force_graph_msgs/msg/OpspaceState", "/opspace/state", states.append)
        probe.create_subscription("force_graph_msgs/msg/DynamicsCoefficients", "/dynamics/coefficients",
                                  lambda m: coeffs.append(stamp_to_ns(m.header.stamp)))
        probe.create_subscription("geometry_msgs/msg/WrenchStamped", "/ft_sensor/wrench",
                                  lambda m: wrenches.append(stamp_to_ns(m.header.stamp)), qos.SENSOR_DATA)
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command",
                                  lambda m: cmds.append(stamp_to_ns(m.header.stamp)))
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command",
                                  lambda m: act.append((stamp_to_ns(m.header.stamp), tuple(m.voltage))))
        procs = {
            "torque_servo": graph.start("torque_servo", params={
                "mode": "lockstep", "robot": "puma560", "joints": PUMA_JOINTS, "rate": 500.0,
                "lockstep_command_wait": 0.5, "diagnostics_period": 0.2}),
            "force_sensor_driver": graph.start("force_sensor_driver", params=sim),
            "dynamics_coefficients": graph.start("dynamics_coefficients", params={**sim, "mode": "lockstep"}),
            "opspace_controller": graph.start("opspace_controller", params={
                **sim, "mode": "lockstep", "force_axes": [2], "lockstep_wait": 0.5}),
        }
        graph.wait_for_topic("/joint_torque_command", publishers=1, subscribers=2, timeout=90)
        graph.wait_for_topic("/dynamics/coefficients", publishers=1, subscribers=2, timeout=90)
        graph.wait_for_topic("/ft_sensor/wrench", publishers=1, subscribers=2, timeout=90)
        graph.wait_for_topic("/sim/wrench", publishers=0, subscribers=1, timeout=90)
        procs["sim_plant"] = graph.start("sim_plant", params={"mode": "lockstep", "lockstep_timeout": 20.0,
                                                              "diagnostics_period": 0.2})
        t = lambda: (stamp_to_ns(states[-1].header.stamp) if states else 0)   # noqa: E731
        probe.spin(until=lambda: t() > 400 * T_NS, timeout=180)
        graph.check_alive()
        assert not any(s.holding for s in states[-50:]), states[-1].hold_reason     # controlling before
        procs[victim].signal(signal.SIGKILL)
        procs[victim].popen.wait(10)
        if victim == "opspace_controller":
            t_last = max(cmds)
            probe.spin(until=lambda: act and act[-1][0] > t_last + STATED_NS + 100 * T_NS, timeout=120)
            after = [u for s, u in act if s > t_last + STATED_NS]
            assert len(after) > 50 and all(u != (0.0,) * 6 for u in after), after[:3]    # held, not limp
            assert any("blending into the safe hold" in line for line in procs["torque_servo"].lines)
        else:
            # the probe may still hold samples the victim wrote before the kill (a loaded machine; the
            # wrench is best effort, and the controller may have one the probe has not taken yet): let
            # the graph run on, take the victim's last sample, and judge once it ran past that one too
            # -- and may have lost some: the controller's own report (stamp - age of the input it used) counts too
            seen, age = (coeffs, "coefficients_age") if victim == "dynamics_coefficients" else (wrenches, "wrench_age")

            def last_input() -> int:
                used = [stamp_to_ns(s.header.stamp) - int(round(getattr(s, age) * 1e9)) for s in states
                        if math.isfinite(getattr(s, age))]
                return max(seen + used)
            for _ in range(2):
                t_last = last_input()
                bound = t_last + int(MAX_AGE * 1e9) + 2 * T_NS
                probe.spin(until=lambda: t() > bound + 100 * T_NS, timeout=120)
            assert last_input() == t_last                                        # none after the kill
            after = [s for s in states if stamp_to_ns(s.header.stamp) > bound]
            assert len(after) > 20 and all(s.holding and s.phase == 255 for s in after), \
                [(s.holding, s.hold_reason) for s in after[:3]]
            assert ("coefficients" if victim == "dynamics_coefficients" else "wrench") in after[-1].hold_reason
        for name, p in procs.items():
            assert p.alive or name == victim, (name, p.output()[-1500:])

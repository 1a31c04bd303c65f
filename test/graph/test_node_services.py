"""The services the nodes offer (issue 14 item 4), called over DDS between processes:
force_sensor_driver ~/tare (std_srvs/Trigger, refused while taring), sim_plant ~/pause and ~/reset,
torque_servo ~/arm (disarmed: exactly 0 V)."""
import numpy as np

from force_graph.clock import ns_to_stamp
from force_graph.node import Node


def _call(node: Node, srv: str, name: str, **fields):
    client = node.create_client(srv, name)
    assert client.wait_for_service(10.0), f"{name} not served"
    return client.call(client.request_type(**fields), timeout=10.0)


def test_tare_service_refused_while_a_tare_runs(graph, domain_id):
    graph.start("force_sensor_driver", params={"compensate_tool": False, "output_frame": "ft_sensor",
                                               "tare_sets": 100000})
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        # with no pose needed the driver tares at start-up; with no wrench it never finishes
        r = _call(probe, "std_srvs/srv/Trigger", "/force_sensor_driver/tare")
    assert not r.success and "running" in r.message


def test_sim_plant_pause_holds_the_state_and_reset_returns(graph, domain_id):
    """Lockstep, so the rule is judged per plant period and not against the machine's speed: the
    probe answers every state with 3 V on the free link; paused, the plant still answers (states go
    on, stamped) but holds its state; reset returns to q0, still held while paused."""
    graph.start("sim_plant", params={"mode": "lockstep", "robot": "rig_free"})
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        states = []
        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states", states.append)
        cmd = probe.create_publisher("force_graph_msgs/msg/ActuatorCommand", "/actuator_command")

        def push(state):                        # 3 V on the free link, answering this very state
            m = cmd.msg_type(name=["joint3"], voltage=[3.0])
            m.header.stamp = state.header.stamp
            cmd.publish(m)
        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states", push)
        probe.spin(until=lambda: len(states) > 200, timeout=30)
        assert abs(states[-1].position[0] - states[0].position[0]) > 1e-3       # it moves
        r = _call(probe, "std_srvs/srv/SetBool", "/sim_plant/pause", data=True)
        assert r.success and r.message == "paused"
        n = len(states)
        probe.spin(until=lambda: len(states) > n + 100, timeout=30)
        held = {round(s.position[0], 12) for s in states[-60:]}     # (samples in flight at the reply still move)
        assert len(held) == 1, held                                               # paused: state held
        r = _call(probe, "std_srvs/srv/Trigger", "/sim_plant/reset")
        assert r.success
        probe.spin(until=lambda: abs(states[-1].position[0]) < 1e-3, timeout=10)
        assert abs(states[-1].position[0]) < 1e-3                                 # back at q0 = 0
        n = len(states)
        probe.spin(until=lambda: len(states) > n + 20, timeout=10)
        assert all(abs(s.position[0]) < 1e-3 for s in states[n:]), states[-1].position  # held there (paused)


def test_torque_servo_disarmed_sends_exactly_zero(graph, domain_id):
    graph.start("torque_servo", namespace="/s", params={"mode": "lockstep", "lockstep_command_wait": 5.0})
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        answers = []
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/s/actuator_command", answers.append)
        cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/s/joint_torque_command")
        raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "/s/joint_torque_sensors/raw")
        probe.spin(until=lambda: cmd.matched_count and raw.matched_count, timeout=10)

        def sample(k: int) -> None:
            c = cmd.msg_type(name=["joint3"], torque=[1.0], constrained=[False])
            ns_to_stamp(k * 2_000_000, c.header.stamp)
            cmd.publish(c)
            m = raw.msg_type(name=["joint3"], voltage=[0.0])
            ns_to_stamp(k * 2_000_000, m.header.stamp)
            raw.publish(m)
            probe.spin(until=lambda: len(answers) > k, timeout=10)
        for k in range(5):
            sample(k)
        assert any(answers[-1].voltage)
        assert _call(probe, "std_srvs/srv/SetBool", "/s/torque_servo/arm", data=False).success
        for k in range(5, 10):
            sample(k)
        assert _call(probe, "std_srvs/srv/SetBool", "/s/torque_servo/arm", data=True).success
        for k in range(10, 15):
            sample(k)
    assert len(answers) == 15
    assert all(np.all(np.array(a.voltage) == 0.0) for a in answers[5:10])
    assert all(any(a.voltage) for a in answers[10:])

"""Arming token from the launch configuration (issue 17, command authority), over DDS between processes:
a torque_servo given ``arm_token`` starts disarmed and answers every sample with exactly 0 V while a
commander drives it; ``~/arm true`` (SetBool) is refused; a wrong token through
``fgraph service call ... force_graph_msgs/srv/Arm`` is refused, counted and never echoed; the right
one arms it, and from then on the commands reach the amplifier."""
import numpy as np

from force_graph_bringup import up as bringup
from force_graph.clock import ns_to_stamp
from force_graph.launch import run_fgraph
from force_graph.node import Node

TOKEN, WRONG = "cell7-7f3a", "guess-4242"


def _call(node: Node, srv: str, name: str, **fields):
    client = node.create_client(srv, name)
    assert client.wait_for_service(10.0), f"{name} not served"
    return client.call(client.request_type(**fields), timeout=10.0)


def test_token_armed_servo_is_zero_until_the_right_token(graph, domain_id):
    servo = graph.start("torque_servo", params={"mode": "lockstep", "lockstep_command_wait": 5.0,
                                                "arm_token": TOKEN, "diagnostics_period": 0.1})
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        answers, diag = [], {}
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command", answers.append)
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.update(
            {s.name: {kv.key: kv.value for kv in s.values} for s in m.status if s.name.endswith("torque_servo")}))
        cmd = probe.create_publisher("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command")
        raw = probe.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages", "/joint_torque_sensors/raw")
        probe.spin(until=lambda: cmd.matched_count and raw.matched_count, timeout=20)

        def samples(k0: int, k1: int) -> None:       # a commander driving 1 N m, one command per sample
            for k in range(k0, k1):
                c = cmd.msg_type(name=["joint3"], torque=[1.0], constrained=[False])
                ns_to_stamp(k * 2_000_000, c.header.stamp)
                cmd.publish(c)
                m = raw.msg_type(name=["joint3"], voltage=[0.0])
                ns_to_stamp(k * 2_000_000, m.header.stamp)
                raw.publish(m)
                probe.spin(until=lambda: len(answers) > k, timeout=10)

        def counter() -> int:
            return int(next(iter(diag.values()), {}).get("rejected_arm_token", -1))

        samples(0, 10)                                                        # unarmed
        r = _call(probe, "std_srvs/srv/SetBool", "/torque_servo/arm", data=True)
        assert not r.success and "arm_with_token" in r.message
        samples(10, 20)
        out = run_fgraph(["service", "call", "/torque_servo/arm_with_token", "force_graph_msgs/srv/Arm",
                          f"{{token: {WRONG}}}"], domain_id)
        assert out.returncode == 0, out.stderr
        assert "success=False" in out.stdout and "wrong token" in out.stdout, out.stdout
        samples(20, 30)
        probe.spin(until=lambda: counter() == 1, timeout=10)
        out = run_fgraph(["service", "call", "/torque_servo/arm_with_token", "force_graph_msgs/srv/Arm",
                          f"{{token: {TOKEN}}}"], domain_id)
        assert out.returncode == 0 and "success=True" in out.stdout, (out.stdout, out.stderr)
        samples(30, 40)
        probe.spin(until=lambda: next(iter(diag.values()), {}).get("armed") == "true", timeout=10)
        assert counter() == 1
    volts = np.array([a.voltage[0] for a in answers])
    assert len(answers) == 40 and np.all(volts[:30] == 0.0), volts[:30]      # exactly 0 V while unarmed
    assert np.all(volts[30:] != 0.0), volts[30:]                            # the commander drives it
    log = servo.output()
    assert "DISARMED until ~/arm_with_token" in log and "refused ~/arm_with_token: wrong token" in log
    assert WRONG not in log and TOKEN not in log                            # tokens never echoed


def test_fgraph_up_arms_with_the_config_token(graph, domain_id):
    graph.start("torque_servo", params={"arm_token": TOKEN})
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        assert bringup.arm_servo({"torque_servo": {"arm_token": "not-it"}}, probe, timeout=10.0) \
            == "torque_servo refused the arm_token of the configuration: refused: wrong token"
        assert bringup.arm_servo({"torque_servo": {}}, probe, timeout=10.0) is None      # no token: nothing to do
        assert bringup.arm_servo({"torque_servo": {"arm_token": TOKEN}}, probe, timeout=10.0) \
            == "armed torque_servo with the arm_token of the configuration"
        r = _call(probe, "std_srvs/srv/SetBool", "/torque_servo/arm", data=False)
        assert r.success and r.message == "disarmed: 0 V"


def test_config_token_reaches_the_servo_parameters(tmp_path):
    cfg = tmp_path / "cell.yaml"
    cfg.write_text('torque_servo:\n  ros__parameters:\n    arm_token: "cell7-7f3a"\n')
    params = bringup.graph_parameters("paper", cfg, "lockstep")
    assert params["torque_servo"]["arm_token"] == TOKEN
    assert "arm_token" not in bringup.graph_parameters("paper", None, "lockstep")["torque_servo"]

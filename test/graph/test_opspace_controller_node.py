"""opspace_controller as a real process (with a real dynamics_coefficients) against a probe that plays
the plant: the lockstep contract, the torque at rest, refused inputs counted, stale coefficients -> hold."""
import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node
from force_graph.param_services import ParameterClient
from opspace_controller.coeff_msg import make_dynamics
from robot_models import PUMA560_QN
from fixtures.graph_probe import diagnostics as _diagnostics
from robot_models import PUMA560_JOINTS

T_NS = 2_000_000
PUMA = list(PUMA560_JOINTS)


class Plant:
    """Sends joint state k once the command of k-1 is in."""

    def __init__(self, probe, ns):
        self.cmds, self.states, self.k = {}, {}, 0
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", f"{ns}/joint_torque_command",
                                  lambda m: self.cmds.__setitem__(stamp_to_ns(m.header.stamp), m))
        probe.create_subscription("force_graph_msgs/msg/OpspaceState", f"{ns}/opspace/state",
                                  lambda m: self.states.__setitem__(stamp_to_ns(m.header.stamp), m))
        self.pub = probe.create_publisher("sensor_msgs/msg/JointState", f"{ns}/joint_states")

    def pump(self, until_k, q=PUMA560_QN) -> bool:
        if self.k < until_k and (self.k == 0 or (self.k - 1) * T_NS in self.cmds):
            m = self.pub.msg_type(name=PUMA, position=list(map(float, q)), velocity=[0.0] * 6)
            ns_to_stamp(self.k * T_NS, m.header.stamp)
            self.pub.publish(m)
            self.k += 1
        return self.k >= until_k and (until_k - 1) * T_NS in self.cmds


def _task_spec(probe, ns, s_f=np.eye(3), kp=400.0, strategy=0):
    pub = probe.create_publisher("force_graph_msgs/msg/TaskSpec", f"{ns}/opspace/task_spec", qos.LATCHED)
    m = pub.msg_type()
    m.header.frame_id = "base_link"
    m.s_f, m.s_tau = np.asarray(s_f, float).ravel().tolist(), np.eye(3).ravel().tolist()
    m.sigma_f, m.sigma_tau = [True, True, True], [True, True, True]
    m.kp, m.kv, m.kf_p, m.kf_i, m.kv_f = [kp] * 6, [40.0] * 6, [1.0] * 6, [30.0] * 6, [60.0] * 6
    m.strategy = strategy
    return pub, m


def test_lockstep_rest_torque_refused_inputs_and_stale_hold(graph, domain_id):
    ns = "/oc"
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        plant = Plant(probe, ns)
        fpub = probe.create_publisher("geometry_msgs/msg/WrenchStamped", f"{ns}/opspace/force_command")
        ppub = probe.create_publisher("geometry_msgs/msg/PoseStamped", f"{ns}/opspace/pose_command")
        dyn = graph.start("dynamics_coefficients", namespace=ns, params={"mode": "lockstep", "rate": 100.0})
        ctl = graph.start("opspace_controller", namespace=ns, params={
            "mode": "lockstep", "rate": 200.0, "coefficients_rate": 100.0, "lockstep_wait": 5.0,
            "coefficients_max_age": 0.03, "diagnostics_period": 0.1})
        graph.wait_for_topic(f"{ns}/dynamics/coefficients", publishers=1, subscribers=1, timeout=30)
        graph.wait_for_topic(f"{ns}/joint_states", publishers=1, subscribers=2, timeout=30)
        graph.wait_for_topic(f"{ns}/joint_torque_command", publishers=1, subscribers=1, timeout=30)
        probe.spin(until=lambda: plant.pump(20), timeout=40)
        # bad inputs: none of them may change the command
        # (the TaskSpec reader keeps one sample, latched QoS: send each once the previous one is counted)
        cnt = lambda k: int(diag.get(f"{ns}/opspace_controller", {}).get(k, 0))
        for s_f, kp, strategy, key, n in ((np.eye(3) * 1.1, 400.0, 0, "rejected_task_spec", 1),
                                          (np.eye(3), -1.0, 0, "rejected_task_spec", 2),
                                          (np.eye(3), 400.0, 7, "rejected_strategy", 1)):
            pub, m = _task_spec(probe, ns, s_f, kp, strategy)
            probe.spin(until=lambda: pub.matched_count > 0, timeout=10)
            pub.publish(m)
            probe.spin(until=lambda: cnt(key) >= n, timeout=10)
        # ... and a valid force while every axis is motion-controlled (force_axes []): counted, no effect
        for frame, fz in (("moon", -10.0), ("base_link", float("nan")), ("base_link", -5.0)):
            w = fpub.msg_type()
            w.header.frame_id, w.wrench.force.z = frame, fz
            fpub.publish(w)
        p = ppub.msg_type()
        p.header.frame_id, p.pose.orientation.w, p.pose.orientation.x = "base_link", 2.0, 0.0
        ppub.publish(p)
        bad = plant.pub.msg_type(name=PUMA, position=[float("nan")] * 6, velocity=[0.0] * 6)
        ns_to_stamp(10_000 * T_NS, bad.header.stamp)
        plant.pub.publish(bad)
        want = {"rejected_task_spec": 2, "rejected_strategy": 1, "rejected_frame": 1, "rejected_nonfinite": 2,
                "rejected_quaternion": 1, "force_without_force_axes": 1}
        counted = lambda: all(int(diag.get(f"{ns}/opspace_controller", {}).get(k, 0)) >= n for k, n in want.items())
        probe.spin(until=counted, timeout=20)
        probe.spin(until=lambda: plant.pump(40), timeout=40)
        d = diag[f"{ns}/opspace_controller"]
        # run-time parameters: the gravity term switched off, then on again
        pc = ParameterClient(probe, f"{ns}/opspace_controller", timeout=10.0)
        assert pc.set({"use_gravity": False}) == [(True, "")]
        probe.spin(until=lambda: plant.pump(50), timeout=40)
        assert pc.set({"use_gravity": True, "kp": [100.0] * 6}) == [(True, ""), (True, "")]
        probe.spin(until=lambda: plant.pump(55), timeout=40)
        off = [k for k in range(40, 50) if not np.any(plant.cmds[k * T_NS].torque)]
        # stale coefficients: stop dynamics_coefficients, keep stepping past coefficients_max_age
        graph.stop(dyn)
        probe.spin(until=lambda: plant.pump(80), timeout=40)
        assert ctl.alive
    assert off and off == list(range(off[0], 50))              # from the change on: no gravity torque

    assert int(d["rejected_task_spec"]) == 2 and int(d["rejected_strategy"]) == 1
    assert int(d["rejected_frame"]) == 1 and int(d["rejected_nonfinite"]) == 2 and int(d["rejected_quaternion"]) == 1
    assert int(d["force_without_force_axes"]) == 1
    # one command per sample, stamped with it
    assert all(k * T_NS in plant.cmds for k in range(80))
    g = make_dynamics("puma560", "tool0", [0, 1, 2, 3, 4, 5], 0.02)(PUMA560_QN).g
    tau = np.array([plant.cmds[k * T_NS].torque for k in range(40)])
    # at rest at its start pose the arm is commanded exactly its gravity torque (bad inputs changed nothing)
    np.testing.assert_allclose(tau, np.tile(g, (40, 1)), atol=1e-9)
    st = [plant.states[k] for k in sorted(plant.states)]
    assert not any(s.holding for s in st if stamp_to_ns(s.header.stamp) < 40 * T_NS)
    late = [s for s in st if stamp_to_ns(s.header.stamp) >= 70 * T_NS]
    assert late and all(s.holding and "coefficients" in s.hold_reason and s.phase == 255 for s in late)
    np.testing.assert_allclose(plant.cmds[54 * T_NS].torque, g, atol=1e-9)      # back on
    hold = np.array([plant.cmds[k * T_NS].torque for k in range(70, 80)])
    np.testing.assert_allclose(hold, np.tile(g, (10, 1)), atol=1e-9)      # hold at rest = gravity compensation
    assert all(s.coefficients_age < 0.011 for s in st if stamp_to_ns(s.header.stamp) < 40 * T_NS)

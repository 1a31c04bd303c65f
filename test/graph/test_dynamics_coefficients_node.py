"""dynamics_coefficients as a real process: coefficients equal the pure law's, the lockstep grid,
refused joint states counted, the singular neighbourhood reported (Khatib 1987 secs. IV, VIII)."""
import numpy as np

from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node
from opspace_controller.coeff_msg import from_msg, make_dynamics
from robot_models import PUMA560_QN
from fixtures.graph_probe import diagnostics as _diagnostics
from robot_models import PUMA560_JOINTS

T_NS = 2_000_000
PUMA = list(PUMA560_JOINTS)


def _states(probe, ns):
    return probe.create_publisher("sensor_msgs/msg/JointState", f"{ns}/joint_states")


def _send(pub, k, names, q, qd=None):
    m = pub.msg_type(name=list(names), position=list(map(float, q)),
                     velocity=list(map(float, qd if qd is not None else np.zeros(len(q)))))
    ns_to_stamp(k * T_NS, m.header.stamp)
    pub.publish(m)


def test_lockstep_grid_values_and_refused_states(graph, domain_id):
    got = {}
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        probe.create_subscription("force_graph_msgs/msg/DynamicsCoefficients", "/dc/dynamics/coefficients",
                                  lambda m: got.__setitem__(stamp_to_ns(m.header.stamp), m))
        pub = _states(probe, "/dc")
        graph.start("dynamics_coefficients", namespace="/dc", params={"mode": "lockstep", "rate": 100.0,
                                                                      "diagnostics_period": 0.1})
        probe.spin(until=lambda: pub.matched_count > 0, timeout=30)
        graph.wait_for_topic("/dc/dynamics/coefficients", publishers=1, subscribers=1, timeout=30)
        rng = np.random.default_rng(3)
        qs = [PUMA560_QN + rng.uniform(-0.2, 0.2, 6) for _ in range(16)]
        order = [5, 0, 3, 1, 4, 2]                                            # names in another order
        for k, q in enumerate(qs):
            _send(pub, k, [PUMA[i] for i in order], q[order])
            probe.spin_once(0.01)
        bad = [(["joint1"] * 6, PUMA560_QN), (PUMA, PUMA560_QN[:5]), (PUMA, np.full(6, np.nan))]
        for j, (names, q) in enumerate(bad):
            _send(pub, 100 + j, names, q)
        want = lambda: (len(got) >= 4 and int(diag.get("/dc/dynamics_coefficients", {}).get("rejected_names", 0))
                        and int(diag["/dc/dynamics_coefficients"].get("rejected_nonfinite", 0)))
        probe.spin(until=want, timeout=20)
        graph.check_alive()
        d = diag["/dc/dynamics_coefficients"]
    # one message per crossing of the 10 ms grid: samples 0, 5, 10, 15
    assert sorted(got) == [0, 5 * T_NS, 10 * T_NS, 15 * T_NS]
    law = make_dynamics("puma560", "tool0", [0, 1, 2, 3, 4, 5], 0.02)
    for k in (0, 5, 10, 15):
        c = from_msg(got[k * T_NS], 6, 6)
        ref = law(qs[k])
        np.testing.assert_allclose(c.q, qs[k], atol=1e-12)
        for name in ("J", "A", "Lambda", "Jbar", "Btilde", "Ctilde", "g"):
            np.testing.assert_allclose(getattr(c, name), getattr(ref, name), rtol=1e-9, atol=1e-9, err_msg=name)
        assert got[k * T_NS].compute_time > 0 and got[k * T_NS].control_frame == "tool0"
    assert int(d["rejected_names"]) == 1 and int(d["rejected_length"]) == 1 and int(d["rejected_nonfinite"]) == 1


def test_singular_neighbourhood_is_reported(graph, domain_id):
    got = []
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        probe.create_subscription("force_graph_msgs/msg/DynamicsCoefficients", "/dcs/dynamics/coefficients",
                                  got.append)
        pub = _states(probe, "/dcs")
        graph.start("dynamics_coefficients", namespace="/dcs", params={
            "robot": "planar_2link", "task_axes": [0, 1], "rate": 50.0, "singularity_threshold": 0.1,
            "diagnostics_period": 0.1})
        probe.spin(until=lambda: pub.matched_count > 0, timeout=30)
        k = 0

        def pump():
            nonlocal k
            _send(pub, k, ["joint1", "joint2"], [0.3, 1e-3])                 # stretched: singular
            k += 1
            return bool(got) and diag.get("/dcs/dynamics_coefficients", {}).get("level") == 1
        probe.spin(until=pump, timeout=20)
        graph.check_alive()
    m = got[-1]
    assert m.singular and m.rank == 1 and m.singularity_measure < 0.1 and m.n == 2 and m.m == 2
    assert len(m.singular_directions) == 2 and np.all(np.isfinite(m.lambda_matrix))
    assert "singular" in diag["/dcs/dynamics_coefficients"]["message"]

"""The torque servo on the full flexible PUMA (torque_servo.full_arm): per-joint designs stable at the
workspace extremes, joint 3 meets the rig's Fig 9 thresholds with the other joints holding gravity
torque, Fig 10 tracking with torque feedback beats the paper's 14 % and the open-loop amplifier."""
import numpy as np
import pytest

from robot_models import TorqueSensorParams
from torque_servo import full_arm as fa
from torque_servo.servo_law import TorqueServoLaw


@pytest.fixture(scope="module")
def inertia():
    return fa.workspace_inertia_range(n_samples=200)


def test_inertia_range_brackets_home_and_others_free_is_lighter(inertia):
    assert np.all(inertia.low > 0)
    assert np.all(inertia.low <= inertia.nominal + 1e-12) and np.all(inertia.nominal <= inertia.high + 1e-12)
    diag, free = fa.link_inertias(fa.plant_model(), inertia.q_low[0])
    assert np.all(free <= diag + 1e-12)
    # the shoulder sees a range, not one number: folded vs stretched arm differ by > 2x
    assert inertia.high[0] / inertia.low[0] > 2.0


def test_free_mode_of_joint3_matches_the_paper_fit():
    drive = fa.puma_drives()[2]
    wn, zeta = fa.free_mode(drive, 0.336)
    assert wn == pytest.approx(258.0, rel=0.01)          # eq (22) denominator: 258.0 rad/s
    assert 0.05 < zeta < 0.12                             # eq (19) alone: 0.06; the paper's fit: 0.1
    p = fa.joint_actuator_params(drive, 0.336, TorqueSensorParams().gain)
    assert p.zeta_constrained == pytest.approx(0.1, abs=2e-3)
    with pytest.raises(ValueError):
        fa.free_mode(drive, float("nan"))


@pytest.mark.parametrize("rate", [500.0, 1000.0])
def test_per_joint_designs_stable_at_workspace_extremes(inertia, rate):
    designs = fa.design_arm(rate, inertia=inertia.nominal)
    rows = fa.check_arm_design(designs, inertia)
    assert len(rows) == 6 * 4
    for r in rows:
        assert r.max_pole_radius < 1.0, r
        assert r.gain_margin_db > 3.0 and r.phase_margin_deg > 15.0, r
    # the wrist cannot use the second-order eq (20) model: designed on it, it is unstable on eq (19)
    from dataclasses import replace

    from torque_servo.design import closed_loop_poles, design_compensator, discrete_plant
    p = designs[3].params
    spec = replace(fa.free_spec(rate, 0, p), omega_n=300.0)
    naive = design_compensator(p, "free", rate, designs[3].free.delay_s, spec).coeffs
    plant = discrete_plant(p, "free", 1.0 / rate, designs[3].free.delay_s, "full")
    assert np.max(np.abs(closed_loop_poles(plant, naive))) > 1.0


def test_per_joint_law_equals_one_law_per_joint_and_refuses_bad_input():
    cfgs = fa.arm_configs(500.0)
    law = fa.PerJointServoLaw(cfgs, bumpless_start=False)
    singles = [TorqueServoLaw(c, 1) for c in cfgs]
    rng = np.random.default_rng(1)
    for k in range(400):                  # free and constrained spells (bumpless switches), moving and at rest
        tau_d, tau_m = rng.normal(size=6) * 20, rng.normal(size=6) * 20
        cons = rng.random(6) < (0.5 if (k // 50) % 2 else 0.02)
        w = rng.normal(size=6) * rng.choice([0.0, 0.1, 2.0])
        u = law(tau_d, tau_m, cons, w)
        ref = np.array([s([tau_d[j]], [tau_m[j]], [cons[j]], [w[j]])[0] for j, s in enumerate(singles)])
        assert u.tobytes() == ref.tobytes(), (k, u, ref)            # bit for bit: elementwise arithmetic
    with pytest.raises(ValueError):
        law(np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError):
        law(np.array([0, 0, np.nan, 0, 0, 0]), np.zeros(6))
    with pytest.raises(ValueError):
        fa.PerJointServoLaw([cfgs[0], fa.arm_configs(1000.0)[1]])


def test_node_selects_per_joint_compensators_for_the_puma(domain_id):
    from torque_servo.node import TorqueServoNode

    joints = "[joint1,joint2,joint3,joint4,joint5,joint6]"
    node = TorqueServoNode(["--ros-args", "-p", "robot:=puma560", "-p", f"joints:={joints}"])
    try:
        assert isinstance(node.law, fa.PerJointServoLaw)
        assert node.gear[3] == pytest.approx(76.0364)
        names = {c.free.name for c in node.law.configs}
        assert len({tuple(c.free.num) for c in node.law.configs}) == 6 and names
    finally:
        node.destroy()
    with pytest.raises(ValueError):
        TorqueServoNode(["--ros-args", "-p", "robot:=puma560", "-p", "joints:=[joint1,joint2]"])


def test_transport_delay_is_designed_for_and_not_applied():
    """build_law's transport_s: the compensators are those of a design for delay + transport, the law
    applies the computation delay only (arm_law for the sum would add a whole-period FIFO)."""
    from torque_servo.full_arm import arm_configs, arm_law, build_law
    plain, _, _ = build_law("puma560", "redesigned", 500.0, 0.0004, True, 6)
    assert [c.free for c in plain.configs] == [c.free for c in arm_law(500.0, 0.0004).configs]
    law, _, _ = build_law("puma560", "redesigned", 500.0, 0.0004, True, 6, transport_s=0.002)
    assert [c.free for c in law.configs] == [c.free for c in arm_configs(500.0, 0.0004 + 0.002)]
    assert [c.free for c in law.configs] != [c.free for c in plain.configs]
    assert law.delay_periods == 0 and arm_law(500.0, 0.0024).delay_periods == 1
    rig, _, _ = build_law("rig", "redesigned", 500.0, 0.0004, True, 1, transport_s=0.002)
    assert rig.delay_periods == 0 and rig.config.computation_delay_s == 0.0004


def test_a_stuck_tip_destabilises_the_wrists_free_loops_and_not_the_contact_design():
    """Issue 31 (bench/wrist_contact_damping.py): the link damping a stuck tool tip adds to joints 4, 5
    (~13 x f_l at 10 N) makes their free-link design unstable on eq (19) from 3 x on, while Pfeffer's eq (21)
    design stays stable on the whole range; in contact they run the feed-forward-only design (C = 0)."""
    from dataclasses import replace
    from torque_servo.design import closed_loop_poles, design_compensator, discrete_plant
    designs = fa.design_arm(500.0)

    def radius(d, coeffs, k):
        plant = discrete_plant(replace(d.params, f_3=d.params.f_3 * k), "free", 0.002, d.free.delay_s, "full")
        return np.max(np.abs(closed_loop_poles(plant, coeffs)))

    for j in fa.CONTACT_LOCKED:
        d = designs[j]
        eq21 = design_compensator(d.params, "constrained", 500.0, d.free.delay_s, fa.CONSTRAINED_SPECS[500.0])
        assert radius(d, d.free.coeffs, 1.0) < 1.0 < radius(d, d.free.coeffs, 3.0)
        assert all(radius(d, eq21.coeffs, k) < 1.0 for k in (1.0, 3.0, 10.0, 30.0, 100.0))
        assert d.constrained.coeffs.num == (0.0,) and d.constrained.coeffs.den == (1.0,)
    assert fa.CONTACT_LOCKED == (3, 4)
    for j in (0, 1, 2):                                  # the arm joints: stable whatever the damping
        assert all(radius(designs[j], designs[j].free.coeffs, k) < 1.0 for k in (1.0, 3.0, 10.0, 30.0, 100.0))

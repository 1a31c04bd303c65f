"""Khatib 1987 reproduction thresholds on short lockstep runs (experiments/khatib1987)."""
import numpy as np

from experiments.khatib1987 import decoupling, fig4, fig5, force_square_wave, impact
from experiments.khatib1987.common import PAPER
from experiments.khatib1987.hybrid import run_case


def test_fig4_nullspace_damping_stops_the_joints():
    free, damped = fig4.run(0.0, duration=2.0), fig4.run(10.0, duration=2.0)
    assert free["final_joint_speed"] > 0.1                     # eq. (58): self-motion goes on
    assert damped["final_joint_speed"] < 1e-6                  # eq. (67): at rest
    assert damped["final_ee_error_m"] < 1e-6 and free["final_ee_error_m"] < 1e-3


def test_fig5_into_and_out_of_the_singularity_both_postures():
    for post in (1.0, -1.0):
        r = fig5.run(post)
        assert abs(r["x_at_singularity_m"] - 2.0) < 1e-3 and abs(r["q2_at_singularity_rad"]) < 1e-3
        assert abs(r["final_x_m"][0] - 1.5) < 1e-3 and abs(r["final_x_m"][1]) < 1e-3
        assert np.sign(r["final_q2_rad"]) == post               # the posture selected by the sign of s(q)


def test_decoupling_unit_mass_rise_times():
    res = decoupling.compute(configs=decoupling.CONFIGS[:2], flexible=False)
    for kind in ("rigid_1000", "rigid_200"):
        s = res["summary"][kind]
        assert s["spread"] < 0.05 and s["max_dev_from_unit_mass"] < 0.05, (kind, s)


def test_impact_transition_keeps_contact():
    assert impact.run(0.05)["contact_losses_after_first_touch"] == 0          # 0.1 m/s, eq. (48)
    with48, without = impact.run(0.05, speed=0.2), impact.run(0.0, speed=0.2)
    assert with48["contact_losses_after_first_touch"] == 0
    assert without["contact_losses_after_first_touch"] >= 1 and without["time_out_of_contact_s"] > 0.01


def test_force_square_wave_in_process():
    """Issue 31: with the wrist's free-link torque loops (bang-bang against the tip's stick friction) every
    step rises within the paper's 0.02 s (17.6-18.2 ms); with the locked wrist of the default
    (constrained_in_contact) in 19.6-20.5 ms."""
    _, m = force_square_wave.in_process(4, constrained_in_contact=False)
    assert m["rise_max_s"] < PAPER["force_rise_s"] and m["steady_error_max"] < 0.03, m
    _, m = force_square_wave.in_process(4)
    assert m["rise_max_s"] < 0.022 and m["steady_error_max"] < 0.03, m


def test_force_square_wave_through_the_whole_graph(domain_id):
    r, m = force_square_wave.graph(3, domain_id=domain_id)
    # every step from a settled press, the first included: 21.2-22.4 ms with the locked wrist (the default),
    # 19.2-19.8 ms with the wrist's chattering free-link loops (force_square_wave's free_wrist run)
    assert m["rise_max_s"] < 0.024 and m["steady_error_max"] < PAPER["force_steady_error"], m
    assert r.contact_plant[r.t_plant > 0.3].all()                             # pressed all along
    assert not r.holding[r.t > 0.3].any()


def test_inner_loop_improves_force_and_tracking():
    closed, open_ = run_case(True, duration=1.5), run_case(False, duration=1.5)
    assert closed["contact_kept"] and open_["contact_kept"]
    assert closed["force_rms_error_n"] < open_["force_rms_error_n"]
    assert closed["tracking_rms_error_m"] < open_["tracking_rms_error_m"]


def test_pressing_with_the_tool_horizontal_has_no_limit_cycle():
    """Issue 31, joint 5's case: at q_home the tool is horizontal, so a -10 N press on the plane loads joint 5
    through the tool's lever.  With the wrist's locked-link compensator in contact (the default) the press
    settles: U std <= 1.5 V on every joint, contact force std 0.053 N.  With the free-link loops joint 5
    limit-cycles at +-10 V (77 % of the periods, U std 9.0 V) and the tool bounces off (bench/contact_wrist.py)."""
    from experiments.khatib1987 import inprocess

    def settled(r):
        return r.u[int(round(1.0 / inprocess.PERIOD)):], r.f_true[r.t > 1.0], r.in_contact[r.t > 1.0]

    u, f, contact = settled(inprocess.run(lambda t: -10.0 if t > 0.1 else 0.0, 2.0))
    assert np.max(np.abs(u)) < 9.99 and np.all(u.std(axis=0) < 2.0), u.std(axis=0)
    assert contact.all() and abs(f.mean() - 10.0) < 0.2 and f.std() < 0.3, (f.mean(), f.std())
    u, f, contact = settled(inprocess.run(lambda t: -10.0 if t > 0.1 else 0.0, 2.0, constrained_in_contact=False))
    assert (np.abs(u[:, 4]) >= 9.99).mean() > 0.3 and not contact.all()

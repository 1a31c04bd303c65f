"""Volpe & Khosla 1993 strategies in the servo's force-law slot: closed-form outputs, impact-control
phases through the servo, hybrid switching under noise, and a bumpless change of strategy."""
import numpy as np
import pytest

from opspace_controller.force_law import (EXPLICIT_FORCE_LAWS, STRATEGY_EXPLICIT_FORCE, STRATEGY_HYBRID,
                                          STRATEGY_IMPACT, STRATEGY_IMPEDANCE, STRATEGY_POSITION, StrategyOptions,
                                          make_force_law)
from opspace_controller.servo import (PHASE_BLEND, PHASE_FORCE, PHASE_FREE_MOTION, PHASE_IMPACT, OpspaceServo,
                                      ServoConfig)
from opspace_controller.strategies.base import StrategyReference, StrategyState
from opspace_controller.task import TaskGains, TaskSelection
from robot_models import puma560

Z = np.array([False, False, True, False, False, False])
KF_P, KF_I = np.full(6, 0.5), np.full(6, 22.5)


def _sf(fm, fc, xd=0.0):
    st = StrategyState(f=np.array([0, 0, fm, 0, 0, 0.0]), xd=np.array([0, 0, xd, 0, 0, 0.0]))
    return st, StrategyReference(f=np.array([0, 0, fc, 0, 0, 0.0]))


def test_integral_in_the_slot_has_no_damping_and_integrates_in_closed_form():
    law = make_force_law(STRATEGY_EXPLICIT_FORCE, KF_P, KF_I, 1e3)
    st, ref = _sf(-4.0, -10.0, xd=0.3)                      # a velocity: the law itself must not damp (K_v = 0)
    for _ in range(40):
        w = law(st, ref, 0.005).wrench
    # eq (2) with feed-forward: f_c + K_fi * sum(e dt)
    assert w[2] == pytest.approx(-10.0 + 22.5 * (-6.0) * 40 * 0.005, rel=1e-12)
    law.integrate = False                                    # free motion: integrators held at zero
    assert law(st, ref, 0.005).wrench[2] == pytest.approx(-10.0 + 22.5 * (-6.0) * 0.005)


def test_proportional_steady_error_is_d_over_1_plus_kfp_and_impedance_equals_it():
    """Eq (1) on a spring: f_m = k x, x driven by the command f (static): f_m = f_c + K_fp (f_c - f_m)
    -> f_m = f_c (1 + K_fp)/(1 + K_fp) exactly without disturbance; with a disturbance d added to the
    applied force, f_m - f_c = d / (1 + K_fp).  Eq (22) with lm = 1 + K_fp is the same law."""
    opt = StrategyOptions(explicit_force_law="proportional")
    p = make_force_law(STRATEGY_EXPLICIT_FORCE, np.full(6, 2.0), KF_I, 1e3, opt)
    imp = make_force_law(STRATEGY_IMPEDANCE, np.full(6, 2.0), KF_I, 1e3)
    d, fc, fm = 3.0, -10.0, 0.0
    for _ in range(200):                                     # fixed-point iteration of the static loop
        st, ref = _sf(fm, fc)
        w = p(st, ref, 0.005).wrench
        np.testing.assert_allclose(w, imp(st, ref, 0.005).wrench, rtol=1e-14, atol=1e-12)  # ref. [35]: same law
        fm = 0.5 * fm + 0.5 * (w[2] + d)                      # relaxed, converges to the fixed point
    assert fm - fc == pytest.approx(d / (1 + 2.0), abs=1e-9)
    # the integral law rejects it
    i_law = make_force_law(STRATEGY_EXPLICIT_FORCE, KF_P, KF_I, 1e3)
    fm = 0.0
    for _ in range(4000):
        w = i_law(*_sf(fm, fc), 0.005).wrench
        fm = 0.9 * fm + 0.1 * (w[2] + d)
    assert fm - fc == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("law", EXPLICIT_FORCE_LAWS)
def test_every_explicit_force_law_runs_in_the_slot_and_holds_its_set_point(law):
    f = make_force_law(STRATEGY_EXPLICIT_FORCE, KF_P, KF_I, 1e3, StrategyOptions(explicit_force_law=law))
    assert f.name == law
    for _ in range(10):
        w = f(*_sf(-10.0, -10.0), 0.005).wrench
    assert w[2] == pytest.approx(-10.0, abs=1e-9)             # zero error, at rest: the command itself


def test_unknown_law_and_strategy_are_refused():
    with pytest.raises(ValueError, match="explicit_force_law"):
        make_force_law(STRATEGY_EXPLICIT_FORCE, KF_P, KF_I, 1e3, StrategyOptions(explicit_force_law="pid"))
    with pytest.raises(ValueError, match="no force law"):
        make_force_law(STRATEGY_POSITION, KF_P, KF_I, 1e3)


def _force_servo(puma, **cfg):
    servo = OpspaceServo(puma, ServoConfig(blend_time=0.0, contact_force=2.0, **cfg))
    servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    servo.set_force(0.0, np.array([0, 0, -10.0, 0, 0, 0]))
    return servo


def test_impact_control_runs_its_fig15_sequence_through_the_servo(puma):
    servo = _force_servo(puma, impact_time=0.05)
    servo.set_force_law(0.0, make_force_law(STRATEGY_IMPACT, KF_P, KF_I, 1e3))
    q = puma560().q_home
    c = puma(q)
    dt, phases = 1.0 / 300, {}
    for k in range(200):
        t = k * dt
        f = np.zeros(6) if t < 0.1 else np.array([0, 0, -6.0, 0, 0, 0])
        phases[round(t, 6)] = servo.step(t, q, np.zeros(6), c, 0.0, f, 0.0).phase
    first = min(t for t, p in phases.items() if p != PHASE_FREE_MOTION)
    seq = [(t - first, p) for t, p in sorted(phases.items()) if t >= first]
    # the servo's own eq (48) transition (impact_time 0.05 s) is skipped: impact control's phases appear
    assert all(p == PHASE_IMPACT for tau, p in seq if tau < 0.15 - 1e-9)
    assert all(p == PHASE_BLEND for tau, p in seq if 0.15 + 1e-9 < tau < 0.30 - 1e-9)
    assert all(p == PHASE_FORCE for tau, p in seq if tau > 0.30 + 1e-9)
    assert {PHASE_IMPACT, PHASE_BLEND, PHASE_FORCE} <= {p for _, p in seq}


def test_hybrid_switch_2n_1n_never_chatters_under_0_1n_noise(puma):
    servo = _force_servo(puma)
    servo.set_task(0.0, servo.selection, servo.gains, 2.0, 1.0)      # bidirectional, Volpe & Khosla sec. 6.4
    q = puma560().q_home
    c, rng, dt = puma(q), np.random.default_rng(12), 1.0 / 300
    history = []
    for k in range(1500):
        t = k * dt
        level = 0.0 if t < 1.0 else (3.0 if t < 2.0 else (1.5 if t < 4.0 else 0.5))
        f = np.array([0, 0, -(level + 0.1 * rng.standard_normal()), 0, 0, 0])
        history.append((t, servo.step(t, q, np.zeros(6), c, 0.0, f, 0.0).phase))
    ph = np.array([p for _, p in history])
    changes = int(np.count_nonzero(np.diff((ph != PHASE_FREE_MOTION).astype(int))))
    assert changes == 2                                  # into force control at 3 N, out below 1 N: no chatter
    t_of = np.array([t for t, _ in history])
    assert np.all(ph[(t_of > 2.1) & (t_of < 4.0)] != PHASE_FREE_MOTION)  # 1.5 N +- noise: stays in force control
    assert np.all(ph[t_of > 4.1] == PHASE_FREE_MOTION)
    assert servo.switch.evaluations < 1500 * 150 / 300 + 2          # evaluated at 150 Hz, not every period


def test_invalid_switching_thresholds_are_refused_before_any_change(puma):
    servo = _force_servo(puma)
    sel = servo.selection
    with pytest.raises(ValueError):
        servo.set_task(0.0, TaskSelection(), TaskGains(), 1.0, 2.0)             # off above on
    assert servo.selection is sel and servo.switch is None


@pytest.mark.parametrize("new", [STRATEGY_EXPLICIT_FORCE, STRATEGY_IMPEDANCE])
def test_change_of_strategy_is_bumpless(puma, new):
    """In force control at a steady contact, PI -> a Volpe & Khosla law: the torque step at the switch is
    no larger than the step of a period without a switch plus blend.blend_step_bound's gap * dt / T_b;
    the same switch without preload and blend (T_b = 0) jumps by far more."""
    q = puma560().q_home
    c = puma(q)
    dt = 1.0 / 300

    def run(blend):
        servo = _force_servo(puma, impact_time=0.0)
        servo.cfg.blend_time = blend
        taus = []
        for k in range(200):
            t = k * dt
            f = np.array([0, 0, -8.0, 0, 0, 0])          # a steady 2 N error: the PI integral winds up
            if k == 150:
                law = make_force_law(new, KF_P, KF_I, 1e3)
                if blend > 0:
                    servo.set_force_law(t, law)
                else:
                    servo.force_law = law                  # a plain swap: no preload, no blend
            taus.append(servo.step(t, q, np.zeros(6), c, 0.0, f, 0.0).tau)
        return np.array(taus)

    smooth, swap = run(0.1), run(0.0)
    before = np.abs(np.diff(smooth[140:150], axis=0)).max()          # per-period change without a switch
    step_at_switch = np.abs(smooth[150] - smooth[149]).max()
    jump = np.abs(swap[150] - swap[149]).max()
    assert jump > 0.5                                               # the plain swap jumps (N m) ...
    assert step_at_switch <= before + jump * dt / 0.1 + 1e-9        # ... the bumpless change does not
    assert step_at_switch < jump / 10


def test_hybrid_id_is_the_pi_law(puma):
    assert make_force_law(STRATEGY_HYBRID, KF_P, KF_I, 50.0).name == "pi_force"


def test_contact_force_ceiling_trips_a_controlled_retreat(puma):
    servo = _force_servo(puma, contact_force_max=50.0, retreat_distance=0.02)
    q = puma560().q_home
    c = puma(q)
    o = servo.step(0.0, q, np.zeros(6), c, 0.0, np.array([0, 0, -40.0, 0, 0, 0]), 0.0)
    assert o.hold_reason == "" and servo.ceiling_trips == 0                     # below the ceiling
    o = servo.step(0.004, q, np.zeros(6), c, 0.0, np.array([0, 0, -80.0, 0, 0, 0]), 0.0)
    assert servo.ceiling_trips == 1 and "ceiling" in o.hold_reason
    assert np.all(servo.selection.sigma_f) and np.all(servo.selection.sigma_tau)  # every axis motion-controlled
    np.testing.assert_allclose(servo.goal[0], o.x + np.array([0, 0, 0.02]), atol=1e-12)  # 2 cm off the surface
    for k in range(2, 10):                                                       # latched: one trip, no re-trip
        o = servo.step(0.004 * k, q, np.zeros(6), c, 0.0, np.array([0, 0, -90.0, 0, 0, 0]), 0.0)
    assert servo.ceiling_trips == 1 and o.phase == PHASE_FREE_MOTION
    servo.set_task(0.05, TaskSelection(sigma_f=np.array([True, True, False])), TaskGains())
    assert servo.step(0.054, q, np.zeros(6), c, 0.0, np.zeros(6), 0.0).hold_reason == ""   # a new task resumes

"""Volpe & Khosla 1993 sec. 7 through the whole graph (every node a process, lockstep): the strategy is
chosen by TaskSpec.strategy and runs inside opspace_controller; the qualitative ranking on short runs.

Lockstep runs are deterministic (scheduled commands, seeded noise), so the thresholds below sit between
measured values, not inside a noise band: experiments/volpe_khosla1993/graph_comparison.py --quick.
"""
import numpy as np
import pytest

from experiments.volpe_khosla1993 import graph_comparison as gc
from experiments.volpe_khosla1993.comparison import impact_metrics, tracking_metrics

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def runs(module_domain_id):
    out = {}
    for key, (name, scenario, dur) in {"P": ("P K_fp=0.5", "tracking", 2.2), "I": ("I K_fi=22.5", "tracking", 2.2),
                                       "PD": ("PD filt K_fd=0.3", "tracking", 2.2),
                                       "impact": ("impact -> I", "impact", gc.QUICK_IMPACT_S),
                                       "impact_kfi10": ("impact -> I K_fi=10", "impact", gc.QUICK_IMPACT_S)}.items():
        out[key] = gc.run_case(name, scenario, dur, domain_id=module_domain_id)
    return out


def test_the_taskspec_strategy_runs_in_the_node(runs):
    for key, sid in (("P", 1), ("I", 1), ("PD", 1), ("impact", 4)):
        tr = runs[key]
        after = tr["t"] > tr["first_contact_t"]
        assert tr["first_contact_t"] is not None and np.all(tr["strategy"][after] == sid), key


NOISE_N = 0.12
"""The force sensor's noise, 0.1 N rms (Volpe & Khosla sec. 6.2; force_sensor_driver ``noise_force``),
with a margin: a steady error below it is zero as far as the sensor can tell."""


def test_integral_has_zero_steady_error_and_proportional_a_steady_shortfall(runs):
    """Sec. 7: integral force control has no steady-state error, proportional control falls short.
    The claim as the sensor can see it: |I|'s mean error under the sensor noise, P's shortfall above
    it, at 10 N and 20 N.  Not a ratio of the two: I's error is noise-sized and moves with the last
    bits of the arithmetic (20 N: I -0.01 N in the write-up's run, -0.09 N with an AVX2 CPU's OpenBLAS
    kernels, where P is 0.22 N and a 3x ratio failed)."""
    mp, mi = tracking_metrics(runs["P"]), tracking_metrics(runs["I"])
    for m in (mp, mi):
        assert m["contact_losses"] == 0 and not m["diverged"]
    assert abs(mi["ss_error_10N"]) < NOISE_N and abs(mi["ss_error_20N"]) < NOISE_N, mi
    assert mp["ss_error_10N"] > NOISE_N and mp["ss_error_20N"] > NOISE_N, mp     # f_c - f > 0: short of it


def test_pd_with_appreciable_derivative_gain_is_driven_unstable(runs):
    """Sec. 6.3: noise through the a/(s+a) lag makes the derivative term destabilising.  In these 2.2 s PD
    ripples more at 10 N than I (0.61 N against 0.44 N), misses 10 N by 0.59 N and 20 N by 1.6 N, where I
    holds both within the sensor noise; over the report's 5.5 s run it loses the contact 3 times (row 30).
    Before issue 31 the wrist's chatter had made it worse: 3.8 N of ripple and 3 losses within 2.2 s."""
    mpd, mi = tracking_metrics(runs["PD"]), tracking_metrics(runs["I"])
    assert mpd["ripple_10N"] > mi["ripple_10N"], (mpd, mi)
    assert mpd["ss_error_10N"] > 3 * NOISE_N and mpd["ss_error_20N"] > 1.0, mpd
    assert abs(mi["ss_error_10N"]) < NOISE_N and abs(mi["ss_error_20N"]) < NOISE_N, mi


def test_impact_control_runs_its_fig15_sequence_and_settles(runs):
    tr = runs["impact"]
    m = impact_metrics(tr)
    assert m["stable"] and abs(m["final_error"]) < 0.5, m
    tc = tr["t"] - tr["first_contact_t"]
    ph = tr["phase"]
    dt = 1.0 / gc.graph_rig.SERVO_HZ
    first = {p: float(tc[ph == p].min()) for p in (1, 2, 3)}
    # IMPACT once the measured force passes 2 N: the driver's latency (clumped transfers, 10 ms lockstep
    # wrench delay) and the force's rise put it 10-30 ms after the true first contact ...
    assert 0.0 < first[1] < 0.03, first
    assert abs(first[2] - first[1] - 0.15) <= dt + 1e-9, first  # ... BLEND 0.15 s later ...
    assert abs(first[3] - first[1] - 0.30) <= dt + 1e-9, first  # ... integral force control after 0.30 s
    assert np.all(ph[tc > first[3]] == 3)                        # unidirectional: never back to free motion


def test_impact_control_with_the_lowered_integral_gain_keeps_the_contact(runs):
    """Issue 31, Fig 15's claim on our arm: at 0.5 m/s with the paper's K_fi = 22.5 the tool leaves the surface
    once at the end of the blend; with K_fi = 10 it never does (lowest force after the impact 4.3 N,
    bench/impact_gains.py)."""
    m, paper = impact_metrics(runs["impact_kfi10"]), impact_metrics(runs["impact"])
    assert m["bounces"] == 0 and m["stable"] and abs(m["final_error"]) < 0.5, m
    tc = runs["impact_kfi10"]["t"] - runs["impact_kfi10"]["first_contact_t"]
    assert runs["impact_kfi10"]["f_true"][tc > 0.05].min() > 1.0
    assert paper["bounces"] >= 1, paper                          # the paper's gains on our arm: one bounce

"""Lawrence 1988 in simulation on short runs: eq (3-5) and (4-7) against the first-harmonic
impedance identified from sim_plant, and where the describing function is known to fail."""
import numpy as np
import pytest

from impedance_limits import cli
from experiments.lawrence1988.sim import (
    CartesianSetup,
    JointSetup,
    predict_joint,
    run_cartesian,
    run_joint,
)

SHORT = {"settle_s": 0.3, "settle_cycles": 2, "measure_cycles": 2}


@pytest.fixture(scope="module")
def joint():
    return JointSetup.default()


def _joint(setup, hz, d, rigid=True, **win):
    m, _ = run_joint(setup, 2 * np.pi * hz, d, rigid=rigid, **(win or SHORT))
    return m, predict_joint(setup, m)


def test_joint_impedance_matches_eq_3_5_at_two_amplitudes(joint):
    lin, p_lin = _joint(joint, 3.3, 40.0)
    sat, p_sat = _joint(joint, 3.3, 250.0)
    assert p_lin["l_at_d"] == 1.0 and p_sat["l_at_d"] < 0.5          # linear / well into the limit
    assert sat.peak_torque_ratio >= 0.99                             # the eq (2-2) clip is active
    for m, p in ((lin, p_lin), (sat, p_sat)):
        assert abs(abs(m.Z) / abs(p["Z_at_motion"]) - 1) < 0.10
        assert abs(abs(m.Z) / abs(p["Z_at_d"]) - 1) < 0.10
        assert abs(np.degrees(np.angle(m.Z / p["Z_at_motion"]))) < 5.0
    # the amplitude dependence is real: the limit moves |Z| and its phase away from Z_c
    assert abs(sat.Z) < 0.85 * abs(lin.Z)
    assert np.degrees(np.angle(sat.Z) - np.angle(lin.Z)) > 30.0


def test_flexible_shaft_breaks_the_rigid_prediction_near_its_mode(joint):
    ok, p_ok = _joint(joint, 10.0, 30.0, rigid=False)
    bad, p_bad = _joint(joint, 20.0, 30.0, rigid=False)
    assert abs(abs(ok.Z) / abs(p_ok["Z_at_motion"]) - 1) < 0.10
    assert abs(bad.Z) / abs(p_bad["Z_at_motion"]) - 1 > 0.5          # linear amplitude, still wrong
    assert bad.distortion < 0.05                                    # not a harmonics problem


def test_low_frequency_near_stall_is_not_harmonically_pure(joint):
    m, p = _joint(joint, 0.5, 120.0, settle_s=0.3, settle_cycles=1, measure_cycles=2)
    assert m.distortion > 0.15
    assert abs(abs(m.Z) / abs(p["Z_at_d"]) - 1) > 0.2


def test_cartesian_tip_impedance_matches_eq_4_7():
    s = CartesianSetup.default()
    w = 2 * np.pi * 3.3
    for d, l_max in ((150.0, 1.0), (600.0, 0.9)):
        m, _ = run_cartesian(s, w, d, **SHORT)
        p = s.predict(w, d)
        assert np.min(p["l"]) <= l_max
        assert abs(abs(m.Z) / abs(p["Z"]) - 1) < 0.10
        assert abs(np.degrees(np.angle(m.Z / p["Z"]))) < 5.0


def test_cli_writes_envelope_and_bode(tmp_path, capsys):
    assert cli.main(["--joint", "3", "--zc", "k=2000,b=40", "--freq", "0.5:20:12",
                     "--amplitudes", "50,200", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "d_max" in out and "stiffness ranges" in out
    assert (tmp_path / "bode.png").stat().st_size > 10_000
    assert (tmp_path / "envelope.png").stat().st_size > 5_000
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0


@pytest.mark.parametrize("argv, match", [
    (["--freq", "5:1:3"], "frequency range is empty"),
    (["--zc", "k=nan,b=1"], "parameter k"),
    (["--amplitudes", "-3"], "amplitudes"),
    (["--cartesian", "x", "--zc", "k=1,b=1,m=2"], "omit m"),
    (["--gear-ratio", "-1"], "gear ratio"),
])
def test_cli_bad_input_is_one_clear_error(tmp_path, capsys, argv, match):
    assert cli.main(argv + ["--no-plots", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


def test_cli_prints_one_row_per_frequency_asked_for(tmp_path, capsys):
    """Issue 35: ``--freq 0.2:50:60`` printed every 5th row, 12 of 60, the last at 34 Hz."""
    assert cli.main(["--joint", "3", "--freq", "0.2:50:60", "--no-plots", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    head = next(i for i, line in enumerate(out) if line.strip().startswith("f [Hz]"))
    rows = [line.split() for line in out[head + 1:] if line.strip() and line.split()[0][0].isdigit()]
    assert len(rows) == 60 and float(rows[0][0]) == 0.2 and float(rows[-1][0]) == 50.0, rows[-1]

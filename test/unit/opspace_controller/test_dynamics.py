"""Dynamic coefficients against Pinocchio's own quantities (Khatib 1987 eqs. (18), (36)-(40), (51)-(52))."""
import numpy as np
import pinocchio as pin
import pytest

from opspace_controller.dynamics import DynamicsCoefficientsLaw, qd2, qdqd, velocity_term
from robot_models import planar_2link, planar_3link, puma560

RNG = np.random.default_rng(11)


def configurations(n, k=5):
    return [RNG.uniform(-1.5, 1.5, n) for _ in range(k)]


def test_lambda_and_jbar_against_pinocchio(puma):
    for q in configurations(6):
        c = puma(q)
        M = pin.crba(puma.model, puma.model.createData(), q)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(puma.model, puma.model.createData(), q, puma.frame_id, pin.LOCAL_WORLD_ALIGNED)
        if c.singular:
            continue
        Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        np.testing.assert_allclose(c.Lambda, Lam, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(c.Jbar, np.linalg.solve(M, J.T) @ Lam, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(c.A, M, atol=1e-12)
        np.testing.assert_allclose(J @ c.Jbar, np.eye(6), atol=1e-8)      # Jbar is a generalised inverse


def test_velocity_term_matches_pinocchio(puma):
    """B[qd qd] + C[qd^2] = b(q, qd) (eq. 36) and B~ / C~ (eq. 40) give b - J^T Lambda h (eq. 35)."""
    data = puma.model.createData()
    for q in configurations(6):
        qd = RNG.uniform(-2, 2, 6)
        c = puma(q, qd)
        b = pin.nonLinearEffects(puma.model, data, q, qd) - pin.computeGeneralizedGravity(puma.model, data, q)
        np.testing.assert_allclose(c.B @ qdqd(qd) + c.C @ qd2(qd), b, rtol=1e-9, atol=1e-9)
        # h = Jdot qd by finite differences of the Jacobian along qd
        eps = 1e-6
        Jd = (puma.jacobian(q + eps * qd) - puma.jacobian(q - eps * qd)) / (2 * eps)
        h = Jd @ qd
        np.testing.assert_allclose(velocity_term(c.Btilde, c.Ctilde, qd), b - c.J.T @ c.Lambda @ h,
                                   rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(c.g, pin.computeGeneralizedGravity(puma.model, data, q), atol=1e-12)


def test_decoupled_acceleration_is_the_command(puma):
    """Eq. (41): Gamma = J^T Lambda F* + B~[qdqd] + C~[qd^2] + g gives xdd = F* on the rigid arm."""
    data = puma.model.createData()
    for q in configurations(6, 3):
        qd = RNG.uniform(-1, 1, 6)
        c = puma(q, qd)
        if c.singular:
            continue
        F = RNG.normal(size=6)
        tau = c.J.T @ c.Lambda @ F + velocity_term(c.Btilde, c.Ctilde, qd) + c.g
        qdd = pin.aba(puma.model, data, q, qd, tau)
        xdd = c.J @ qdd + puma.h(q, qd)
        np.testing.assert_allclose(xdd, F, atol=1e-6)


def test_redundant_lambda_eq51_and_nullspace_eq55():
    """n > m: Lambda_r = (J A^-1 J^T)^-1 (eq. 51); [I - J^T Jbar^T] Gamma_0 gives no end-effector
    acceleration (eq. 55) from rest."""
    law = DynamicsCoefficientsLaw(planar_3link(), frame="ee", axes=(0, 1), tool=None)
    data = law.model.createData()
    for q in configurations(3):
        c = law(q)
        assert c.Lambda.shape == (2, 2) and c.Jbar.shape == (3, 2)
        np.testing.assert_allclose(c.Lambda, np.linalg.inv(c.J @ np.linalg.solve(c.A, c.J.T)), rtol=1e-9)
        g0 = RNG.normal(size=3)
        tau = (np.eye(3) - c.J.T @ c.Jbar.T) @ g0
        qdd = pin.aba(law.model, data, q, np.zeros(3), tau + c.g)
        np.testing.assert_allclose(c.J @ qdd, 0.0, atol=1e-9)
        assert np.linalg.norm(qdd) > 1e-3                                    # the joints do move


def test_singular_configuration_publishes_the_well_conditioned_subspace():
    law = DynamicsCoefficientsLaw(planar_2link(), frame="ee", axes=(0, 1), tool=None, s0=0.1)
    c = law(np.array([0.3, 1e-4]))                                           # arm stretched: singular
    assert c.singular and c.rank == 1 and c.s < 0.1
    assert np.all(np.isfinite(c.Lambda)) and np.abs(c.Lambda).max() < 100.0
    u = c.U_singular[:, 0]
    np.testing.assert_allclose(c.Lambda @ u, 0.0, atol=1e-9)                 # no force along the singular direction
    far = law(np.array([0.3, 1.2]))
    assert not far.singular and far.rank == 2


def test_bad_input_is_refused(puma):
    with pytest.raises(ValueError):
        puma(np.full(6, np.nan))
    with pytest.raises(ValueError):
        puma(np.zeros(5))
    with pytest.raises(ValueError):
        DynamicsCoefficientsLaw(puma560(), frame="nowhere")
    with pytest.raises(ValueError):
        DynamicsCoefficientsLaw(planar_2link(), frame="ee", axes=(0, 1, 2, 3), tool=None)


def test_the_joints_a_tip_contact_locks_come_from_the_robot_data():
    """Issue 31: constrained_in_contact flags the PUMA's wrist joints 4 and 5 only; planar arms none."""
    from opspace_controller.coeff_msg import make_dynamics
    assert make_dynamics("puma560", "tool0", range(6), 0.02).contact_locked.tolist() == [
        False, False, False, True, True, False]
    assert not make_dynamics("planar_2link", "ee", (0, 1), 0.02).contact_locked.any()

"""PUMA 560 Pinocchio model vs Corke's Robotics Toolbox (independent DH/RNE code)."""
import numpy as np
import pinocchio as pin
import pytest
import roboticstoolbox as rtb  # test-only dependency

from robot_models import puma560


@pytest.fixture(scope="module")
def models():
    robot = puma560(with_motor_inertia=True)
    ref = rtb.models.DH.Puma560()
    return robot, ref, ref.nofriction(coulomb=True, viscous=True)


def _states(n=5, seed=3):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6)) for _ in range(n)]


def test_mass_matrix_gravity_coriolis_match_toolbox(models):
    robot, ref, ref_nf = models
    m, d = robot.model, robot.model.createData()
    for q, qd in _states():
        mass = pin.crba(m, d, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        np.testing.assert_allclose(mass, ref.inertia(q), atol=1e-9)
        g = pin.computeGeneralizedGravity(m, d, q)
        np.testing.assert_allclose(g, ref.gravload(q), atol=1e-9)
        b = pin.nonLinearEffects(m, d, q, qd) - g
        np.testing.assert_allclose(b, ref_nf.rne(q, qd, np.zeros(6), gravity=[0, 0, 0]),
                                   atol=1e-9)


def test_kinematics_and_jacobian_match_toolbox(models):
    robot, ref, _ = models
    m, d = robot.model, robot.model.createData()
    fid = robot.ee_frame_id()
    for q, _ in _states(seed=5):
        pin.framesForwardKinematics(m, d, q)
        np.testing.assert_allclose(d.oMf[fid].homogeneous, ref.fkine(q).A, atol=1e-9)
        jac = pin.computeFrameJacobian(m, d, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(jac, ref.jacob0(q), atol=1e-9)


def test_armature_is_reflected_motor_inertia(models):
    robot, ref, _ = models
    jm_g2 = np.array([l.Jm * l.G ** 2 for l in ref.links])
    np.testing.assert_allclose(robot.model.armature, jm_g2, rtol=1e-12)
    bare = puma560(with_motor_inertia=False)
    assert np.all(bare.model.armature == 0)
    q = np.array([0.1, 0.7, -2.0, 0.3, 0.5, 0.2])
    dm = (pin.crba(robot.model, robot.model.createData(), q)
          - pin.crba(bare.model, bare.model.createData(), q))
    np.testing.assert_allclose(np.diag(dm), jm_g2, rtol=1e-12)


def test_aba_inverts_rnea(models):
    robot, _, _ = models
    m, d = robot.model, robot.model.createData()
    q, qd = _states(1, seed=9)[0]
    tau = np.array([3.0, -20.0, 5.0, 0.2, -0.1, 0.05])
    qdd = pin.aba(m, d, q, qd, tau).copy()
    np.testing.assert_allclose(pin.rnea(m, d, q, qd, qdd), tau, atol=1e-9)


def test_the_joint_names_and_the_start_posture_are_the_models():
    from robot_models import PUMA560_JOINTS, PUMA560_QN, PUMA560_Q_TOOL_DOWN, ToolParams
    from robot_models.wrist_frames import WristFrames
    robot = puma560(with_motor_inertia=False)
    assert tuple(robot.model.names[1:]) == PUMA560_JOINTS
    assert PUMA560_Q_TOOL_DOWN[4] == -PUMA560_QN[4]                      # qn with the wrist bent the other way
    z_tool = WristFrames(robot, tip_offset=ToolParams().tip_offset).tip_pose(PUMA560_Q_TOOL_DOWN)[0][:, 2]
    assert z_tool[2] < -0.999                                              # tool0 z points straight down

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coopenv.sim import Robot, World, urdf_path


@pytest.fixture
def robot():
    with World() as w:
        yield Robot(w, urdf_path("youbot.urdf"))


def test_joint_partition(robot):
    assert robot.n == 8 and robot.n_base == 3 and robot.n_arm == 5
    assert robot.joint_names[:3] == ["base_x", "base_y", "base_yaw"]
    np.testing.assert_allclose(robot.effort_limits[3:], [9.5, 9.5, 6.0, 2.0, 1.0])


@pytest.mark.parametrize("seed", range(5))
def test_jacobian_matches_finite_differences(robot, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -3)
    hi = np.where(np.isfinite(robot.upper_limits), robot.upper_limits, 3)
    q = rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3)) * 0.8
    robot.reset_joints(q)
    J = robot.state.jacobian.copy()
    # pybullet's forward kinematics runs in single precision: central differences, h = 1e-3
    h = 1e-3
    for j in range(robot.n):
        dq = np.zeros(robot.n)
        dq[j] = h
        robot.reset_joints(q + dq)
        p_plus, R_plus = robot.state.ee_pos.copy(), robot.state.ee_rot.copy()
        robot.reset_joints(q - dq)
        p_minus, R_minus = robot.state.ee_pos.copy(), robot.state.ee_rot.copy()
        dp = (p_plus - p_minus) / (2 * h)
        dw = Rotation.from_matrix(R_plus @ R_minus.T).as_rotvec() / (2 * h)
        np.testing.assert_allclose(J[:3, j], dp, atol=5e-4)
        np.testing.assert_allclose(J[3:, j], dw, atol=5e-4)


def test_twist_is_jacobian_times_qdot(robot):
    q = np.array([0.3, -0.2, 0.5, 0.2, -0.3, 1.2, 0.4, 1.0])
    qd = np.array([0.1, 0.2, -0.3, 0.5, -0.4, 0.3, 0.2, -0.6])
    robot.reset_joints(q, qd)
    np.testing.assert_allclose(robot.state.ee_twist, robot.ee_velocity(), atol=1e-9)


def test_gravity_torques_hold_the_arm_still(robot):
    """With tau = g(q) and no other input, a free-standing arm stays where it is."""
    q = np.array([0.0, 0.0, 0.0, 0.3, 0.4, 0.8, -0.5, 0.2])
    robot.reset_joints(q)
    for _ in range(480):
        robot.apply_torques(robot.state.gravity)
        robot.world.step()
        robot.update()
    np.testing.assert_allclose(robot.state.q, q, atol=1e-3)
    assert robot.state.gravity[4] != 0.0  # the shoulder does carry load


def test_missing_urdf_raises():
    with World() as w:
        with pytest.raises(ValueError, match="urdf_path"):
            Robot(w, "/nonexistent/robot.urdf")
        with pytest.raises(ValueError, match="ee_link_name"):
            Robot(w, urdf_path("youbot.urdf"), ee_link_name="no_such_link")

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from coopenv import spatial

finite = st.floats(-3.0, 3.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
eta_ok = st.tuples(st.floats(-3.1, 3.1), st.floats(-1.4, 1.4), st.floats(-3.1, 3.1)).map(np.array)


@given(vec3, vec3)
def test_skew_is_cross_product(a, b):
    np.testing.assert_allclose(spatial.skew(a) @ b, np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(spatial.skew(a), -spatial.skew(a).T)


@given(eta_ok)
def test_rpy_convention_matches_pybullet(eta):
    q_pb = pb.getQuaternionFromEuler(list(eta))
    R_pb = np.array(pb.getMatrixFromQuaternion(q_pb)).reshape(3, 3)
    np.testing.assert_allclose(spatial.rpy_to_matrix(eta), R_pb, atol=1e-9)
    np.testing.assert_allclose(spatial.matrix_to_rpy(R_pb), eta, atol=1e-7)
    np.testing.assert_allclose(spatial.quat_to_rpy(q_pb), eta, atol=1e-7)


@settings(max_examples=200)
@given(eta_ok, vec3)
def test_representation_jacobian_matches_finite_differences(eta, eta_dot):
    """omega = T(eta) etadot, with omega read off dR/dt R^T by central differences."""
    h = 1e-6
    R_plus = spatial.rpy_to_matrix(eta + h * eta_dot)
    R_minus = spatial.rpy_to_matrix(eta - h * eta_dot)
    Rdot = (R_plus - R_minus) / (2 * h)
    W = Rdot @ spatial.rpy_to_matrix(eta).T
    omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    J = spatial.representation_jacobian(eta)
    xdot = np.concatenate(([0.1, -0.2, 0.3], eta_dot))
    v = J @ xdot
    np.testing.assert_allclose(v[:3], [0.1, -0.2, 0.3])
    np.testing.assert_allclose(v[3:], omega_fd, atol=1e-6)
    np.testing.assert_allclose(spatial.representation_jacobian_inv(eta) @ J, np.eye(6), atol=1e-9)


def test_representation_jacobian_singular_at_pitch_half_pi():
    assert abs(np.linalg.det(spatial.euler_rate_matrix([0.2, np.pi / 2, 0.3]))) < 1e-12
    with pytest.raises(ValueError, match="singularity"):
        spatial.representation_jacobian_inv([0.0, np.pi / 2, 0.0])


@settings(max_examples=200)
@given(eta_ok, vec3, vec3, vec3)
def test_object_to_agent_jacobian_gives_grasp_point_twist(eta, p_local, lin, omega):
    """A point fixed on a rigid body moves with J_oi v_o (finite differences of its trajectory)."""
    p_o = np.array([0.3, -0.1, 0.4])
    R0 = Rotation.from_euler("xyz", eta)

    def point(t):
        R = Rotation.from_rotvec(omega * t) * R0  # omega in the world frame
        return p_o + lin * t + R.apply(p_local)

    h = 1e-6
    pdot_fd = (point(h) - point(-h)) / (2 * h)
    p_io_world = R0.apply(p_local)
    v_i = spatial.object_to_agent_jacobian(p_io_world) @ np.concatenate((lin, omega))
    np.testing.assert_allclose(v_i[:3], pdot_fd, atol=1e-5)
    np.testing.assert_allclose(v_i[3:], omega)


@given(vec3, vec3, vec3)
def test_inverse_transpose_produces_the_wanted_object_wrench(p_io, f, m):
    """u_i = J_oi^-T w applied at the grasp point is the wrench w about the centre of mass."""
    u = spatial.object_to_agent_jacobian_inv_transpose(p_io) @ np.concatenate((f, m))
    np.testing.assert_allclose(u[:3], f, atol=1e-12)
    np.testing.assert_allclose(u[3:] + np.cross(p_io, u[:3]), m, atol=1e-9)
    np.testing.assert_allclose(
        spatial.object_to_agent_jacobian(p_io).T @ spatial.object_to_agent_jacobian_inv_transpose(p_io),
        np.eye(6),
        atol=1e-12,
    )


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="p_io"):
        spatial.object_to_agent_jacobian([1.0, 2.0])
    with pytest.raises(ValueError, match="eta"):
        spatial.representation_jacobian(np.zeros(4))


@given(st.floats(-50, 50))
def test_wrap_angle(a):
    w = spatial.wrap_angle(a)
    assert -np.pi <= w < np.pi
    assert np.isclose(np.cos(w), np.cos(a)) and np.isclose(np.sin(w), np.sin(a))


@given(eta_ok, vec3)
def test_rotate_rpy_is_the_rotation_matrix_applied(eta, x):
    np.testing.assert_allclose(spatial.rotate_rpy(eta, x), spatial.rpy_to_matrix(eta) @ x, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(0, 2**31 - 1))
def test_internal_wrenches_are_the_null_space_part_of_the_grasp_map(n, seed):
    """u - G^+ G u, computed without G^+: equal to the pseudo-inverse's, with no net wrench, and
    the rest of u is the least-norm split of u's net wrench."""
    from coopenv.spatial import grasp_matrix, internal_wrenches

    rng = np.random.default_rng(seed)
    p, u = rng.normal(0, 0.5, (n, 3)), rng.normal(0, 5.0, (n, 6))
    G = grasp_matrix(p)
    internal = internal_wrenches(p, u)
    expected = u.reshape(-1) - np.linalg.pinv(G) @ (G @ u.reshape(-1))
    np.testing.assert_allclose(internal.reshape(-1), expected, atol=1e-9)
    np.testing.assert_allclose(G @ internal.reshape(-1), 0.0, atol=1e-9)


def test_a_squeeze_is_internal_and_a_shared_lift_is_not():
    from coopenv.spatial import internal_wrenches

    p = np.array([[0.3, 0.0, 0.0], [-0.3, 0.0, 0.0]])
    squeeze = np.array([[-2.0, 0, 0, 0, 0, 0], [2.0, 0, 0, 0, 0, 0]])
    np.testing.assert_allclose(internal_wrenches(p, squeeze), squeeze, atol=1e-12)
    lift = np.array([[0, 0, 1.0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]])
    np.testing.assert_allclose(internal_wrenches(p, lift), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="u must be"):
        internal_wrenches(p, np.zeros((3, 6)))
    with pytest.raises(ValueError, match="p_io"):
        internal_wrenches(np.full((2, 3), np.nan), lift)

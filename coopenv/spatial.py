"""Spatial math of the paper: skew matrices, roll-pitch-yaw, J_or and J_oi.

Conventions (see the README): a pose is x = [p, eta] with eta = (roll, pitch, yaw) and
R(eta) = Rz(yaw) Ry(pitch) Rx(roll) (pybullet's Euler convention, scipy's extrinsic "xyz").
A twist is v = [pdot, omega] with omega in the world frame.

Rotations go through :mod:`scipy.spatial.transform`; the functions here add the paper's
Jacobians, which are closed-form matrices of the Euler angles.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from .jit import kernel

__all__ = [
    "skew",
    "grasp_matrix",
    "internal_wrenches",
    "internal_wrenches_into",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "rotate_rpy",
    "quat_to_rpy",
    "rpy_to_quat",
    "euler_rate_matrix",
    "euler_rate_matrix_inv",
    "representation_jacobian",
    "representation_jacobian_inv",
    "object_to_agent_jacobian",
    "object_to_agent_jacobian_inv_transpose",
    "agent_wrench_into",
    "wrap_angle",
    "quat_to_matrix_rpy",
    "matrix_to_rpy_into",
]


def _vec3(a, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {arr.shape}")
    return arr


def skew(a) -> np.ndarray:
    """S(a) of the paper's Section III: the matrix with S(a) b = a x b."""
    a = _vec3(a, "a")
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rpy_to_matrix(eta) -> np.ndarray:
    """Rotation matrix R(eta) = Rz(yaw) Ry(pitch) Rx(roll) (the closed-form product; the tests
    check it against pybullet and scipy). Cheap enough for the control loop."""
    r, p, y = _vec3(eta, "eta")
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R) -> np.ndarray:
    """Roll-pitch-yaw of a rotation matrix R = Rz Ry Rx (pitch in [-pi/2, pi/2]), closed form."""
    pitch = -math.asin(max(-1.0, min(1.0, R[2][0])))
    return np.array([math.atan2(R[2][1], R[2][2]), pitch, math.atan2(R[1][0], R[0][0])])


def rotate_rpy(eta, x) -> tuple[float, float, float]:
    """R(eta) x on plain floats (no arrays: the control loop's version of rpy_to_matrix(eta) @ x)."""
    cr, sr = math.cos(eta[0]), math.sin(eta[0])
    cp, sp = math.cos(eta[1]), math.sin(eta[1])
    cy, sy = math.cos(eta[2]), math.sin(eta[2])
    return (
        cy * cp * x[0] + (cy * sp * sr - sy * cr) * x[1] + (cy * sp * cr + sy * sr) * x[2],
        sy * cp * x[0] + (sy * sp * sr + cy * cr) * x[1] + (sy * sp * cr - cy * sr) * x[2],
        -sp * x[0] + cp * sr * x[1] + cp * cr * x[2],
    )


def quat_to_rpy(quat) -> np.ndarray:
    """Roll-pitch-yaw of a quaternion in pybullet's (x, y, z, w) order."""
    return Rotation.from_quat(np.asarray(quat, dtype=float)).as_euler("xyz")


def rpy_to_quat(eta) -> np.ndarray:
    """Quaternion (x, y, z, w) of roll-pitch-yaw angles."""
    return Rotation.from_euler("xyz", _vec3(eta, "eta")).as_quat()


def wrap_angle(angle):
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def euler_rate_matrix(eta) -> np.ndarray:
    """T(eta) with omega = T(eta) etadot for R = Rz(yaw) Ry(pitch) Rx(roll).

    det T = cos(pitch): singular at pitch = +-pi/2 (the paper's Assumption 1).
    """
    _, pitch, yaw = _vec3(eta, "eta")
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def euler_rate_matrix_inv(eta) -> np.ndarray:
    """T(eta)^-1, so etadot = T^-1 omega. Raises ValueError at the singularity |cos pitch| < 1e-9."""
    _, pitch, yaw = _vec3(eta, "eta")
    cp, sp = np.cos(pitch), np.sin(pitch)
    if abs(cp) < 1e-9:
        raise ValueError(f"eta: pitch {pitch!r} is at the roll-pitch-yaw singularity (Assumption 1)")
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array(
        [
            [cy / cp, sy / cp, 0.0],
            [-sy, cy, 0.0],
            [cy * sp / cp, sy * sp / cp, 1.0],
        ]
    )


def representation_jacobian(eta) -> np.ndarray:
    """J_or(eta) (6 x 6) of Section IV.A: v_o = J_or xdot_o, identity on the linear part."""
    J = np.eye(6)
    J[3:, 3:] = euler_rate_matrix(eta)
    return J


def representation_jacobian_inv(eta) -> np.ndarray:
    """J_or(eta)^-1: xdot_o = J_or^-1 v_o."""
    J = np.eye(6)
    J[3:, 3:] = euler_rate_matrix_inv(eta)
    return J


def object_to_agent_jacobian(p_io) -> np.ndarray:
    """J_oi of eq. (6): maps the object twist v_o to the twist of the grasp point i.

    p_io is the grasp point's offset from the object's centre of mass, in the world frame:
    pdot_i = pdot_o + omega_o x p_io = pdot_o + S(-p_io) omega_o, omega_i = omega_o.
    """
    J = np.eye(6)
    J[:3, 3:] = skew(-_vec3(p_io, "p_io"))
    return J


def object_to_agent_jacobian_inv_transpose(p_io) -> np.ndarray:
    """J_oi^-T: the agent wrench u_i that produces the object wrench w, u_i = J_oi^-T w.

    With J_oi = [[I, S(-p)], [0, I]], J_oi^-1 = [[I, S(p)], [0, I]] and
    J_oi^-T = [[I, 0], [S(p)^T, I]] = [[I, 0], [-S(p), I]]: the force is passed through and the
    moment of that force about the centre of mass is taken off.
    """
    J = np.eye(6)
    J[3:, :3] = -skew(_vec3(p_io, "p_io"))
    return J


def grasp_matrix(p_io) -> np.ndarray:
    """G = [J_o1^T ... J_oN^T] (6 x 6N): the object wrench sum_i J_oi^T u_i that the agents'
    wrenches u_i (at their grasp points) exert at the centre of mass, the moment of each force
    about it included. ``p_io``: (N, 3) grasp offsets in the world frame (eq. (6))."""
    p = np.asarray(p_io, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"p_io must be a finite (N, 3) array, got shape {p.shape}")
    n = p.shape[0]
    G = np.zeros((6, 6 * n))
    for i in range(n):
        G[:, 6 * i:6 * i + 6] = np.eye(6)
        G[3:, 6 * i:6 * i + 3] = skew(p[i])
    return G


def internal_wrenches(p_io, u) -> np.ndarray:
    """The internal part of the agents' wrenches: u - G^+ G u (G: :func:`grasp_matrix`), the
    component that cancels in the object's net wrench (squeezing or pulling the object apart).
    The rest, G^+ G u, is the least-norm split of the same net wrench over the grasps. (N, 6).

    Without forming G^+ = G^T (G G^T)^-1: G G^T = sum_i [[I, S_i^T], [S_i, S_i S_i^T + I]]
    (S_i = S(p_io,i)) is 6 x 6, and G_i^T lambda = [lambda_f + lambda_m x p_i; lambda_m]."""
    p = np.asarray(p_io, dtype=float)
    u = np.asarray(u, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"p_io must be a finite (N, 3) array, got shape {p.shape}")
    if u.shape != (p.shape[0], 6):
        raise ValueError(f"u must be (N, 6) for {p.shape[0]} grasps, got shape {u.shape}")
    out = np.empty((p.shape[0], 6))
    internal_wrenches_into(np.ascontiguousarray(p), np.ascontiguousarray(u), out)
    return out


# ---------------------------------------------------------------------------- compiled helpers
@kernel
def matrix_to_rpy_into(R, eta):
    """Compiled :func:`matrix_to_rpy`: roll-pitch-yaw of R = Rz Ry Rx into ``eta`` (3,)."""
    s = R[2, 0]
    s = -1.0 if s < -1.0 else (1.0 if s > 1.0 else s)
    eta[0] = math.atan2(R[2, 1], R[2, 2])
    eta[1] = -math.asin(s)
    eta[2] = math.atan2(R[1, 0], R[0, 0])


@kernel
def quat_to_matrix_rpy(quat, R, eta):
    """Rotation matrix and roll-pitch-yaw of a unit quaternion (x, y, z, w), in place."""
    x, y, z, w = quat[0], quat[1], quat[2], quat[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    matrix_to_rpy_into(R, eta)


@kernel
def agent_wrench_into(eta, p_local, w, out):
    """u_i = J_oi^-T w (eq. (6)) without forming the matrix: the force f, and the moment less
    p_io x f, with p_io = R(eta) p_local the grasp offset in the world frame. ``out`` may be ``w``."""
    cr, sr = math.cos(eta[0]), math.sin(eta[0])
    cp, sp = math.cos(eta[1]), math.sin(eta[1])
    cy, sy = math.cos(eta[2]), math.sin(eta[2])
    o0, o1, o2 = p_local[0], p_local[1], p_local[2]
    p0 = cy * cp * o0 + (cy * sp * sr - sy * cr) * o1 + (cy * sp * cr + sy * sr) * o2
    p1 = sy * cp * o0 + (sy * sp * sr + cy * cr) * o1 + (sy * sp * cr - cy * sr) * o2
    p2 = -sp * o0 + cp * sr * o1 + cp * cr * o2
    f0, f1, f2, m0, m1, m2 = w[0], w[1], w[2], w[3], w[4], w[5]
    out[0], out[1], out[2] = f0, f1, f2
    out[3] = m0 - (p1 * f2 - p2 * f1)
    out[4] = m1 - (p2 * f0 - p0 * f2)
    out[5] = m2 - (p0 * f1 - p1 * f0)


@kernel
def internal_wrenches_into(p, u, out):
    """:func:`internal_wrenches` compiled: ``out`` (N, 6) gets u - G^+ G u for grasp offsets ``p``
    (N, 3) and wrenches ``u`` (N, 6), through the 6 x 6 system G G^T lambda = G u."""
    n = p.shape[0]
    net = np.zeros(6)
    gg = np.zeros((6, 6))
    c0 = c1 = c2 = 0.0
    for i in range(n):
        px, py, pz = p[i, 0], p[i, 1], p[i, 2]
        fx, fy, fz = u[i, 0], u[i, 1], u[i, 2]
        net[0] += fx
        net[1] += fy
        net[2] += fz
        net[3] += u[i, 3] + py * fz - pz * fy
        net[4] += u[i, 4] + pz * fx - px * fz
        net[5] += u[i, 5] + px * fy - py * fx
        c0 += px
        c1 += py
        c2 += pz
        # S S^T = |p|^2 I - p p^T
        sq = px * px + py * py + pz * pz
        for a in range(3):
            for b in range(3):
                gg[3 + a, 3 + b] -= p[i, a] * p[i, b]
            gg[3 + a, 3 + a] += sq + 1.0
    for a in range(3):
        gg[a, a] = n
    # lower-left S(c), upper-right S(c)^T = -S(c)
    gg[3, 1], gg[3, 2] = -c2, c1
    gg[4, 0], gg[4, 2] = c2, -c0
    gg[5, 0], gg[5, 1] = -c1, c0
    for a in range(3):
        for b in range(3):
            gg[a, 3 + b] = gg[3 + b, a]
    lam = np.linalg.solve(gg, net)
    for i in range(n):
        px, py, pz = p[i, 0], p[i, 1], p[i, 2]
        # G_i^T lambda = [lambda_f + lambda_m x p_i; lambda_m]
        out[i, 0] = u[i, 0] - (lam[0] + lam[4] * pz - lam[5] * py)
        out[i, 1] = u[i, 1] - (lam[1] + lam[5] * px - lam[3] * pz)
        out[i, 2] = u[i, 2] - (lam[2] + lam[3] * py - lam[4] * px)
        out[i, 3] = u[i, 3] - lam[3]
        out[i, 4] = u[i, 4] - lam[4]
        out[i, 5] = u[i, 5] - lam[5]

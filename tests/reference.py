"""Slow per-robot reference computations (numpy, one robot at a time), kept here to check the
package's compiled, batched kernels against."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from coopenv.actuation import ActuationConfig


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _approach_yaw(R) -> float:
    return math.atan2(R[1, 2], R[0, 2])


def reference_torques(config: ActuationConfig, n_base: int, effort, ref_position, ref_yaw, wrench,
                      q, qd, ee_pos, ee_rot, jacobian, gravity, damping=None) -> np.ndarray:
    """tau = J^T u + (I - J^+ J) [tau_b; 0] + g + beta D qd (Section V.C, and the arm joints'
    damping compensation), written out in numpy; ``damping`` is the joints' URDF D (default 0)."""
    yaw = q[2]
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = ee_pos[0] - q[0], ee_pos[1] - q[1]
    rx, ry = ref_position[0], ref_position[1]
    ex = dx - (c * rx - s * ry)
    ey = dy - (s * rx + c * ry)
    e_yaw = _wrap(_approach_yaw(ee_rot) - yaw - ref_yaw)
    v_rel = jacobian[:, n_base:] @ qd[n_base:]
    fx = config.base_stiffness * ex + config.base_damping * v_rel[0]
    fy = config.base_stiffness * ey + config.base_damping * v_rel[1]
    m_z = config.base_yaw_stiffness * e_yaw + config.base_yaw_damping * v_rel[5]
    tb = np.zeros(q.shape[0])
    tb[:3] = (fx, fy, dx * fy - dy * fx + m_z)
    # y = (J J^T + lambda I)^-1 J tb through the SVD J = U S V^T: y = U S (S^2 + lambda)^-1 V^T tb,
    # without forming J J^T (whose rounding would cost cond(J)^2 in accuracy)
    U, s, Vt = np.linalg.svd(jacobian, full_matrices=False)
    if s.min() ** 2 + config.pinv_damping <= 1e-12 * (s.max() ** 2 + config.pinv_damping):
        raise FloatingPointError("J J^T + lambda I is numerically singular")
    y = U @ ((s / (s * s + config.pinv_damping)) * (Vt @ tb))
    tau = jacobian.T @ (np.asarray(wrench, dtype=float) - y) + tb + gravity
    if damping is not None:
        arm = np.arange(q.shape[0]) >= n_base
        tau = tau + np.where(arm, config.arm_damping_compensation * np.asarray(damping), 0.0) * qd
    if config.clip_torques:
        tau = np.clip(tau, -effort, effort)
    return tau


def pybullet_kinematics(robot, q):
    """End-effector position and rotation (getLinkState's centre-of-mass frame, which is the link
    frame of the massless ee_link), Jacobian and gravity torques, all from pybullet."""
    cid, body = robot.world.client_id, robot.body_id
    for j, qi in zip(robot.joint_indices, q):
        pb.resetJointState(body, j, float(qi), 0.0, physicsClientId=cid)
    ls = pb.getLinkState(body, robot.ee_link, computeForwardKinematics=1, physicsClientId=cid)
    zeros = [0.0] * robot.n
    lin, ang = pb.calculateJacobian(body, robot.ee_link, (0.0, 0.0, 0.0), list(map(float, q)), zeros, zeros,
                                    physicsClientId=cid)
    grav = pb.calculateInverseDynamics(body, list(map(float, q)), zeros, zeros, physicsClientId=cid)
    R = np.array(pb.getMatrixFromQuaternion(ls[1], physicsClientId=cid)).reshape(3, 3)
    return np.array(ls[0]), R, np.array(lin + ang), np.array(grav)

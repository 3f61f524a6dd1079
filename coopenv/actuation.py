"""Wrench-to-torque actuation of every agent, after the paper's Section V.C.

For agent i with end-effector wrench u_i (world frame, [force; moment] at the grasp point):

    tau_i = J_i^T u_i + (I - J_i^+ J_i) [tau_b_i; 0] + g_i(q_i)

* J_i^T u_i produces the wrench at the end-effector;
* g_i(q_i) holds the robot's own weight (pybullet's inverse dynamics at zero velocity);
* tau_b_i = J_b_i^T (K_b e_i + D_b edot_i) is the base controller: e_i is the drift of the
  end-effector's pose in the base frame, B_i p_i, from its value at the initial grasp, expressed in
  the world frame (position, and yaw of the approach axis); edot_i its rate (the arm joints' share
  of the end-effector twist). The paper writes tau_b = -J_b K_bx (B p^d - B p); J_b^T is what
  maps an operational-space force to the base joints, and the damping term is added so that the
  22 kg bases do not oscillate. Projected through the null space (I - J^+ J) it moves the base
  without moving the end-effector, so the bases follow the object over metres.

The torques are clipped to the URDF effort limits (scaled by ``effort_scale``).
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from scipy.linalg.lapack import dposv as _lapack_dposv

from .sim.robot import Robot, RobotState

__all__ = ["ActuationConfig", "Actuator"]


@dataclass(frozen=True)
class ActuationConfig:
    """Gains and limits of the actuation layer.

    Attributes:
        base_stiffness: K_b on the end-effector's planar position drift in the base frame, N/m
            (default 400).
        base_damping: D_b on its rate, N s/m (default 150).
        base_yaw_stiffness: K_b on the yaw drift of the approach axis, N m/rad (default 60).
        base_yaw_damping: D_b on its rate, N m s/rad (default 15).
        clip_torques: clip the torques to the effort limits (default True).
        effort_scale: multiplies the URDF effort limits (default 1.0).
        pinv_damping: Tikhonov term added to J J^T in the null-space projector (default 1e-8).
    """

    base_stiffness: float = 400.0
    base_damping: float = 150.0
    base_yaw_stiffness: float = 60.0
    base_yaw_damping: float = 15.0
    clip_torques: bool = True
    effort_scale: float = 1.0
    pinv_damping: float = 1e-8

    def __post_init__(self) -> None:
        for name in ("base_stiffness", "base_damping", "base_yaw_stiffness", "base_yaw_damping", "pinv_damping"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a non-negative finite number, got {v!r}")
        if not (isinstance(self.effort_scale, (int, float)) and self.effort_scale > 0):
            raise ValueError(f"effort_scale must be positive, got {self.effort_scale!r}")


def _dposv(A: np.ndarray, b: np.ndarray):
    """Solve A x = b for symmetric positive-definite A (LAPACK dposv, without numpy's overhead)."""
    _, x, info = _lapack_dposv(A, b)
    return x, info


def _approach_yaw(R: np.ndarray) -> float:
    """Heading of the end-effector's approach axis (its z column) on the floor."""
    return math.atan2(R[1, 2], R[0, 2])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class Actuator:
    """Turns one robot's end-effector wrench into joint torques (Section V.C)."""

    def __init__(self, robot: Robot, config: ActuationConfig | None = None):
        self.robot = robot
        self.config = config if config is not None else ActuationConfig()
        self.effort = robot.effort_limits * self.config.effort_scale
        self._eye6 = np.eye(6)
        self._tau_b_full = np.zeros(robot.n)
        self.capture_reference()

    def capture_reference(self) -> None:
        """Store B_i p_i^d, the end-effector's pose in the base frame, from the current state."""
        st = self.robot.state
        p_b, R_b = st.ee_in_base()
        self.ref_position = p_b.copy()
        self.ref_yaw = _approach_yaw(R_b)

    def base_drift(self, state: RobotState | None = None) -> np.ndarray:
        """B_i p_i - B_i p_i^d (position, m, in the base frame) and the yaw drift (rad)."""
        st = state if state is not None else self.robot.state
        p_b, R_b = st.ee_in_base()
        dyaw = _wrap(_approach_yaw(R_b) - self.ref_yaw)
        return np.concatenate((p_b - self.ref_position, [dyaw]))

    def base_torque(self, st: RobotState) -> np.ndarray:
        """tau_b = J_b^T (K_b e + D_b edot), with e and edot in the world frame."""
        cfg = self.config
        nb = self.robot.n_base
        q = st.q
        yaw = q[2]
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = st.ee_pos[0] - q[0], st.ee_pos[1] - q[1]
        rx, ry = self.ref_position[0], self.ref_position[1]
        # drift of the end-effector in the base frame, rotated to the world frame
        ex = dx - (c * rx - s * ry)
        ey = dy - (s * rx + c * ry)
        e_yaw = _wrap(_approach_yaw(st.ee_rot) - yaw - self.ref_yaw)
        # its rate: the end-effector twist produced by the arm joints alone
        v_rel = st.jacobian[:, nb:] @ st.qd[nb:]
        fx = cfg.base_stiffness * ex + cfg.base_damping * v_rel[0]
        fy = cfg.base_stiffness * ey + cfg.base_damping * v_rel[1]
        m_z = cfg.base_yaw_stiffness * e_yaw + cfg.base_yaw_damping * v_rel[5]
        # J_b^T [f; m]: base x, y forces and the yaw torque of f about the base plus m_z
        return np.array((fx, fy, dx * fy - dy * fx + m_z))

    def torques(self, wrench, state: RobotState | None = None) -> np.ndarray:
        """tau_i for end-effector wrench u_i = [force (3); moment (3)] in the world frame."""
        st = state if state is not None else self.robot.state
        u = np.asarray(wrench, dtype=float)
        if u.shape != (6,):
            raise ValueError(f"wrench for {self.robot.name!r} must have shape (6,), got {u.shape}")
        if not np.isfinite(u).all():
            raise ValueError(f"wrench for {self.robot.name!r} is not finite: {u}")
        J = st.jacobian
        tb = self._tau_b_full
        tb[: self.robot.n_base] = self.base_torque(st)
        # (I - J^+ J) tb = tb - J^T (J J^T)^-1 J tb; J J^T is symmetric positive definite
        JJt = J @ J.T
        JJt.flat[::7] += self.config.pinv_damping
        y, info = _dposv(JJt, J @ tb)
        if info != 0:
            raise FloatingPointError(f"{self.robot.name!r}: Jacobian is singular (J J^T not positive definite)")
        tau = J.T @ (u - y) + tb + st.gravity
        if self.config.clip_torques:
            np.clip(tau, -self.effort, self.effort, out=tau)
        return tau

    def apply(self, wrench, state: RobotState | None = None) -> np.ndarray:
        tau = self.torques(wrench, state)
        self.robot.apply_torques(tau)
        return tau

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

* + beta D qd (ours): the arm joints' viscous friction, modelled in the URDF (D = 1 N m s/rad on
  joints 1-4, the ROS youBot model's), is compensated by the fraction beta =
  ``arm_damping_compensation``, as a joint controller compensates its gearbox's friction. With D
  uncompensated the three arms resist a vertical move of the object with ~350 N s/m: the 1.2 N
  a leader can push up through its wrist (see :mod:`coopenv.sim.workspace`) then lifts it
  3 mm/s. beta < 1 keeps a (1 - beta) D share of the damping, so every robot stays passive; the
  default 0.5 lets a leader lift or lower the object 10 cm in 20 s, and keeps the damping that
  holds the object's height while the bases are dragged (at beta = 0.9 a 25 N shove on a
  followers-only team lifts the object 5 cm).

The torques are clipped to the URDF effort limits (scaled by ``effort_scale``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .sim.robot import Robot, RobotState
from .validation import check_non_negative, check_number, check_positive

__all__ = ["ActuationConfig", "Actuator", "actuation_torques", "base_term", "compensated_drag", "team_torques",
           "REFERENCE_SIZE"]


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
        arm_damping_compensation: beta, the fraction of each arm joint's URDF damping added back
            as beta D qd (default 0.5; 0 leaves the joints as viscous as the URDF).
    """

    base_stiffness: float = 400.0
    base_damping: float = 150.0
    base_yaw_stiffness: float = 60.0
    base_yaw_damping: float = 15.0
    clip_torques: bool = True
    effort_scale: float = 1.0
    pinv_damping: float = 1e-8
    arm_damping_compensation: float = 0.5

    def __post_init__(self) -> None:
        check_number("arm_damping_compensation", self.arm_damping_compensation, low=0.0, high=1.0, high_open=True)
        for name in ("base_stiffness", "base_damping", "base_yaw_stiffness", "base_yaw_damping", "pinv_damping"):
            check_non_negative(name, getattr(self, name))
        check_positive("effort_scale", self.effort_scale)

    def gain_vector(self) -> np.ndarray:
        """[K_b, D_b, K_b,yaw, D_b,yaw, pinv_damping], the ``gains`` of :func:`actuation_torques`."""
        return np.array([self.base_stiffness, self.base_damping, self.base_yaw_stiffness, self.base_yaw_damping,
                         self.pinv_damping], dtype=float)


#: Columns of an actuator's reference row: B_i p_i^d (3, base frame) and the approach yaw (rad).
REFERENCE_SIZE = 4


@kernel
def _wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def base_term(q, qd, ee_pos, ee_rot, jac, reference, gains, n_base):
    """tau_b = J_b^T (K_b e + D_b edot): the base's x and y forces and yaw torque.

    e is the drift of B_i p_i from ``reference`` rotated to the world frame (planar position) and
    the yaw drift of the approach axis; edot is the end-effector twist the arm joints alone produce.
    """
    yaw = q[2]
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = ee_pos[0] - q[0], ee_pos[1] - q[1]
    rx, ry = reference[0], reference[1]
    ex = dx - (c * rx - s * ry)
    ey = dy - (s * rx + c * ry)
    e_yaw = _wrap(math.atan2(ee_rot[1, 2], ee_rot[0, 2]) - yaw - reference[3])
    v0 = v1 = v5 = 0.0
    for j in range(n_base, q.shape[0]):
        v0 += jac[0, j] * qd[j]
        v1 += jac[1, j] * qd[j]
        v5 += jac[5, j] * qd[j]
    fx = gains[0] * ex + gains[1] * v0
    fy = gains[0] * ey + gains[1] * v1
    m_z = gains[2] * e_yaw + gains[3] * v5
    # J_b^T [f; m]: base x, y forces and the yaw torque of f about the base plus m_z
    return fx, fy, dx * fy - dy * fx + m_z


@kernel
def _cholesky_solve(L, x):
    """x <- (L L^T)^-1 x for the lower-triangular factor L (6 x 6)."""
    for r in range(6):
        acc = x[r]
        for m in range(r):
            acc -= L[r, m] * x[m]
        x[r] = acc / L[r, r]
    for r in range(5, -1, -1):
        acc = x[r]
        for m in range(r + 1, 6):
            acc -= L[m, r] * x[m]
        x[r] = acc / L[r, r]


@kernel
def actuation_torques(u, q, qd, ee_pos, ee_rot, jac, grav, reference, gains, effort, drag, clip, n_base, tau,
                      scratch):
    """tau = J^T u + (I - J^+ J) [tau_b; 0] + g(q) + drag qd for one robot, clipped to +-effort if
    ``clip``. ``drag`` (n) is the compensated viscous coefficient of each joint (beta D; 0 on the base).

    ``reference`` is [B_i p_i^d (3), approach yaw]; ``gains`` is [K_b, D_b, K_b,yaw, D_b,yaw,
    pinv_damping]. tau_b = J_b^T (K_b e + D_b edot) (see the module docstring). The projection uses
    (I - J^+ J) tb = tb - J^T (J J^T + lambda I)^-1 J tb, solved by a 6 x 6 Cholesky factorisation
    and one step of iterative refinement.
    ``scratch`` is an (8, 6) work array. Returns False when J J^T + lambda I is numerically singular
    (a Cholesky pivot below 1e-12 of its largest diagonal entry; never with the default lambda).
    """
    n = q.shape[0]
    fx, fy, t_yaw = base_term(q, qd, ee_pos, ee_rot, jac, reference, gains, n_base)
    # tb = [J_b^T [f; m], 0]: base x, y forces and the yaw torque of f about the base plus m_z
    for j in range(n):
        tau[j] = 0.0
    tau[0], tau[1], tau[2] = fx, fy, t_yaw
    # A = J J^T + lambda I (lower triangle), b = J tb
    A = scratch[:6]
    b = scratch[6]
    for r in range(6):
        b[r] = jac[r, 0] * tau[0] + jac[r, 1] * tau[1] + jac[r, 2] * tau[2]
        for k in range(r + 1):
            acc = 0.0
            for j in range(n):
                acc += jac[r, j] * jac[k, j]
            A[r, k] = acc
        A[r, r] += gains[4]
    # Cholesky A = L L^T in place, then y = A^-1 b by two triangular solves; a pivot below 1e-12 of
    # the largest diagonal entry means J J^T is numerically singular
    tiny = 0.0
    for r in range(6):
        tiny = max(tiny, A[r, r])
    tiny *= 1e-12
    for r in range(6):
        for k in range(r + 1):
            acc = A[r, k]
            for m in range(k):
                acc -= A[r, m] * A[k, m]
            if r == k:
                if not acc > tiny:
                    return False
                A[r, r] = math.sqrt(acc)
            else:
                A[r, k] = acc / A[k, k]
    _cholesky_solve(A, b)
    # one step of iterative refinement: y += A^-1 (J tb - A y), with A applied as J (J^T y) + lambda y;
    # the solve's error then shrinks from ~cond(A) eps to ~eps
    res = scratch[7]
    for r in range(6):
        res[r] = jac[r, 0] * tau[0] + jac[r, 1] * tau[1] + jac[r, 2] * tau[2] - gains[4] * b[r]
    for j in range(n):
        jt = 0.0
        for r in range(6):
            jt += jac[r, j] * b[r]
        for r in range(6):
            res[r] -= jac[r, j] * jt
    _cholesky_solve(A, res)
    for r in range(6):
        b[r] += res[r]
    # tau = J^T (u - y) + tb + g + drag qd
    for j in range(n):
        acc = tau[j] + grav[j] + drag[j] * qd[j]
        for r in range(6):
            acc += jac[r, j] * (u[r] - b[r])
        if clip:
            lim = effort[j]
            acc = lim if acc > lim else (-lim if acc < -lim else acc)
        tau[j] = acc
    return True


@kernel
def team_torques(W, Q, QD, ee_pos, ee_rot, jac, grav, references, gains, effort, drag, clip, n_base, TAU):
    """:func:`actuation_torques` for every robot (rows of W, Q, ... and TAU). Returns the index
    of the first robot whose Jacobian is singular, or -1."""
    scratch = np.empty((8, 6))
    for i in range(Q.shape[0]):
        if not actuation_torques(W[i], Q[i], QD[i], ee_pos[i], ee_rot[i], jac[i], grav[i], references[i], gains,
                                 effort[i], drag[i], clip, n_base, TAU[i], scratch):
            return i
    return -1


def compensated_drag(robot: Robot, config: ActuationConfig) -> np.ndarray:
    """beta D per joint: the arm joints' URDF damping times ``arm_damping_compensation`` (0 on the base)."""
    drag = robot.joint_damping * config.arm_damping_compensation
    drag[: robot.n_base] = 0.0
    return drag


def _approach_yaw(R: np.ndarray) -> float:
    """Heading of the end-effector's approach axis (its z column) on the floor."""
    return math.atan2(R[1, 2], R[0, 2])


class Actuator:
    """Turns one robot's end-effector wrench into joint torques (Section V.C).

    A single-robot front end to :func:`actuation_torques`; the team loop
    (:mod:`coopenv.team`) calls :func:`team_torques` for all robots at once instead.
    """

    def __init__(self, robot: Robot, config: ActuationConfig | None = None):
        self.robot = robot
        self.config = config if config is not None else ActuationConfig()
        self.effort = robot.effort_limits * self.config.effort_scale
        self.drag = compensated_drag(robot, self.config)
        self.gains = self.config.gain_vector()
        self.reference = np.zeros(REFERENCE_SIZE)
        self._scratch = np.empty((8, 6))
        self.capture_reference()

    def capture_reference(self) -> None:
        """Store B_i p_i^d, the end-effector's pose in the base frame, from the current state."""
        p_b, R_b = self.robot.state.ee_in_base()
        self.reference[:3] = p_b
        self.reference[3] = _approach_yaw(R_b)

    @property
    def ref_position(self) -> np.ndarray:
        return self.reference[:3]

    @property
    def ref_yaw(self) -> float:
        return float(self.reference[3])

    def base_drift(self, state: RobotState | None = None) -> np.ndarray:
        """B_i p_i - B_i p_i^d (position, m, in the base frame) and the yaw drift (rad)."""
        st = state if state is not None else self.robot.state
        p_b, R_b = st.ee_in_base()
        dyaw = _wrap(_approach_yaw(R_b) - self.ref_yaw)
        return np.concatenate((p_b - self.ref_position, [dyaw]))

    def torques(self, wrench, state: RobotState | None = None) -> np.ndarray:
        """tau_i for end-effector wrench u_i = [force (3); moment (3)] in the world frame."""
        st = state if state is not None else self.robot.state
        u = np.asarray(wrench, dtype=float)
        if u.shape != (6,):
            raise ValueError(f"wrench for {self.robot.name!r} must have shape (6,), got {u.shape}")
        if not np.isfinite(u).all():
            raise ValueError(f"wrench for {self.robot.name!r} is not finite: {u}")
        tau = np.empty(self.robot.n)
        ok = actuation_torques(u, st.q, st.qd, st.ee_pos, st.ee_rot, st.jacobian, st.gravity, self.reference,
                               self.gains, self.effort, self.drag, self.config.clip_torques, self.robot.n_base, tau,
                               self._scratch)
        if not ok:
            raise FloatingPointError(f"{self.robot.name!r}: Jacobian is singular (J J^T not positive definite)")
        return tau

    def base_torque(self, state: RobotState | None = None) -> np.ndarray:
        """tau_b = J_b^T (K_b e + D_b edot) alone, before the null-space projection (for inspection)."""
        st = state if state is not None else self.robot.state
        return np.array(base_term(st.q, st.qd, st.ee_pos, st.ee_rot, st.jacobian, self.reference, self.gains,
                                  self.robot.n_base))

    def apply(self, wrench, state: RobotState | None = None) -> np.ndarray:
        tau = self.torques(wrench, state)
        self.robot.apply_torques(tau)
        return tau

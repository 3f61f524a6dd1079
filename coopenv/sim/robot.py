"""A youBot-like mobile manipulator: joint bookkeeping, state, kinematics and gravity torques."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from .kinematics import ChainModel, chain_kinematics
from .world import COLLISION_GROUP_ROBOT, World

__all__ = ["Robot", "RobotState", "BASE_JOINT_NAMES"]

#: The virtual planar base joints of urdf/youbot.urdf: prismatic x, prismatic y, revolute yaw.
BASE_JOINT_NAMES = ("base_x", "base_y", "base_yaw")


@dataclass
class RobotState:
    """One robot's measured state, refreshed in place by :meth:`Robot.update` (or, for a whole
    team at once, by :meth:`coopenv.sim.Scene.update`): the arrays keep their identity, so a
    reference to ``state.q`` stays current.

    q, qd: joint positions and velocities (n = n_b + n_m; base joints first).
    ee_pos, ee_rot: end-effector position and rotation matrix (world frame).
    ee_twist: [pdot, omega] of the end-effector (world frame), J qd.
    jacobian: the 6 x n geometric Jacobian of the end-effector (linear rows first).
    gravity: the joint torques g_i(q_i) that hold the robot's own weight.
    """

    q: np.ndarray
    qd: np.ndarray
    ee_pos: np.ndarray
    ee_rot: np.ndarray
    ee_twist: np.ndarray
    jacobian: np.ndarray
    gravity: np.ndarray

    @classmethod
    def zeros(cls, n: int) -> RobotState:
        return cls(np.zeros(n), np.zeros(n), np.zeros(3), np.eye(3), np.zeros(6), np.zeros((6, n)), np.zeros(n))

    def ee_in_base(self) -> tuple[np.ndarray, np.ndarray]:
        """B_i p_i: the end-effector's position and rotation in the base frame."""
        x, y, yaw = self.q[0], self.q[1], self.q[2]
        c, s = np.cos(yaw), np.sin(yaw)
        RbT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        return RbT @ (self.ee_pos - np.array([x, y, 0.0])), RbT @ self.ee_rot


class Robot:
    """A mobile manipulator loaded from a URDF with three virtual base joints.

    The robot is loaded with a fixed root at the world origin, so the virtual joint values are the
    base's world pose. pybullet's default velocity motors are switched off: the robot is driven by
    torques alone. n = n_b + n_m movable joints, the base's first.
    """

    def __init__(
        self,
        world: World,
        urdf_path: str | Path,
        name: str = "robot",
        ee_link_name: str = "ee_link",
        base_joint_names: tuple[str, ...] = BASE_JOINT_NAMES,
    ):
        path = Path(urdf_path)
        if not path.is_file():
            raise ValueError(f"urdf_path: no robot URDF at {str(path)!r}")
        self.world = world
        self.name = name
        cid = world.client_id
        self._cid = cid
        self.body_id = pb.loadURDF(
            str(path),
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        movable, names, lower, upper, effort, vel, damping = [], [], [], [], [], [], []
        link_by_name = {}
        n_joints = pb.getNumJoints(self.body_id, physicsClientId=cid)
        for j in range(n_joints):
            info = pb.getJointInfo(self.body_id, j, physicsClientId=cid)
            link_by_name[info[12].decode()] = j
            if info[2] in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                movable.append(j)
                names.append(info[1].decode())
                lo, hi = info[8], info[9]
                if hi < lo:  # continuous joint
                    lo, hi = -np.inf, np.inf
                lower.append(lo)
                upper.append(hi)
                effort.append(info[10])
                vel.append(info[11])
                damping.append(info[6])
        if ee_link_name not in link_by_name:
            raise ValueError(f"ee_link_name: link {ee_link_name!r} not in {str(path)!r}")
        missing = [b for b in base_joint_names if b not in names]
        if missing:
            raise ValueError(f"base_joint_names: joints {missing} not in {str(path)!r}")
        if list(names[: len(base_joint_names)]) != list(base_joint_names):
            raise ValueError("base_joint_names: the base joints must come first in the URDF's joint order")
        self.joint_indices = movable
        self.joint_names = names
        self.n = len(movable)
        self.n_base = len(base_joint_names)
        self.n_arm = self.n - self.n_base
        self.lower_limits = np.array(lower)
        self.upper_limits = np.array(upper)
        self.effort_limits = np.array(effort)
        self.velocity_limits = np.array(vel)
        #: the URDF's viscous damping of each joint (N m s/rad or N s/m), which pybullet applies
        self.joint_damping = np.array(damping)
        self.ee_link = link_by_name[ee_link_name]
        self.link_indices = [-1] + list(range(n_joints))
        for link in self.link_indices:
            # No artificial air drag: dissipation comes from the URDF joint damping alone.
            pb.changeDynamics(self.body_id, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        pb.setJointMotorControlArray(
            self.body_id, movable, pb.VELOCITY_CONTROL, forces=[0.0] * self.n, physicsClientId=cid
        )
        #: The chain's analytic model (joint origins, axes, masses from the URDF), in q's order.
        self.model = ChainModel.from_urdf(path, ee_link_name, tuple(names))
        self._gravity = world.config.gravity
        self._work = np.zeros((len(self.model.kinds), 9))
        self.state = RobotState.zeros(self.n)

    # ----------------------------------------------------------------------------------- setup
    def set_collision_group(self, group: int = COLLISION_GROUP_ROBOT, mask: int = COLLISION_GROUP_ROBOT) -> None:
        for link in self.link_indices:
            pb.setCollisionFilterGroupMask(self.body_id, link, group, mask, physicsClientId=self._cid)

    def reset_joints(self, q, qd=None) -> None:
        """Teleport the joints to q (and velocities qd, default zero), then refresh the state."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ValueError(f"q must have shape ({self.n},), got {q.shape}")
        qd = np.zeros(self.n) if qd is None else np.asarray(qd, dtype=float)
        for j, qi, qdi in zip(self.joint_indices, q, qd):
            pb.resetJointState(self.body_id, j, float(qi), float(qdi), physicsClientId=self._cid)
        self.update()

    # ----------------------------------------------------------------------------------- state
    def update(self) -> RobotState:
        """Read q and qd (one pybullet call), then the end-effector pose, twist, Jacobian and
        gravity torques from the analytic model (:mod:`coopenv.sim.kinematics`), in place."""
        st = self.state
        js = pb.getJointStates(self.body_id, self.joint_indices, physicsClientId=self._cid)
        st.q[:] = [s[0] for s in js]
        st.qd[:] = [s[1] for s in js]
        m = self.model
        chain_kinematics(m.origins, m.kinds, m.q_index, m.table, self._gravity, st.q, st.qd,
                         st.ee_pos, st.ee_rot, st.jacobian, st.gravity, st.ee_twist, self._work)
        return st

    def bind_state(self, state: RobotState) -> None:
        """Keep this robot's state in the given arrays (views into a team's arrays, say): the
        current values are copied over and :attr:`state` refers to the new arrays from now on."""
        old = self.state
        for name in ("q", "qd", "ee_pos", "ee_rot", "ee_twist", "jacobian", "gravity"):
            arr = getattr(state, name)
            if arr.shape != getattr(old, name).shape:
                raise ValueError(f"bind_state: {name} must have shape {getattr(old, name).shape}, got {arr.shape}")
            arr[...] = getattr(old, name)
        self.state = state

    def ee_velocity(self) -> np.ndarray:
        """End-effector twist [pdot, omega] straight from pybullet (for checking J qd)."""
        ls = pb.getLinkState(
            self.body_id, self.ee_link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=self._cid
        )
        return np.concatenate((ls[6], ls[7]))

    # ------------------------------------------------------------------------------- actuation
    def apply_torques(self, tau) -> None:
        """Command joint torques for the next physics step."""
        pb.setJointMotorControlArray(
            self.body_id, self.joint_indices, pb.TORQUE_CONTROL, forces=np.asarray(tau, dtype=float).tolist(),
            physicsClientId=self._cid,
        )

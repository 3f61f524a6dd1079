"""Rigid grasps (eq. (5)): a fixed constraint between an end-effector link and the object."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from ..validation import check_positive
from .payload import Payload
from .robot import Robot

__all__ = ["Grasp"]


class Grasp:
    """Holds the end-effector frame of ``robot`` at a constant pose in the object's frame.

    offset_position (p_i/o in the object frame) and offset_quaternion (the end-effector's
    orientation in the object frame) are constant: p_i = p_o + R_o p_i/o, R_i = R_o R_i/o.
    """

    def __init__(self, robot: Robot, payload: Payload, offset_position, offset_quaternion, max_force: float = 1.0e4):
        check_positive("max_force", max_force)
        self.robot = robot
        self.payload = payload
        self.offset_position = np.asarray(offset_position, dtype=float).copy()
        self.offset_quaternion = np.asarray(offset_quaternion, dtype=float).copy()
        cid = robot.world.client_id
        self._cid = cid
        self.constraint_id = pb.createConstraint(
            parentBodyUniqueId=robot.body_id,
            parentLinkIndex=robot.ee_link,
            childBodyUniqueId=payload.body_id,
            childLinkIndex=-1,
            jointType=pb.JOINT_FIXED,
            jointAxis=[0.0, 0.0, 0.0],
            parentFramePosition=[0.0, 0.0, 0.0],
            childFramePosition=list(self.offset_position),
            parentFrameOrientation=[0.0, 0.0, 0.0, 1.0],
            childFrameOrientation=list(self.offset_quaternion),
            physicsClientId=cid,
        )
        pb.changeConstraint(self.constraint_id, maxForce=float(max_force), physicsClientId=cid)
        self.attached = True
        self._set_rotation()

    def _set_rotation(self) -> None:
        R_io = np.array(pb.getMatrixFromQuaternion(list(self.offset_quaternion), physicsClientId=self._cid))
        self.offset_rotation = R_io.reshape(3, 3)

    def move(self, offset_position, offset_quaternion, max_force: float | None = None) -> None:
        """Hold the end-effector at a new pose in the object's frame from the next step on: the
        same constraint, its child frame moved (a scene rearranged for a new episode)."""
        if not self.attached:
            raise RuntimeError("move: this grasp was removed")
        self.offset_position = np.asarray(offset_position, dtype=float).copy()
        self.offset_quaternion = np.asarray(offset_quaternion, dtype=float).copy()
        kwargs = {} if max_force is None else {"maxForce": float(check_positive("max_force", max_force))}
        pb.changeConstraint(self.constraint_id, jointChildPivot=list(self.offset_position),
                            jointChildFrameOrientation=list(self.offset_quaternion), physicsClientId=self._cid,
                            **kwargs)
        self._set_rotation()

    def offset_world(self, R_o: np.ndarray) -> np.ndarray:
        """p_i/o expressed in the world frame, R_o p_i/o (what eq. (6) takes)."""
        return R_o @ self.offset_position

    def position_error(self) -> float:
        """Distance (m) between the end-effector and its grasp point, from the current states."""
        rs, ps = self.robot.state, self.payload.state
        d = rs.ee_pos - ps.p - ps.R @ self.offset_position
        return math.sqrt(float(d @ d))

    def error(self) -> tuple[float, float]:
        """(position error in m, rotation error in rad) between the end-effector and its grasp frame.

        Reads the current robot and payload states (call their ``update`` first)."""
        rs, ps = self.robot.state, self.payload.state
        pos_err = self.position_error()
        R_err = rs.ee_rot.T @ (ps.R @ self.offset_rotation)
        cos_angle = np.clip((np.trace(R_err) - 1.0) / 2.0, -1.0, 1.0)
        return pos_err, float(np.arccos(cos_angle))

    def force_on_object(self) -> np.ndarray:
        """The force (N, world frame) this grasp's constraint put on the object in the last physics
        step: the negative of what pybullet reports for the constraint (its first three components,
        the force on the parent link, the end-effector). Summed over a team's grasps it carries the
        object's weight while the object is at rest (tests/sim/test_grasp.py)."""
        if not self.attached:
            raise RuntimeError("force_on_object: this grasp was removed")
        state = pb.getConstraintState(self.constraint_id, physicsClientId=self._cid)
        return -np.asarray(state[:3], dtype=float)

    def remove(self) -> None:
        """Open the grasp: the constraint is deleted (a torn grasp, in tests)."""
        if self.attached:
            pb.removeConstraint(self.constraint_id, physicsClientId=self._cid)
            self.attached = False

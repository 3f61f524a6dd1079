"""The carried object (the slab): pose x_o = [p_o, eta_o] and twist v_o = [pdot_o, omega_o]."""

from __future__ import annotations

from enum import IntEnum
from pathlib import Path

import numpy as np
import pybullet as pb

from ..spatial import quat_to_matrix_rpy
from .world import COLLISION_GROUP_FLOOR, COLLISION_GROUP_OBJECT, World

__all__ = ["Payload", "PayloadState", "PACKED_SIZE"]


class Packed(IntEnum):
    """Where each part of :attr:`PayloadState.packed` starts: position (3), quaternion (x, y, z, w),
    twist (6: linear, then angular), eta (3), R (9, row-major). The compiled team kernels index by
    these names."""

    P = 0
    QUAT = 3
    V = 7
    ETA = 13
    R = 16


#: Layout of :attr:`PayloadState.packed` as slices (from :class:`Packed`).
PACKED_P, PACKED_QUAT, PACKED_V, PACKED_ETA, PACKED_R = (
    slice(Packed.P, Packed.QUAT),
    slice(Packed.QUAT, Packed.V),
    slice(Packed.V, Packed.ETA),
    slice(Packed.ETA, Packed.R),
    slice(Packed.R, Packed.R + 9),
)
PACKED_SIZE = Packed.R + 9


class PayloadState:
    """The object's measured state (world frame): p, quaternion, rotation R, roll-pitch-yaw eta
    and twist v, all views of one array :attr:`packed` (layout ``PACKED_*``), refreshed in place
    by :meth:`Payload.update` and by the team loop: a reference to ``state.p`` stays current."""

    def __init__(self):
        self.packed = np.zeros(PACKED_SIZE)
        self.p = self.packed[PACKED_P]
        self.quat = self.packed[PACKED_QUAT]
        self.v = self.packed[PACKED_V]
        self.eta = self.packed[PACKED_ETA]
        self.R = self.packed[PACKED_R].reshape(3, 3)
        self.quat[3] = 1.0
        self.R[:] = np.eye(3)

    @property
    def x(self) -> np.ndarray:
        """x_o = [p_o, eta_o]."""
        return np.concatenate((self.p, self.eta))


class Payload:
    """A rigid object loaded from a URDF whose inertial frame is its centre of mass."""

    def __init__(self, world: World, urdf_path: str | Path, mass: float, position, quaternion):
        path = Path(urdf_path)
        if not path.is_file():
            raise ValueError(f"urdf_path: no object URDF at {str(path)!r}")
        self.world = world
        self._cid = world.client_id
        self.body_id = pb.loadURDF(
            str(path),
            basePosition=[float(v) for v in position],
            baseOrientation=[float(v) for v in quaternion],
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=self._cid,
        )
        info = pb.getDynamicsInfo(self.body_id, -1, physicsClientId=self._cid)
        self._urdf_mass = float(info[0])
        self._urdf_inertia = np.array(info[2])
        pb.changeDynamics(self.body_id, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=self._cid)
        pb.setCollisionFilterGroupMask(
            self.body_id, -1, COLLISION_GROUP_OBJECT, COLLISION_GROUP_FLOOR, physicsClientId=self._cid
        )
        self.mass = self._urdf_mass
        self.set_mass(mass)
        self.state = PayloadState()
        # set the pose the way Scene.rearrange does (loadURDF rounds the quaternion differently
        # in its last bit), so that a rearranged scene starts exactly where a new one does
        self.place(position, quaternion)

    def set_mass(self, mass: float) -> None:
        """Change the object's mass at run time; its inertia is scaled with it."""
        if not isinstance(mass, (int, float)) or not np.isfinite(mass) or mass <= 0.0:
            raise ValueError(f"object mass must be a positive finite number of kg, got {mass!r}")
        scale = float(mass) / self._urdf_mass
        pb.changeDynamics(
            self.body_id,
            -1,
            mass=float(mass),
            localInertiaDiagonal=list(self._urdf_inertia * scale),
            physicsClientId=self._cid,
        )
        self.mass = float(mass)

    def place(self, position, quaternion) -> None:
        """Teleport the object to the pose (position, quaternion x, y, z, w), at rest."""
        cid = self._cid
        pb.resetBasePositionAndOrientation(self.body_id, [float(v) for v in position],
                                          [float(v) for v in quaternion], physicsClientId=cid)
        pb.resetBaseVelocity(self.body_id, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)
        self.update()

    def update(self) -> PayloadState:
        """Read pose and twist (two pybullet calls); R and eta follow from the quaternion."""
        cid = self._cid
        pos, quat = pb.getBasePositionAndOrientation(self.body_id, physicsClientId=cid)
        lin, ang = pb.getBaseVelocity(self.body_id, physicsClientId=cid)
        st = self.state
        st.p[:] = pos
        st.quat[:] = quat
        st.v[:3] = lin
        st.v[3:] = ang
        quat_to_matrix_rpy(st.quat, st.R, st.eta)
        return st

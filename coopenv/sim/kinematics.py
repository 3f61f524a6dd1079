"""Analytic kinematics of a serial robot read from its URDF.

One compiled pass over the chain gives what the controllers need of robot i: the end-effector's
position p_i and rotation R_i, the 6 x n geometric Jacobian J_i (linear rows first, world frame),
the gravity torques g_i(q_i) of eq. (1) and the twist v_i = J_i qdot_i. This replaces three
pybullet calls per robot and step (getLinkState, calculateJacobian, calculateInverseDynamics); the
tests check every output against those calls over random configurations.

Every parameter comes from the URDF (joint origins, axes, types, link masses and centres of mass);
nothing is copied by hand. The chain is the path from the URDF's root link to the tip link: every
movable joint and every link with mass must lie on it (the youBot's wheels and fingers are visuals
of their parents, so they do). The root is fixed at the world origin (pybullet's ``useFixedBase``).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..jit import kernel

__all__ = ["ChainModel", "JOINT_FIXED", "JOINT_REVOLUTE", "JOINT_PRISMATIC", "chain_kinematics"]

JOINT_FIXED, JOINT_REVOLUTE, JOINT_PRISMATIC = 0, 1, 2
_KINDS = {"fixed": JOINT_FIXED, "revolute": JOINT_REVOLUTE, "continuous": JOINT_REVOLUTE, "prismatic": JOINT_PRISMATIC}

#: Columns of :attr:`ChainModel.table`: joint axis (3, joint frame), child link centre of mass (3,
#: child frame), child link mass.
AXIS, COM, MASS = slice(0, 3), slice(3, 6), 6


def _floats(text: str | None, n: int, what: str) -> np.ndarray:
    if text is None:
        return np.zeros(n)
    values = [float(v) for v in text.split()]
    if len(values) != n:
        raise ValueError(f"urdf: {what} must have {n} numbers, got {text!r}")
    return np.array(values)


def _origin_matrix(element) -> np.ndarray:
    """4 x 4 transform of a URDF <origin xyz rpy> (rpy: fixed-axis roll, pitch, yaw)."""
    T = np.eye(4)
    if element is None:
        return T
    xyz = _floats(element.get("xyz"), 3, "origin xyz")
    r, p, y = _floats(element.get("rpy"), 3, "origin rpy")
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


@dataclass(frozen=True, eq=False)
class ChainModel:
    """The joints from the root link to the tip link, in order, as arrays for the kernel.

    Attributes:
        joint_names: the chain's movable joints, in the order of q.
        origins: (K, 4, 4) parent-link-to-joint-frame transform of each of the K joints on the path
            (fixed ones included).
        kinds: (K,) JOINT_FIXED, JOINT_REVOLUTE or JOINT_PRISMATIC.
        q_index: (K,) the joint's position in q (-1 for fixed joints).
        table: (K, 7) the joint axis, the child link's centre of mass and its mass (see AXIS, COM, MASS).
    """

    joint_names: tuple[str, ...]
    origins: np.ndarray
    kinds: np.ndarray
    q_index: np.ndarray
    table: np.ndarray

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @classmethod
    def from_urdf(cls, path: str | Path, tip_link: str, joint_order: tuple[str, ...] | None = None) -> ChainModel:
        """Read the chain root -> ``tip_link``. ``joint_order`` (default: the chain's order) is the
        order of q, for example pybullet's movable-joint order."""
        return _load_chain(str(Path(path).resolve()), tip_link, tuple(joint_order) if joint_order else None)


@functools.lru_cache(maxsize=16)
def _load_chain(path: str, tip_link: str, joint_order: tuple[str, ...] | None) -> ChainModel:
    root_el = ET.parse(path).getroot()
    links = {el.get("name"): el for el in root_el.findall("link")}
    joints = root_el.findall("joint")
    parent_joint = {}
    for j in joints:
        child = j.find("child").get("link")
        parent_joint[child] = j
    if tip_link not in links:
        raise ValueError(f"urdf: link {tip_link!r} not in {path!r}")
    path_joints = []
    link = tip_link
    while link in parent_joint:
        j = parent_joint[link]
        path_joints.append(j)
        link = j.find("parent").get("link")
    path_joints.reverse()
    on_path = {link} | {j.find("child").get("link") for j in path_joints}

    def mass_of(name: str) -> tuple[float, np.ndarray]:
        inertial = links[name].find("inertial")
        if inertial is None:
            return 0.0, np.zeros(3)
        m = inertial.find("mass")
        com = _origin_matrix(inertial.find("origin"))[:3, 3]
        return (float(m.get("value")) if m is not None else 0.0), com

    for name in links:
        if name not in on_path and mass_of(name)[0] > 0:
            raise ValueError(f"urdf: link {name!r} has mass but is not on the chain to {tip_link!r} in {path!r}")
    for j in joints:
        kind = j.get("type")
        if kind not in _KINDS:
            raise ValueError(f"urdf: joint {j.get('name')!r} has unsupported type {kind!r}")
        if _KINDS[kind] != JOINT_FIXED and j not in path_joints:
            raise ValueError(f"urdf: movable joint {j.get('name')!r} is not on the chain to {tip_link!r}")

    movable = [j.get("name") for j in path_joints if _KINDS[j.get("type")] != JOINT_FIXED]
    order = joint_order if joint_order is not None else tuple(movable)
    if sorted(order) != sorted(movable):
        raise ValueError(f"joint_order {list(order)} does not name the chain's movable joints {movable}")
    K = len(path_joints)
    origins = np.zeros((K, 4, 4))
    kinds = np.zeros(K, dtype=np.int64)
    q_index = np.full(K, -1, dtype=np.int64)
    table = np.zeros((K, 7))
    for k, j in enumerate(path_joints):
        origins[k] = _origin_matrix(j.find("origin"))
        kinds[k] = _KINDS[j.get("type")]
        if kinds[k] != JOINT_FIXED:
            q_index[k] = order.index(j.get("name"))
            axis = _floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0", 3, "axis")
            table[k, AXIS] = axis / np.linalg.norm(axis)
        m, com = mass_of(j.find("child").get("link"))
        table[k, COM] = com
        table[k, MASS] = m
    for arr in (origins, kinds, q_index, table):
        arr.setflags(write=False)
    return ChainModel(tuple(order), origins, kinds, q_index, table)


@kernel
def chain_kinematics(origins, kinds, q_index, table, gravity, q, qd, ee_pos, ee_rot, jac, grav, twist, work):
    """Forward kinematics, geometric Jacobian, gravity torques and twist of one serial chain.

    Fills ee_pos (3), ee_rot (3, 3), jac (6, n), grav (n) and twist (6) in place; ``work`` is a
    (K, 9) scratch array (world axis, joint origin and centre of mass of each joint / child link).
    g_i(q) is the torque that holds the links' weight: for joint j, sum over the links k beyond it
    of m_k g (a_j x (c_k - o_j)) . z (revolute) or m_k g a_j . z (prismatic).
    """
    K = kinds.shape[0]
    # the running frame (rotation R, origin p), in scalars: no allocation per call
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0 = p1 = p2 = 0.0
    for k in range(K):
        T = origins[k]
        # frame of joint k = parent frame * origin
        p0, p1, p2 = (p0 + R00 * T[0, 3] + R01 * T[1, 3] + R02 * T[2, 3],
                      p1 + R10 * T[0, 3] + R11 * T[1, 3] + R12 * T[2, 3],
                      p2 + R20 * T[0, 3] + R21 * T[1, 3] + R22 * T[2, 3])
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = (
            R00 * T[0, 0] + R01 * T[1, 0] + R02 * T[2, 0], R00 * T[0, 1] + R01 * T[1, 1] + R02 * T[2, 1],
            R00 * T[0, 2] + R01 * T[1, 2] + R02 * T[2, 2],
            R10 * T[0, 0] + R11 * T[1, 0] + R12 * T[2, 0], R10 * T[0, 1] + R11 * T[1, 1] + R12 * T[2, 1],
            R10 * T[0, 2] + R11 * T[1, 2] + R12 * T[2, 2],
            R20 * T[0, 0] + R21 * T[1, 0] + R22 * T[2, 0], R20 * T[0, 1] + R21 * T[1, 1] + R22 * T[2, 1],
            R20 * T[0, 2] + R21 * T[1, 2] + R22 * T[2, 2],
        )
        kind = kinds[k]
        if kind != 0:
            ax, ay, az = table[k, 0], table[k, 1], table[k, 2]
            wx = R00 * ax + R01 * ay + R02 * az
            wy = R10 * ax + R11 * ay + R12 * az
            wz = R20 * ax + R21 * ay + R22 * az
            work[k, 0], work[k, 1], work[k, 2] = wx, wy, wz
            work[k, 3], work[k, 4], work[k, 5] = p0, p1, p2
            qk = q[q_index[k]]
            if kind == 1:
                # R <- R * rot(axis, qk) (Rodrigues, in the joint frame)
                c, s = math.cos(qk), math.sin(qk)
                v = 1.0 - c
                M00, M01, M02 = c + ax * ax * v, ax * ay * v - az * s, ax * az * v + ay * s
                M10, M11, M12 = ay * ax * v + az * s, c + ay * ay * v, ay * az * v - ax * s
                M20, M21, M22 = az * ax * v - ay * s, az * ay * v + ax * s, c + az * az * v
                R00, R01, R02, R10, R11, R12, R20, R21, R22 = (
                    R00 * M00 + R01 * M10 + R02 * M20,
                    R00 * M01 + R01 * M11 + R02 * M21,
                    R00 * M02 + R01 * M12 + R02 * M22,
                    R10 * M00 + R11 * M10 + R12 * M20,
                    R10 * M01 + R11 * M11 + R12 * M21,
                    R10 * M02 + R11 * M12 + R12 * M22,
                    R20 * M00 + R21 * M10 + R22 * M20,
                    R20 * M01 + R21 * M11 + R22 * M21,
                    R20 * M02 + R21 * M12 + R22 * M22,
                )
            else:
                p0 += wx * qk
                p1 += wy * qk
                p2 += wz * qk
        cx, cy, cz = table[k, 3], table[k, 4], table[k, 5]
        work[k, 6] = p0 + R00 * cx + R01 * cy + R02 * cz
        work[k, 7] = p1 + R10 * cx + R11 * cy + R12 * cz
        work[k, 8] = p2 + R20 * cx + R21 * cy + R22 * cz
    ee_pos[0], ee_pos[1], ee_pos[2] = p0, p1, p2
    ee_rot[0, 0], ee_rot[0, 1], ee_rot[0, 2] = R00, R01, R02
    ee_rot[1, 0], ee_rot[1, 1], ee_rot[1, 2] = R10, R11, R12
    ee_rot[2, 0], ee_rot[2, 1], ee_rot[2, 2] = R20, R21, R22
    jacobian_gravity_twist(kinds, q_index, table, gravity, p0, p1, p2, qd, jac, grav, twist, work)


@kernel
def jacobian_gravity_twist(kinds, q_index, table, gravity, p0, p1, p2, qd, jac, grav, twist, work):
    """The second half of :func:`chain_kinematics`: from the joints' world axes, origins and link
    centres of mass in ``work`` and the end effector at (p0, p1, p2), the geometric Jacobian's
    columns, the gravity torques (links beyond joint k accumulated from the tip) and the twist."""
    K = kinds.shape[0]
    n = qd.shape[0]
    m_sum = 0.0
    mx = my = 0.0  # sum m_k c_k (x and y: the z-component of a x (C - M o) needs only these)
    for k in range(K - 1, -1, -1):
        m = table[k, 6]
        m_sum += m
        mx += m * work[k, 6]
        my += m * work[k, 7]
        kind = kinds[k]
        if kind == 0:
            continue
        j = q_index[k]
        wx, wy, wz = work[k, 0], work[k, 1], work[k, 2]
        if kind == 1:
            dx, dy, dz = p0 - work[k, 3], p1 - work[k, 4], p2 - work[k, 5]
            jac[0, j] = wy * dz - wz * dy
            jac[1, j] = wz * dx - wx * dz
            jac[2, j] = wx * dy - wy * dx
            jac[3, j], jac[4, j], jac[5, j] = wx, wy, wz
            # (a x (C - M o))_z = a_x (C_y - M o_y) - a_y (C_x - M o_x)
            grav[j] = gravity * (wx * (my - m_sum * work[k, 4]) - wy * (mx - m_sum * work[k, 3]))
        else:
            jac[0, j], jac[1, j], jac[2, j] = wx, wy, wz
            jac[3, j] = jac[4, j] = jac[5, j] = 0.0
            grav[j] = gravity * m_sum * wz
    for r in range(6):
        acc = 0.0
        for j in range(n):
            acc += jac[r, j] * qd[j]
        twist[r] = acc


@kernel
def team_kinematics(origins, kinds, q_index, table, gravity, Q, QD, ee_pos, ee_rot, jac, grav, twist, work):
    """:func:`chain_kinematics` for every robot of a team (robots along the first axis)."""
    for i in range(Q.shape[0]):
        chain_kinematics(
            origins, kinds, q_index, table, gravity, Q[i], QD[i], ee_pos[i], ee_rot[i], jac[i], grav[i], twist[i], work
        )

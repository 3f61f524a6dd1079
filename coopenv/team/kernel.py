"""The team's step as one compiled kernel over arrays with the robots along the first axis.

:func:`team_step` is called once per physics step. Its two stages:

* **sense** (after the physics step): the object's R and eta from its quaternion; the cheap
  check of the object and every joint (finite, joint speeds below ``max_joint_speed``: a solver
  blow-up); every robot's kinematics
  (:func:`coopenv.sim.kinematics.chain_kinematics`); every agent's observation row
  (FOLLOWER_LAYOUT); the followers' adaptive law (12)-(14) on their rows
  (:func:`coopenv.control.follower.follower_law`), written into their wrench rows; the failure
  checks (drop, pitch near the J_or singularity, torn grasps); the object's trace row.
* **actuate** (before the next physics step): a compiled PPC leader (16)-(22)
  (:func:`coopenv.control.leader.ppc_law`) when one is given, then every robot's torques
  (:func:`coopenv.actuation.team_torques`).

Its return value is a status code (the ``STATUS_*`` constants).
"""

from __future__ import annotations

import math

from ..actuation import team_torques
from ..control.follower import follower_law
from ..control.leader import ppc_law
from ..jit import kernel
from ..sim.kinematics import chain_kinematics
from ..spatial import matrix_to_rpy_into, quat_to_matrix_rpy

__all__ = ["team_step", "STATUS_OK", "STATUS_PHYSICS", "STATUS_DROPPED", "STATUS_ORIENTATION", "STATUS_GRASP",
           "STATUS_SINGULAR_JACOBIAN", "TRACE_SIZE", "STATUS_REASONS", "TERMINATION_REASONS"]

STATUS_OK, STATUS_PHYSICS, STATUS_DROPPED, STATUS_ORIENTATION, STATUS_GRASP = 0, 1, 2, 3, 4
#: STATUS_SINGULAR_JACOBIAN + i: robot i's J J^T is not positive definite.
STATUS_SINGULAR_JACOBIAN = 16
#: The termination reason of each failure status (STATUS_SINGULAR_JACOBIAN + i: JACOBIAN_REASON).
STATUS_REASONS = {STATUS_DROPPED: "object_dropped", STATUS_GRASP: "grasp_broken",
                  STATUS_ORIENTATION: "orientation_singular", STATUS_PHYSICS: "physics_failed"}
JACOBIAN_REASON = "jacobian_singular"
#: Why an episode ended early (``info["termination_reason"]`` in the environments): every value
#: :func:`status_reason` can return.
TERMINATION_REASONS = (*STATUS_REASONS.values(), JACOBIAN_REASON)


def status_reason(status: int) -> str | None:
    """The termination reason of a status code (None for STATUS_OK)."""
    if status >= STATUS_SINGULAR_JACOBIAN:
        return JACOBIAN_REASON
    return STATUS_REASONS.get(status)
#: Columns of a trace row: t, p_o (3), eta_o (3), v_o (6), the first 13 entries of every observation.
TRACE_SIZE = 13


@kernel
def _finite(a, bound):
    """Every entry finite and at most ``bound`` in magnitude."""
    for x in a.flat:
        if not abs(x) <= bound:
            return False
    return True


@kernel
def team_step(
    sense, actuate, t, trace, trace_row, leader_segments, leader_cfg, leader_state, leader_last,
    origins, kinds, q_index, table, gravity,
    Q, QD, ee_pos, ee_rot, jac, grav, twist, work,
    obj, offsets, obs, follower_state, follower_gains, follower_residual,
    W, references, actuation_gains, effort, drag, clip, n_base, TAU, limits,
):
    """One team step; see the module docstring. Returns a ``STATUS_*`` code.

    The arguments that change from call to call come first (the stages, the time t, the trace
    and the compiled leader's arrays), the team's own arrays after them.

    Arrays (N robots, n joints, followers first): Q, QD, grav, TAU (N, n); ee_pos (N, 3); ee_rot
    (N, 3, 3); jac (N, 6, n); twist, W (N, 6); obs (N, 28); offsets (N, 3) grasp offsets p_i/o in
    the object frame; references (N, 4) the actuators' B_i p_i^d and approach yaw; effort (N, n).
    obj is the object's PayloadState.packed (p, quat and v filled from pybullet). The followers'
    laws run on rows 0 .. len(follower_state) - 1, each wrench plus its row of follower_residual
    (nf, 6; zeros for the paper's law alone); a compiled PPC leader (leader_segments
    non-empty) on the next row. limits = [z_o(0), drop band (inf: off), max_pitch, grasp_tolerance, max_joint_speed,
    fall_speed, min_height] (see :class:`~coopenv.team.TerminationConfig`).
    trace row ``trace_row`` (if inside ``trace``) gets the first 13 observation entries.
    """
    N = Q.shape[0]
    status = STATUS_OK
    if sense:
        quat_to_matrix_rpy(obj[3:7], obj[16:25].reshape(3, 3), obj[13:16])
        if not (_finite(obj, math.inf) and _finite(Q, math.inf) and _finite(QD, limits[4])):
            return STATUS_PHYSICS
        for i in range(N):
            chain_kinematics(origins, kinds, q_index, table, gravity, Q[i], QD[i], ee_pos[i], ee_rot[i], jac[i],
                             grav[i], twist[i], work)
            o = obs[i]
            o[0] = t
            o[1:4] = obj[0:3]
            o[4:7] = obj[13:16]
            o[7:13] = obj[7:13]
            o[13:16] = ee_pos[i]
            matrix_to_rpy_into(ee_rot[i], o[16:19])
            o[19:25] = twist[i]
            o[25:28] = offsets[i]
        if 0 <= trace_row < trace.shape[0]:
            trace[trace_row, :] = obs[0, 0:13]
        for i in range(follower_state.shape[0]):
            if not follower_law(obs[i], follower_gains[i], follower_state[i], W[i]):
                return STATUS_ORIENTATION
            for j in range(6):
                W[i, j] += follower_residual[i, j]
        # failure checks: the team lost the object (every grasp lost, falling, on the floor, out
        # of the optional band), the Euler singularity, one grasp lost
        R = obj[16:25].reshape(3, 3)
        tol2 = limits[3] * limits[3]
        lost = 0
        for i in range(N):
            c0, c1, c2 = offsets[i, 0], offsets[i, 1], offsets[i, 2]
            d2 = 0.0
            for r in range(3):
                d = ee_pos[i, r] - obj[r] - (R[r, 0] * c0 + R[r, 1] * c1 + R[r, 2] * c2)
                d2 += d * d
            if d2 > tol2:
                lost += 1
        if lost == N or -obj[9] > limits[5] or obj[2] < limits[6] or abs(obj[2] - limits[0]) > limits[1]:
            status = STATUS_DROPPED
        elif abs(obj[14]) > limits[2]:
            status = STATUS_ORIENTATION
        elif lost > 0:
            status = STATUS_GRASP
    if actuate:
        if leader_segments.shape[0] > 0:
            row = follower_state.shape[0]
            ppc_law(obs[row], leader_segments, leader_cfg, leader_state, leader_last, W[row])
        singular = team_torques(W, Q, QD, ee_pos, ee_rot, jac, grav, references, actuation_gains, effort, drag,
                                clip, n_base, TAU)
        if singular >= 0:
            return STATUS_SINGULAR_JACOBIAN + singular
    return status

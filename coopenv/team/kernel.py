"""The team's step as two compiled kernels over named structures, the robots along the first axis.

Once per physics step, :func:`team_sense` (after the physics step) and :func:`team_actuate`
(before the next one):

* **sense**: the object's R and eta from its quaternion; the cheap check of the object and every
  joint (finite, joint speeds below ``max_joint_speed``: a solver blow-up); every robot's
  kinematics (:func:`coopenv.sim.kinematics.chain_kinematics`); every agent's observation row
  (FOLLOWER_LAYOUT), then what the sensors report in place of the true values (:class:`Sensing`:
  a delay, noise; off by default); the followers' adaptive law (12)-(14) on their rows
  (:func:`coopenv.control.follower.follower_law`), written into their wrench rows; the failure
  checks (drop, pitch near the J_or singularity, torn grasps); the object's trace row.
* **actuate**: a compiled PPC leader (16)-(22) (:func:`coopenv.control.leader.ppc_law`) when one
  is given, then every robot's torques (:func:`coopenv.actuation.team_torques`).

The team's arrays travel as seven structures (numba structrefs, cached on disk like the kernels),
each one group with named fields: :class:`Robots` (the robots' state and what the kernels write
for them), :class:`Kinematics` (the chain model), :class:`Actuation`, :class:`Followers`,
:class:`Leader`, :class:`ObjectState` (the object and the termination limits) and
:class:`Sensing` (the sensors' delay and noise). The fields are
views of the arrays the rest of the package owns: a write on either side is seen by the other.

Each kernel returns a status code (the ``STATUS_*`` constants).
"""

from __future__ import annotations

import math
from enum import IntEnum

from numba.core import types
from numba.experimental import structref

from ..actuation import team_torques
from ..control.follower import follower_law
from ..control.leader import ppc_law
from ..control.observation import FOLLOWER_LAYOUT
from ..jit import kernel
from ..sim.kinematics import chain_kinematics
from ..sim.payload import Packed
from ..spatial import matrix_to_rpy_into, quat_to_matrix_rpy

__all__ = ["team_sense", "team_actuate", "Robots", "Kinematics", "Actuation", "Followers", "Leader", "ObjectState",
           "Sensing", "MEASURED_SIZE", "Limit", "STATUS_OK", "STATUS_PHYSICS", "STATUS_DROPPED", "STATUS_ORIENTATION",
           "STATUS_GRASP",
           "STATUS_SINGULAR_JACOBIAN", "TRACE_SIZE", "STATUS_REASONS", "TERMINATION_REASONS"]

STATUS_OK, STATUS_PHYSICS, STATUS_DROPPED, STATUS_ORIENTATION, STATUS_GRASP = 0, 1, 2, 3, 4
#: STATUS_SINGULAR_JACOBIAN + i: robot i's J J^T is not positive definite.
STATUS_SINGULAR_JACOBIAN = 16
#: The termination reason of each failure status (STATUS_SINGULAR_JACOBIAN + i: JACOBIAN_REASON).
STATUS_REASONS = {STATUS_DROPPED: "object_dropped", STATUS_GRASP: "grasp_broken",
                  STATUS_ORIENTATION: "orientation_singular", STATUS_PHYSICS: "physics_failed"}
JACOBIAN_REASON = "jacobian_singular"
#: Why an episode ended early (coded as ``info["termination"]`` in the environments): every value
#: :func:`status_reason` can return.
TERMINATION_REASONS = (*STATUS_REASONS.values(), JACOBIAN_REASON)


def status_reason(status: int) -> str | None:
    """The termination reason of a status code (None for STATUS_OK)."""
    if status >= STATUS_SINGULAR_JACOBIAN:
        return JACOBIAN_REASON
    return STATUS_REASONS.get(status)
#: Columns of a trace row: t, p_o (3), eta_o (3), v_o (6), the first 13 entries of every observation.
TRACE_SIZE = FOLLOWER_LAYOUT.slice("v_o").stop
# Where each field of an agent's observation row starts (FOLLOWER_LAYOUT), for the sense kernel.
_T, _P, _ETA, _V, _EE_POS, _EE_ETA, _EE_TWIST, _OFFSET = (
    FOLLOWER_LAYOUT.slice(name).start
    for name in ("t", "p_o", "eta_o", "v_o", "ee_pos", "ee_eta", "ee_twist", "grasp_offset")
)
#: The measured entries of an observation row, p_o .. ee_twist (contiguous in FOLLOWER_LAYOUT): what
#: a sensor reports. The time is the controllers' clock and the grasp offset a known constant.
MEASURED_SIZE = _OFFSET - _P


@kernel
def _finite(a, bound):
    """Every entry finite and at most ``bound`` in magnitude."""
    for x in a.flat:
        if not abs(x) <= bound:
            return False
    return True


class Limit(IntEnum):
    """Named slots of :attr:`ObjectState.limits` (see :class:`~coopenv.team.TerminationConfig`)."""

    START_HEIGHT = 0  #: z_o(0)
    DROP_BAND = 1  #: the optional height band (inf: off)
    MAX_PITCH = 2
    GRASP_TOLERANCE = 3
    MAX_JOINT_SPEED = 4
    FALL_SPEED = 5
    MIN_HEIGHT = 6


#: Size of :attr:`ObjectState.limits`.
LIMITS_SIZE = Limit.MIN_HEIGHT + 1


class _Fields(types.StructRef):
    """A structref type whose fields keep their array and scalar types (not literal ones)."""

    def preprocess_fields(self, fields):
        return tuple((n, types.unliteral(t)) for n, t in fields)


# The types are module-level classes, so that numba's on-disk cache can name them.
@structref.register
class RobotsType(_Fields):
    pass


@structref.register
class KinematicsType(_Fields):
    pass


@structref.register
class ActuationType(_Fields):
    pass


@structref.register
class FollowersType(_Fields):
    pass


@structref.register
class LeaderType(_Fields):
    pass


@structref.register
class ObjectStateType(_Fields):
    pass


@structref.register
class SensingType(_Fields):
    pass


def _proxy(name: str, numba_type, fields: tuple[str, ...], doc: str):
    """The Python side of a structure: built from its fields in order, each readable by name."""

    def __new__(cls, *values):
        if len(values) != len(fields):
            raise TypeError(f"{name} takes the fields {fields}, got {len(values)} values")
        return structref.StructRefProxy.__new__(cls, *values)

    proxy = type(name, (structref.StructRefProxy,), {"__new__": __new__, "__doc__": doc, "fields": fields,
                                                      "__module__": __name__})
    structref.define_proxy(proxy, numba_type, list(fields))
    return proxy


Robots = _proxy("Robots", RobotsType,
                ("q", "qd", "ee_pos", "ee_rot", "jacobian", "gravity", "ee_twist", "wrench", "torque", "obs",
                 "grasp_offset"),
                "Per robot (N rows, followers first): joint positions and speeds (N, n), end-effector pose, "
                "Jacobian (N, 6, n), gravity torques, twist, the wrench (N, 6) and torques (N, n) commanded, "
                "the observation rows (N, 28) and the grasp offsets p_i/o in the object frame (N, 3).")
Kinematics = _proxy("Kinematics", KinematicsType, ("origins", "kinds", "q_index", "table", "gravity", "work"),
                    "The chain model of :func:`coopenv.sim.kinematics.chain_kinematics` (gravity a float) and "
                    "its scratch array.")
Actuation = _proxy("Actuation", ActuationType, ("references", "gains", "effort", "drag", "clip", "n_base"),
                   "What :func:`coopenv.actuation.team_torques` needs beyond the robots' state: the bases' "
                   "references (N, 4), the gain vector, effort limits and damping compensation (N, n), the clip "
                   "switch and the number of base joints.")
Followers = _proxy("Followers", FollowersType, ("state", "gains", "residual"),
                   "The attached followers (rows 0 .. nf - 1): their adaptive state (nf, STATE_SIZE), gains "
                   "(nf, GAIN_SIZE) and the residual wrenches added to their law (nf, 6).")
Leader = _proxy("Leader", LeaderType, ("segments", "gains", "state", "last"),
                "A compiled PPC leader (:meth:`~coopenv.control.PrescribedPerformanceLeader.kernel_arrays`; no "
                "segments: none), on the row after the followers.")
ObjectState = _proxy("ObjectState", ObjectStateType, ("packed", "limits"),
                     "The object's PayloadState.packed (p, quat and v filled from pybullet; R and eta written by "
                     "the sense kernel) and the termination limits (:class:`Limit`).")
Sensing = _proxy("Sensing", SensingType, ("active", "scale", "noise", "history", "counter"),
                 "What the sensors report in place of the true measured entries (MEASURED_SIZE of them, p_o .. "
                 "ee_twist) of every observation row: ``active`` (False: the true values, untouched); the "
                 "noise's standard deviation per entry (MEASURED_SIZE,); standard normal draws (R, N, "
                 "MEASURED_SIZE), one (N, MEASURED_SIZE) block per sense call, cycled; the true entries of the "
                 "last D sense calls (D, N, MEASURED_SIZE): the rows report the oldest, a delay of D - 1 physics "
                 "steps; and two counters (int64): sense calls so far, the next noise block.")


@kernel
def _measure(obs, sensing):
    """Overwrite each row's measured entries with the sensors' report: the true entries of D - 1
    sense calls ago (the first call's until there are that many), plus scale * a standard normal draw."""
    history, noise, scale, counter = sensing.history, sensing.noise, sensing.scale, sensing.counter
    depth, N = history.shape[0], obs.shape[0]
    calls = counter[0]
    slot = calls % depth
    for i in range(N):
        for j in range(MEASURED_SIZE):
            history[slot, i, j] = obs[i, _P + j]
    oldest = (calls - depth + 1) % depth if calls >= depth - 1 else 0
    row = counter[1] % noise.shape[0]
    counter[0] = calls + 1
    counter[1] = row + 1
    for i in range(N):
        for j in range(MEASURED_SIZE):
            obs[i, _P + j] = history[oldest, i, j] + scale[j] * noise[row, i, j]


@kernel
def team_sense(t, trace, trace_row, robots, model, body, followers, sensing):
    """The sense stage (module docstring) at time ``t``. Returns a ``STATUS_*`` code.

    Trace row ``trace_row`` (if inside ``trace``) gets [t, p_o, eta_o, v_o], the true values (the
    layout of the observation's first 13 entries). The failure checks read the true state too;
    the followers' law reads its observation row, the sensors' report.
    """
    obj, limits = body.packed, body.limits
    R = obj[Packed.R:Packed.R + 9].reshape(3, 3)
    Q, QD, ee_pos, obs, offsets, W = robots.q, robots.qd, robots.ee_pos, robots.obs, robots.grasp_offset, robots.wrench
    N = Q.shape[0]
    quat_to_matrix_rpy(obj[Packed.QUAT:Packed.V], R, obj[Packed.ETA:Packed.R])
    if not (_finite(obj, math.inf) and _finite(Q, math.inf) and _finite(QD, limits[Limit.MAX_JOINT_SPEED])):
        return STATUS_PHYSICS
    for i in range(N):
        chain_kinematics(model.origins, model.kinds, model.q_index, model.table, model.gravity, Q[i], QD[i],
                         ee_pos[i], robots.ee_rot[i], robots.jacobian[i], robots.gravity[i], robots.ee_twist[i],
                         model.work)
        o = obs[i]
        o[_T] = t
        o[_P:_P + 3] = obj[Packed.P:Packed.P + 3]
        o[_ETA:_ETA + 3] = obj[Packed.ETA:Packed.ETA + 3]
        o[_V:_V + 6] = obj[Packed.V:Packed.V + 6]
        o[_EE_POS:_EE_POS + 3] = ee_pos[i]
        matrix_to_rpy_into(robots.ee_rot[i], o[_EE_ETA:_EE_ETA + 3])
        o[_EE_TWIST:_EE_TWIST + 6] = robots.ee_twist[i]
        o[_OFFSET:_OFFSET + 3] = offsets[i]
    if 0 <= trace_row < trace.shape[0]:
        trace[trace_row, 0] = t
        trace[trace_row, _P:_P + 3] = obj[Packed.P:Packed.P + 3]
        trace[trace_row, _ETA:_ETA + 3] = obj[Packed.ETA:Packed.ETA + 3]
        trace[trace_row, _V:_V + 6] = obj[Packed.V:Packed.V + 6]
    if sensing.active:
        _measure(obs, sensing)
    state, gains, residual = followers.state, followers.gains, followers.residual
    for i in range(state.shape[0]):
        if not follower_law(obs[i], gains[i], state[i], W[i]):
            return STATUS_ORIENTATION
        for j in range(6):
            W[i, j] += residual[i, j]
    # failure checks: the team lost the object (every grasp lost, falling, on the floor, out of the
    # optional band), the Euler singularity, one grasp lost
    tol2 = limits[Limit.GRASP_TOLERANCE] * limits[Limit.GRASP_TOLERANCE]
    lost = 0
    for i in range(N):
        c0, c1, c2 = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        d2 = 0.0
        for r in range(3):
            d = ee_pos[i, r] - obj[Packed.P + r] - (R[r, 0] * c0 + R[r, 1] * c1 + R[r, 2] * c2)
            d2 += d * d
        if d2 > tol2:
            lost += 1
    z, vz, pitch = obj[Packed.P + 2], obj[Packed.V + 2], obj[Packed.ETA + 1]
    if (lost == N or -vz > limits[Limit.FALL_SPEED] or z < limits[Limit.MIN_HEIGHT]
            or abs(z - limits[Limit.START_HEIGHT]) > limits[Limit.DROP_BAND]):
        return STATUS_DROPPED
    if abs(pitch) > limits[Limit.MAX_PITCH]:
        return STATUS_ORIENTATION
    if lost > 0:
        return STATUS_GRASP
    return STATUS_OK


@kernel
def team_actuate(leader, robots, actuation, leader_row):
    """The actuate stage (module docstring): the compiled leader on row ``leader_row`` when it has
    segments, then every robot's torques. Returns STATUS_OK or STATUS_SINGULAR_JACOBIAN + i."""
    if leader.segments.shape[0] > 0:
        ppc_law(robots.obs[leader_row], leader.segments, leader.gains, leader.state, leader.last,
                robots.wrench[leader_row])
    singular = team_torques(robots.wrench, robots.q, robots.qd, robots.ee_pos, robots.ee_rot, robots.jacobian,
                            robots.gravity, actuation.references, actuation.gains, actuation.effort, actuation.drag,
                            actuation.clip, actuation.n_base, robots.torque)
    if singular >= 0:
        return STATUS_SINGULAR_JACOBIAN + singular
    return STATUS_OK

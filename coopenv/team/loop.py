"""The team's closed loop: :class:`CoopSimulation` and its one rollout.

Per physics step the loop does, in this order: the compiled :func:`~coopenv.team.kernel.team_sense`
(sense the state after the last step, the followers' law, the failure checks) and
:func:`~coopenv.team.kernel.team_actuate` (the compiled leader, the actuation);
one ``setJointMotorControlArray`` per robot; ``stepSimulation``; one ``getJointStates`` per robot
and two reads of the object. Nothing else touches pybullet, and nothing is allocated per step
beyond the torque lists pybullet takes.

Who drives which robot:

* followers given to :meth:`CoopSimulation.attach_followers` run their law inside the kernel at
  every physics step (rows 0 .. N_f - 1), on their own state arrays;
* a :class:`~coopenv.control.PrescribedPerformanceLeader` passed as ``leader`` to
  :meth:`~CoopSimulation.rollout` runs compiled inside the kernel, at every physics step;
* any other ``leader`` (a callable or an object with ``act``, observation in, wrench out) is called
  from Python at every physics step on its FOLLOWER_LAYOUT observation;
* every other robot holds the wrench given in ``wrenches`` for the whole rollout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from ..actuation import REFERENCE_SIZE, Actuator
from ..control.follower import GAIN_SIZE, STATE_SIZE, AdaptiveStiffnessFollower, FollowerGain, FollowerState
from ..control.leader import LAST_SIZE, LEADER_GAIN_SIZE, LEADER_STATE_SIZE, PrescribedPerformanceLeader
from ..control.observation import FOLLOWER_LAYOUT
from ..jit import entry_point
from ..sim import Scene, build_scene
from ..sim.payload import Packed
from ..spatial import rpy_to_matrix
from .config import SimulationConfig, TerminationConfig
from .kernel import (
    LIMITS_SIZE,
    MEASURED_SIZE,
    STATUS_OK,
    STATUS_PHYSICS,
    STATUS_SINGULAR_JACOBIAN,
    TRACE_SIZE,
    Actuation,
    Followers,
    Kinematics,
    Leader,
    Limit,
    ObjectState,
    Robots,
    Sensing,
    status_reason,
    team_actuate,
    team_sense,
)

__all__ = ["CoopSimulation", "RolloutResult"]

_NO_LEADER = (np.zeros((0, 8)), np.zeros(LEADER_GAIN_SIZE), np.zeros(LEADER_STATE_SIZE), np.zeros(LAST_SIZE))


@dataclass(frozen=True)
class RolloutResult:
    """What a rollout did: the physics steps taken and why it stopped early (None: it did not)."""

    steps: int
    reason: str | None


class CoopSimulation:
    """The grasped scene with the team's arrays; :meth:`rollout` advances it.

    Args:
        config: scene, physics, actuation and termination (default: the paper's scenario).
        followers: adaptive stiffness followers to run inside the loop (see :meth:`attach_followers`).
        scene: a scene to take over (from :meth:`release_scene` of an earlier simulation): when it
            holds the same team and physics settings it is rearranged in place into this config's
            starting state (:meth:`~coopenv.sim.Scene.rearrange`, the same physics as a new build
            at a tenth of its cost), otherwise closed and a new one built.
    """

    def __init__(self, config: SimulationConfig | None = None, followers=None, scene: Scene | None = None):
        self.config = config if config is not None else SimulationConfig()
        if scene is not None and scene.world.connected and scene.world.config == self.config.world \
                and scene.can_rearrange(self.config.scene):
            try:
                scene.rearrange(self.config.scene)
            except Exception:
                scene.close()
                raise
            self.scene = scene
        else:
            if scene is not None:
                scene.close()
            self.scene = build_scene(self.config.scene, self.config.world)
        scene = self.scene
        self.actuators = [Actuator(r, self.config.actuation) for r in scene.robots]
        n_robots, n = len(scene.robots), scene.robots[0].n
        self.z0 = float(scene.payload.state.p[2])
        self.steps = 0
        self._cid = scene.world.client_id
        self._bodies = [(r.body_id, r.joint_indices) for r in scene.robots]
        self._payload_id = scene.payload.body_id
        self._obj = scene.payload.state.packed
        self._offsets = np.array([g.offset_position for g in scene.grasps])
        self._obs = np.zeros((n_robots, FOLLOWER_LAYOUT.size))
        self._W = np.zeros((n_robots, 6))
        self._TAU = np.zeros((n_robots, n))
        self._references = np.array([a.reference for a in self.actuators]).reshape(n_robots, REFERENCE_SIZE)
        for a, row in zip(self.actuators, self._references):
            a.reference = row  # the actuators keep their reference in the team's array
        self._effort = np.array([a.effort for a in self.actuators])
        self._drag = np.array([a.drag for a in self.actuators])
        self._gains = self.config.actuation.gain_vector()
        self._clip = bool(self.config.actuation.clip_torques)
        self._n_base = scene.robots[0].n_base
        self._work = np.zeros((len(scene.model.kinds), 9))
        self._no_trace = np.zeros((0, TRACE_SIZE))
        self._followers: list[AdaptiveStiffnessFollower] = []
        self._fstate = np.zeros((0, STATE_SIZE))
        self._fgains = np.zeros((0, GAIN_SIZE))
        self._fresidual = np.zeros((0, 6))
        self._sensing = Sensing(False, np.zeros(MEASURED_SIZE), np.zeros((1, n_robots, MEASURED_SIZE)),
                                np.zeros((1, n_robots, MEASURED_SIZE)), np.zeros(2, dtype=np.int64))
        self._sensing_rng: np.random.Generator | None = None
        self._sensing_arrays: tuple | None = None  # (scale, noise, history, counter) while the sensors are perturbed
        self.set_termination(self.config.termination)
        self._status = STATUS_OK
        #: the robot whose Jacobian was singular when a rollout ended with "jacobian_singular"
        self.singular_robot: str | None = None
        self._bind_kernel()
        if followers is not None:
            self.attach_followers(followers)
        self._status = self._sense(self._no_trace, -1)

    # ---------------------------------------------------------------------- properties
    @property
    def dt(self) -> float:
        return self.scene.world.time_step

    @property
    def time(self) -> float:
        return self.steps * self.dt

    @property
    def names(self) -> list[str]:
        return self.scene.names

    @property
    def n_followers(self) -> int:
        return self.scene.config.n_followers

    @property
    def followers(self) -> list[AdaptiveStiffnessFollower]:
        """The followers run inside the loop (empty if none are attached)."""
        return list(self._followers)

    @property
    def mass_estimates(self) -> np.ndarray:
        """m_hat of each attached follower (a copy)."""
        return self._fstate[:, FollowerState.M_HAT].copy()

    @property
    def grasp_offsets(self) -> np.ndarray:
        """p_io: each grasp point's offset from the object's centre of mass, world frame (N, 3)."""
        return self._offsets @ rpy_to_matrix(self.scene.payload.state.eta).T

    @property
    def follower_wrenches(self) -> np.ndarray:
        """The wrenches the attached followers computed at the last sensed state (a copy)."""
        return self._W[: len(self._followers)].copy()

    def set_termination(self, termination: TerminationConfig) -> None:
        if not hasattr(self, "_limits"):
            self._limits = np.zeros(LIMITS_SIZE)
        L = self._limits
        L[Limit.START_HEIGHT] = self.z0
        L[Limit.DROP_BAND] = math.inf if termination.drop_height is None else termination.drop_height
        L[Limit.MAX_PITCH] = termination.max_pitch
        L[Limit.GRASP_TOLERANCE] = termination.grasp_tolerance
        L[Limit.MAX_JOINT_SPEED] = termination.max_joint_speed
        L[Limit.FALL_SPEED] = termination.fall_speed
        L[Limit.MIN_HEIGHT] = termination.min_height

    def attach_followers(self, followers) -> None:
        """Run these followers' law inside the loop on robots 0 .. len - 1, at every physics step.

        Each follower's adaptive state is moved into the team's array (``follower.m_hat`` and
        ``set_point`` stay current); pass an empty list to detach them."""
        followers = list(followers)
        if len(followers) > self.n_followers:
            raise ValueError(f"followers: the scene has {self.n_followers} followers, got {len(followers)}")
        for f in followers:
            if not isinstance(f, AdaptiveStiffnessFollower):
                raise TypeError(f"followers must be AdaptiveStiffnessFollower, got {type(f).__name__}")
        self._fstate = np.zeros((len(followers), STATE_SIZE))
        self._fgains = np.array([f.gains for f in followers]).reshape(len(followers), GAIN_SIZE)
        self._fresidual = np.zeros((len(followers), 6))
        for f, row in zip(followers, self._fstate):
            f.bind_state(row)
        self._followers = followers
        self._W[: len(followers)] = 0.0
        self._bind_kernel()
        if len(followers):  # their first wrench, at the current state
            self._status = self._sense(self._no_trace, -1)

    # ---------------------------------------------------------------------- stepping
    def _bind_kernel(self) -> None:
        """Group the team's arrays into the kernels' structures (views: nothing is copied) and
        take the kernels' compiled entry points."""
        m, st = self.scene.model, self.scene.team
        self._robots = Robots(st.q, st.qd, st.ee_pos, st.ee_rot, st.jacobian, st.gravity, st.ee_twist, self._W,
                              self._TAU, self._obs, self._offsets)
        self._kinematics = Kinematics(m.origins, m.kinds, m.q_index, m.table, float(self.config.world.gravity),
                                      self._work)
        self._actuation = Actuation(self._references, self._gains, self._effort, self._drag, self._clip,
                                    int(self._n_base))
        self._object = ObjectState(self._obj, self._limits)
        self._followers_struct = Followers(self._fstate, self._fgains, self._fresidual)
        self._no_leader = Leader(*_NO_LEADER)
        self._sense_entry = entry_point(team_sense, 0.0, self._no_trace, -1, self._robots, self._kinematics,
                                        self._object, self._followers_struct, self._sensing)
        self._actuate_entry = entry_point(team_actuate, self._no_leader, self._robots, self._actuation, 0)

    def _sense(self, trace, trace_row: int) -> int:
        """The sense kernel at the current state."""
        return self._sense_entry(self.steps * self.dt, trace, trace_row, self._robots, self._kinematics,
                                 self._object, self._followers_struct, self._sensing)

    def set_sensing(self, noise_std, delay_steps: int, rng: np.random.Generator | None = None) -> None:
        """What the sensors report from now on, in place of the true values, in every robot's
        observation row (the agents' observations, and what the followers' law and a compiled
        leader read): the true measured entries (:data:`~coopenv.team.kernel.MEASURED_SIZE` of
        them, p_o .. ee_twist) of ``delay_steps`` physics steps ago plus Gaussian noise of standard
        deviation ``noise_std`` (one per entry, or one for all) drawn from ``rng`` at every physics
        step. The time entry stays the clock's; the failure checks, the trace and the joint-level
        actuation read the true state. ``noise_std=0, delay_steps=0``: the true values again."""
        scale = np.broadcast_to(np.asarray(noise_std, dtype=float), (MEASURED_SIZE,)).copy()
        if not np.all(np.isfinite(scale)) or np.any(scale < 0):
            raise ValueError(f"noise_std must be finite and non-negative, got {np.asarray(noise_std).tolist()}")
        if not (isinstance(delay_steps, (int, np.integer)) and not isinstance(delay_steps, bool) and delay_steps >= 0):
            raise ValueError(f"delay_steps must be a non-negative int, got {delay_steps!r}")
        noisy = bool(np.any(scale > 0))
        if noisy and rng is None:
            raise ValueError("rng: noise needs a generator to draw it from")
        n_robots = self._obs.shape[0]
        self._sensing_rng = rng if noisy else None
        self._sensing_arrays = (scale, np.zeros((1, n_robots, MEASURED_SIZE)),
                                np.zeros((int(delay_steps) + 1, n_robots, MEASURED_SIZE)), np.zeros(2, dtype=np.int64))
        if noisy:
            rng.standard_normal(out=self._sensing_arrays[1])
        active = noisy or delay_steps > 0
        self._sensing = Sensing(active, *self._sensing_arrays)
        if not active:
            self._sensing_arrays = None  # the rows are the true values
        self._bind_kernel()
        self._status = self._sense(self._no_trace, -1)  # the rows as the sensors report them

    def _draw_noise(self, steps: int) -> None:
        """Fresh standard normals for the next ``steps`` sense calls of a rollout (a larger
        block, and the kernels bound to it anew, when a rollout is longer than any before)."""
        scale, noise, history, counter = self._sensing_arrays
        if noise.shape[0] < steps:
            noise = np.empty((steps, *noise.shape[1:]))
            self._sensing_arrays = (scale, noise, history, counter)
            self._sensing = Sensing(True, *self._sensing_arrays)
            self._bind_kernel()
        self._sensing_rng.standard_normal(out=noise)
        counter[1] = 0

    def set_follower_residuals(self, residuals) -> None:
        """Wrenches (world frame, one row per attached follower) added to the followers' law at
        every physics step from now on, until set again (zeros: the paper's law alone)."""
        r = np.asarray(residuals, dtype=float)
        if r.shape != self._fresidual.shape:
            raise ValueError(f"residuals: need shape {self._fresidual.shape} (a row per follower), got {r.shape}")
        if not np.all(np.isfinite(r)):
            raise ValueError(f"residuals hold NaN or inf: {r.tolist()}")
        self._fresidual[:] = r

    def set_follower_damping(self, damping) -> None:
        """The followers' damping K_v (one row of 6 diagonal entries per attached follower, as
        :attr:`~coopenv.control.FollowerConfig.damping`) from now on, until set again or the
        followers are attached anew (which restores their configured gains). Every entry must be
        finite and positive: a positive damping keeps the law passive (the argument of Theorem 1
        holds with a time-varying K_v(t) >= K_min > 0)."""
        d = np.asarray(damping, dtype=float)
        rows = self._fgains.shape[0]
        if d.shape != (rows, 6):
            raise ValueError(f"damping: need shape {(rows, 6)} (a row per follower), got {d.shape}")
        if not np.all(np.isfinite(d)) or np.any(d <= 0):
            raise ValueError(f"damping must be finite and positive, got {d.tolist()}")
        self._fgains[:, FollowerGain.K_V:FollowerGain.K_V + 6] = d

    def _set_wrenches(self, wrenches, first: int) -> None:
        rows = self._W.shape[0] - first
        if wrenches is None:
            self._W[first:] = 0.0
            return
        w = np.asarray(wrenches, dtype=float)
        if w.shape != (rows, 6):
            if w.ndim == 2 or w.size != rows * 6:
                raise ValueError(f"wrenches: need {rows} wrenches of shape (6,) (robots {first}..), got {w.shape}")
            w = w.reshape(rows, 6)
        if not np.all(np.isfinite(w)):
            raise ValueError(f"wrenches hold NaN or inf: {w.tolist()}")
        self._W[first:] = w

    def rollout(
        self,
        steps: int,
        wrenches=None,
        leader=None,
        before_step: Callable[[int], None] | None = None,
        record: Callable[[CoopSimulation], None] | None = None,
        record_every: int = 1,
        check_every: int = 1,
        trace: np.ndarray | None = None,
    ) -> RolloutResult:
        """Advance up to ``steps`` physics steps with the team's closed loop.

        Args:
            steps: physics steps to take.
            wrenches: end-effector wrenches (world frame) held by the robots that neither an
                attached follower nor ``leader`` drives, in robot order (default zeros).
            leader: the policy of the first robot after the attached followers, called at every
                physics step (a PrescribedPerformanceLeader runs compiled; anything else with
                ``act_unchecked``, ``act`` or a call gets its FOLLOWER_LAYOUT observation).
            before_step: called with the step index just before each stepSimulation (external
                forces, disturbances).
            record: called with this simulation at the starting state and after every step whose
                count is a multiple of ``record_every`` (the state sensed, the followers' and,
                except after the last step, the leader's wrenches for it computed).
            check_every: the failure checks end the rollout at steps that are multiples of this
                (counted from the simulation's start) and at the last step; a non-finite state
                ends it at once.
            trace: an optional (T, 13) array; row k gets [t, p_o, eta_o, v_o] after step k
                (row 0: the state before the first step), for the rows it has.

        Returns the steps taken and the termination reason (None when all steps were taken and
        the final state is healthy).
        """
        if self.scene is None:
            raise RuntimeError("rollout: this simulation released its scene to a newer one (an env reset)")
        trace = self._check_rollout(steps, record_every, check_every, trace)
        compiled, act = self._bind_leader(leader)
        self._set_wrenches(wrenches, len(self._followers) + (leader is not None))
        if self._status == STATUS_PHYSICS:
            return RolloutResult(0, status_reason(STATUS_PHYSICS))
        if self.steps < trace.shape[0]:
            trace[self.steps] = np.concatenate(([self.time], self._obj[Packed.P:Packed.P + 3],
                                                self._obj[Packed.ETA:Packed.ETA + 3], self._obj[Packed.V:Packed.V + 6]))
        if self._sensing_rng is not None and steps > 0:
            self._draw_noise(steps)
        return self._run(steps, compiled, act, before_step, record, record_every, check_every, trace)

    def _check_rollout(self, steps, record_every, check_every, trace) -> np.ndarray:
        """Validate :meth:`rollout`'s arguments; returns the trace array to write (an empty one
        when none is given)."""
        if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool) and steps >= 0):
            raise ValueError(f"steps must be a non-negative int, got {steps!r}")
        for name, v in (("record_every", record_every), ("check_every", check_every)):
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"{name} must be a positive int, got {v!r}")
        if trace is None:
            return self._no_trace
        if not (
            isinstance(trace, np.ndarray)
            and trace.dtype == np.float64
            and trace.ndim == 2
            and trace.shape[1] == TRACE_SIZE
            and trace.flags.c_contiguous
            and trace.flags.writeable
        ):
            raise ValueError(f"trace must be a writeable C-contiguous float64 array of shape (T, {TRACE_SIZE})")
        return trace

    def _bind_leader(self, leader):
        """(the compiled leader's arrays, a Python policy): a PrescribedPerformanceLeader runs
        compiled inside the kernel (its :meth:`~PrescribedPerformanceLeader.kernel_arrays`); any
        other policy is called from Python (``act_unchecked``, ``act`` or the object itself)."""
        if leader is None:
            return self._no_leader, None
        if len(self._followers) + 1 > self._W.shape[0]:
            raise ValueError("leader: every robot is already driven by an attached follower")
        if isinstance(leader, PrescribedPerformanceLeader):
            return Leader(*leader.kernel_arrays()), None
        act = getattr(leader, "act_unchecked", None) or getattr(leader, "act", None) or leader
        if not callable(act):
            raise TypeError(f"leader must be a policy (act or a call), got {type(leader).__name__}")
        return self._no_leader, act

    def _run(self, steps, compiled, act, before_step, record, record_every, check_every, trace) -> RolloutResult:
        """The hot loop of :meth:`rollout` over validated arguments: the wrenches the robots hold
        are already in the team's wrench array (:meth:`_set_wrenches`)."""
        nf = len(self._followers)
        # the hot loop: locals only, pybullet's client id passed positionally
        cid, payload = self._cid, self._payload_id
        reads = [(body, joints, i) for i, (body, joints) in enumerate(self._bodies)]
        motors = [(body, joints) for body, joints in self._bodies]
        team = self.scene.team
        Q, QD, obj, TAU, W, obs = team.q, team.qd, self._obj, self._TAU, self._W, self._obs
        torque, get_states, set_motors = pb.TORQUE_CONTROL, pb.getJointStates, pb.setJointMotorControlArray
        get_pose, get_velocity, step_sim = pb.getBasePositionAndOrientation, pb.getBaseVelocity, pb.stepSimulation
        sense, actuate, dt = self._sense_entry, self._actuate_entry, self.dt
        robots, kinematics, obj_state, followers = self._robots, self._kinematics, self._object, self._followers_struct
        sensing = self._sensing
        actuation = self._actuation
        taken = 0
        status = STATUS_OK
        n0 = self.steps
        try:
            for k in range(steps):
                n = n0 + k
                status = (sense(n * dt, trace, n, robots, kinematics, obj_state, followers, sensing) if k > 0
                          else STATUS_OK)
                if status != STATUS_PHYSICS:
                    if act is not None:  # a Python policy (compiled is then the empty leader)
                        W[nf] = act(obs[nf])
                    status = max(status, actuate(compiled, robots, actuation, nf))
                if record is not None and n % record_every == 0:
                    record(self)
                if status >= STATUS_SINGULAR_JACOBIAN or (
                    k > 0 and status and (status == STATUS_PHYSICS or n % check_every == 0)
                ):
                    break
                for (body, joints), tau in zip(motors, TAU.tolist()):
                    set_motors(body, joints, torque, forces=tau, physicsClientId=cid)
                if before_step is not None:
                    before_step(k)
                step_sim(cid)
                taken += 1
                self.steps = n + 1
                for body, joints, i in reads:
                    js = get_states(body, joints, cid)
                    Q[i] = [s[0] for s in js]
                    QD[i] = [s[1] for s in js]
                pos, quat = get_pose(payload, cid)
                lin, ang = get_velocity(payload, cid)
                obj[Packed.P:Packed.ETA] = pos + quat + lin + ang  # p, quat, v: contiguous
            else:
                if steps > 0:
                    status = self._sense(trace, self.steps)
                    if record is not None and self.steps % record_every == 0:
                        record(self)
        finally:
            self.scene.world.step_count += taken
        self._status = status
        if status >= STATUS_SINGULAR_JACOBIAN:
            self.singular_robot = self.names[status - STATUS_SINGULAR_JACOBIAN]
        return RolloutResult(taken, status_reason(status))

    def step(self, wrenches) -> RolloutResult:
        """One physics step, every robot not driven by an attached follower holding its wrench."""
        return self.rollout(1, wrenches=wrenches)

    # ---------------------------------------------------------------------- reading
    def observation(self, i: int) -> np.ndarray:
        """Agent i's measurements in :data:`FOLLOWER_LAYOUT` order (a fresh array)."""
        return self._obs[i].copy()

    def true_observation(self, i: int) -> np.ndarray:
        """Agent i's observation row as the state is, without the sensors' delay and noise
        (:meth:`set_sensing`; a fresh array, :meth:`observation`'s when the sensors are exact):
        for an expert that labels what a perturbed agent sees with what it should have done."""
        row = self._obs[i].copy()
        if self._sensing_arrays is not None:
            _, _, history, counter = self._sensing_arrays
            start = FOLLOWER_LAYOUT.slice("p_o").start
            row[start:start + MEASURED_SIZE] = history[(counter[0] - 1) % history.shape[0], i]
        return row

    @property
    def torques(self) -> np.ndarray:
        """The joint torques commanded for the last step (N, n; a copy)."""
        return self._TAU.copy()

    @property
    def wrenches(self) -> np.ndarray:
        """Every robot's end-effector wrench of the last step (N, 6; a copy)."""
        return self._W.copy()

    def physics_ok(self) -> bool:
        """The cheap check: the object's and every joint's state are finite."""
        return self._status != STATUS_PHYSICS

    def health(self) -> str | None:
        """None while the episode may go on, else one of :data:`TERMINATION_REASONS`."""
        return status_reason(self._status)

    def release_scene(self) -> Scene | None:
        """Hand the scene over to a new simulation (``CoopSimulation(config, scene=...)``), which
        rearranges it for its episode; this simulation can then no longer run or close it. A
        scene whose physics failed (non-finite state) is closed instead and None returned: the
        engine's internal buffers may hold the NaN, so the next simulation builds afresh."""
        scene, self.scene = self.scene, None
        if scene is None:
            raise RuntimeError("release_scene: this simulation's scene was already released")
        if self._status == STATUS_PHYSICS:
            scene.close()
            return None
        return scene

    def close(self) -> None:
        if self.scene is not None:
            self.scene.close()

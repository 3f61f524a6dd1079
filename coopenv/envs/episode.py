"""What both environments share: building an episode from a seed, observations, STL rewards,
termination and rendering. The environments add their spaces and who acts."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pybullet as pb

from ..control.leader import default_leader_config
from ..control.observation import FOLLOWER_LAYOUT, LEADER_LAYOUT, ROBUSTNESS_CLIP
from ..sim import Scene, SceneConfig
from ..stl import EVAL_SEED_START, ConstraintCost, RobustnessReward, Task, make_task, paper_funnel_schedule
from ..stl.features import PredicateFeatures
from ..stl.funnels import FragmentError, FunnelSchedule
from ..stl.planning import Plan, PlanConfig
from ..stl.shaping import ConjunctPotential, TargetPotential
from ..team import CoopSimulation, SimulationConfig, targets_outside_workspace
from ..team.limits import team_limits
from ..team.perturbation import ActionDelay, EpisodePerturbation
from ..team.roles import FollowerSignals, follower_signals
from ..teleop.overlay import TaskOverlay
from .config import EnvConfig
from .info import termination_code

__all__ = ["Episode"]


class Episode:
    """One episode of an :class:`EnvConfig`: simulation, task, leader funnels, reward, bookkeeping."""

    def __init__(self, config: EnvConfig, rng: np.random.Generator, scene: Scene | None = None):
        """``scene``: the last episode's (:meth:`release_scene`), rearranged for this one in place
        when it fits (:class:`~coopenv.team.CoopSimulation`); the episode is the same as on a new
        scene, bit for bit."""
        self.config = config
        r = config.randomization
        #: this episode's draw of ``config.perturbation`` (None: nothing perturbed). Its generator is
        #: spawned, not drawn from ``rng``: the seed's other draws stay the unperturbed episode's
        self.perturbation = (EpisodePerturbation(config.perturbation, rng.spawn(1)[0], config.object_mass)
                             if config.perturbation.active else None)
        # the draws happen in a fixed order so that a seed fixes the whole episode
        task_seed = config.task_seed if config.task_seed is not None else int(rng.integers(0, EVAL_SEED_START))
        mass = float(rng.uniform(*r.mass_range)) if r.mass_range is not None else config.object_mass
        if self.perturbation is not None and config.perturbation.mass_range is not None:
            mass = self.perturbation.mass
        dxy = rng.uniform(-r.position_noise, r.position_noise, size=2) if r.position_noise else np.zeros(2)
        yaw = float(rng.uniform(-r.yaw_noise, r.yaw_noise)) if r.yaw_noise else 0.0
        dr = float(rng.uniform(-r.grasp_radius_noise, r.grasp_radius_noise)) if r.grasp_radius_noise else 0.0
        base_task = make_task(config.task, seed=task_seed)
        start = (base_task.start[0] + float(dxy[0]), base_task.start[1] + float(dxy[1]), base_task.start[2])
        self.task: Task = make_task(config.task, seed=task_seed, start=start) if np.any(dxy) else base_task
        self.sim = CoopSimulation(
            SimulationConfig(
                scene=config.scene_config(object_mass=mass, object_pose=(*start, 0.0, 0.0, yaw),
                                          grasp_radius=SceneConfig.grasp_radius + dr,
                                          grasp_inset=SceneConfig.grasp_inset - dr),
                world=config.world,
                actuation=config.actuation,
                termination=config.termination,
            ),
            scene=scene,
        )
        if self.perturbation is not None:
            self.perturbation.mass = mass
            self.perturbation.attach(self.sim, config.control_substeps)
        if self.task.name == "formula":  # the named families lie inside the workspace by construction
            for line in targets_outside_workspace(self.task.formula, self.sim.config.scene):
                warnings.warn(f"task: {line}", stacklevel=3)
        self._compile_funnels(config)
        self._make_rewards(config)
        #: the formula-generic task block of the leader's observation (None: not asked for)
        self.predicate_features = (PredicateFeatures(self.task.formula, config.predicate_features)
                                   if config.predicate_features else None)
        #: the plan is a chain of via-point funnels: the PPC leader tracks it with a higher bandwidth
        self.leader_tracking = self.plan is not None and self.plan.via_points > 0
        self._overlay: TaskOverlay | None = None
        self.horizon_steps = int(math.ceil(self.task.horizon / config.control_dt - 1e-9))
        #: env steps of a release phase after the horizon (ReleaseConfig; 0: none). Drawn last, and
        #: only when asked for, so that every other draw of a seed stays as it was
        self.release_steps = 0
        if config.release.probability > 0 and rng.uniform() < config.release.probability:
            seconds = float(rng.uniform(*config.release.seconds))
            self.release_steps = int(math.ceil(seconds / config.control_dt - 1e-9))
        #: the episode's last env step: the horizon, or the end of its release phase
        self.end_steps = self.horizon_steps + self.release_steps
        self.env_steps = 0
        self.termination_reason: str | None = None
        self.mass = mass
        self.leader_limits = np.array(config.leader_limits)
        self.follower_limits = np.array(config.follower_limits)

    def _make_rewards(self, config: EnvConfig) -> None:
        """The reward (the task's robustness and the optional shaping potentials) and the cost."""
        self.reward = RobustnessReward(self.task.formula, config.control_dt, config.reward_mode)
        self.reward.reset(self.sample())
        #: the task's hard constraints, checked at each step's sample (``info["cost"]``)
        self.constraint_cost = ConstraintCost(self.task.formula)
        self.cost = 0.0
        self.potential: TargetPotential | None = None
        if config.target_potential > 0:
            if self.schedule is None:
                raise ValueError(f"target_potential needs a task with a sound plan, got {self.task.text!r}: "
                                 f"{self.schedule_error}")
            self.potential = TargetPotential(self.schedule, float(config.target_potential), config.potential_discount)
            self.potential.reset(self.sim.time, self.sim.scene.payload.state.p)
        self.conjunct_potential: ConjunctPotential | None = None
        if config.conjunct_potential > 0:
            self.conjunct_potential = ConjunctPotential(self.task.formula, config.control_dt,
                                                        float(config.conjunct_potential),
                                                        config.potential_discount, ROBUSTNESS_CLIP)
            self.conjunct_potential.reset(self.sample())

    def plan_config(self, **overrides) -> PlanConfig:
        """The planner's settings for this episode: the env's margin and what this team can do
        (:func:`coopenv.team.team_limits`: its masses, the PPC leader's force under the env's
        ``leader_force_limit``, the followers' damping); ``overrides`` are PlanConfig fields."""
        config = self.config
        leader = default_leader_config(False, force_limit=config.leader_force_limit)
        damping = float(np.ravel(config.follower_config().damping)[0])
        team = team_limits(self.sim.config.scene, leader.max_force, damping)
        return PlanConfig(**{"margin": config.margin, "team": team, **overrides})

    def _compile_funnels(self, config: EnvConfig) -> None:
        """The leader's funnels: the paper's own for its task (``paper_funnels``), else the extended
        compiler's plan (:meth:`Task.plan`); where no sound plan exists, none, and
        ``schedule_error`` says why."""
        self.schedule: FunnelSchedule | None
        #: the extended compiler's plan (branch, via-points; None for the paper's own funnels or
        #: where no sound plan exists, then ``schedule_error`` says why)
        self.plan: Plan | None = None
        self.schedule_error: str | None = None
        self.uses_paper_funnels = self.task.name == "paper" and config.paper_funnels
        if self.uses_paper_funnels:
            self.schedule = paper_funnel_schedule()
        else:
            try:
                self.plan = self.task.plan(self.plan_config())
                self.schedule = self.plan.schedule
            except FragmentError as err:
                self.schedule = None  # no sound funnels to offer: no PPC baseline
                self.schedule_error = str(err)

    # ------------------------------------------------------------------------- signals
    def sample(self) -> dict:
        ps = self.sim.scene.payload.state
        return {"p": ps.p, "eta": ps.eta, "v": ps.v[:3], "w": ps.v[3:]}

    def observation(self, i: int, true: bool = False) -> np.ndarray:
        """Agent i's observation (its role's layout); ``true``: as the state is, without the
        perturbation's sensor delay and noise (:meth:`~coopenv.team.CoopSimulation.true_observation`)."""
        base = self.sim.true_observation(i) if true else self.sim.observation(i)
        if i < self.sim.n_followers:
            return base
        t = self.sim.time
        if self.schedule is not None:
            target, gamma, deadline = self.schedule.target(t), self.schedule.gamma(t), self.schedule.deadline(t)
        else:
            target, gamma, deadline = np.asarray(self.task.start), 0.0, self.task.horizon
        mon = self.reward.monitor
        clip = ROBUSTNESS_CLIP
        obs = LEADER_LAYOUT.pack(
            **{name: base[FOLLOWER_LAYOUT.slice(name)] for name, _ in FOLLOWER_LAYOUT.fields},
            target=target,
            time_to_deadline=max(deadline - t, 0.0),
            gamma=gamma,
            robustness_interval=np.clip([mon.lower, mon.upper], -clip, clip),
            robustness_hold=np.clip(mon.hold, -clip, clip),
        )
        if self.predicate_features is None:
            return obs
        return np.concatenate((obs, self.predicate_features.block(t, self.sample())))

    def state(self) -> np.ndarray:
        """Global state: time, object pose and twist, every robot's q and qd, the task features."""
        ps = self.sim.scene.payload.state
        parts = [[self.sim.time], ps.p, ps.eta, ps.v]
        for r in self.sim.scene.robots:
            parts += [r.state.q, r.state.qd]
        leader_obs = self.observation(self.sim.n_followers) if self.config.n_leaders else np.zeros(LEADER_LAYOUT.size)
        parts.append(leader_obs[FOLLOWER_LAYOUT.size : LEADER_LAYOUT.size])
        return np.concatenate(parts)

    # ------------------------------------------------------------------------- stepping
    def rollout(self, wrenches, leader=None) -> None:
        """One env step's physics (``control_substeps`` physics steps, the failure checks at its
        end) with the robots not driven inside holding ``wrenches``, the episode's external wrench
        applied at every physics step."""
        substeps = self.config.control_substeps
        before_step = self.perturbation.before_step if self.perturbation is not None else None
        self.sim.rollout(substeps, wrenches=wrenches, leader=leader, before_step=before_step, check_every=substeps)

    def action_delay(self, zero) -> ActionDelay:
        """The delay line of the episode's ``perturbation.action_delay`` (``zero``: what is applied
        before the first action arrives)."""
        return ActionDelay(self.config.perturbation.action_delay, zero)

    def finish_step(self) -> tuple[float, bool, bool, dict]:
        """After the physics substeps of one env step: reward, termination, truncation, info."""
        self.env_steps += 1
        reason = self.sim.health()
        truncated = reason is None and self.env_steps >= self.end_steps
        over = reason is not None or truncated
        if reason == "physics_failed":
            reward = 0.0
        else:
            sample = self.sample()
            reward = self.reward.step(sample, episode_over=over)
            if self.potential is not None:
                reward += self.potential.step(self.sim.time, sample["p"], episode_over=over)
            if self.conjunct_potential is not None:
                reward += self.conjunct_potential.step(sample, episode_over=over)
        if reason is not None:
            reward -= self.config.failure_penalty
        self.termination_reason = reason
        self.cost = self._step_cost(reason)
        return reward, reason is not None, truncated, self.info()

    def _step_cost(self, reason: str | None) -> float:
        """This step's cost (:data:`coopenv.envs.info.INFO_KEYS`): the hard constraints its sample
        breaks, plus 1 for a torn grasp (none checked after a physics failure: no state to read)."""
        if reason == "physics_failed":
            return 0.0
        cost = self.constraint_cost.step(self.sim.time, self.sim.scene.payload.state.p)
        return cost + (1.0 if reason == "grasp_broken" else 0.0)

    def info(self, followers: bool = False, estimates: bool = False, signals: FollowerSignals | None = None) -> dict:
        """The step's info (:mod:`coopenv.envs.info`): numbers only, the same keys at reset and at
        every step; ``followers`` adds TEAM_INFO_KEYS (from ``signals`` when the caller has this
        step's already, else computed), ``estimates`` ESTIMATE_INFO_KEYS."""
        mon = self.reward.monitor
        info = {
            "t": self.sim.time,
            "termination": termination_code(self.termination_reason),
            "truncated_by_horizon": self.termination_reason is None and self.env_steps >= self.end_steps,
            "leader_idle": self.leader_idle,
            "robustness": float(self.reward.value),
            "robustness_interval": np.array([mon.lower, mon.upper], dtype=float),
            "robustness_final": bool(mon.done),
            "object_mass": float(self.mass),
            "cost": self.cost,
        }
        nf = self.sim.n_followers
        if followers and nf:
            if self.termination_reason == "physics_failed":
                info.update(load_share=np.zeros(nf), internal_force_N=0.0, object_speed=0.0, object_spin=0.0)
            else:
                signals = signals if signals is not None else self.follower_signals()
                info.update(load_share=signals.load_share, internal_force_N=signals.internal_force_total,
                            object_speed=signals.object_speed, object_spin=signals.object_spin)
        if estimates:
            info["mass_estimates"] = self.sim.mass_estimates
        return info

    @property
    def leader_idle(self) -> bool:
        """Whether the leader is idle now: the release phase after the horizon (ReleaseConfig)."""
        return self.release_steps > 0 and self.env_steps >= self.horizon_steps

    def in_final_seconds(self, seconds: float) -> bool:
        """Whether the next env step is one of the task's last ``seconds`` before its horizon,
        counted in control periods (the leader's handover window, :class:`~coopenv.envs.config.LeaderRoleConfig`);
        False once the horizon is reached."""
        steps_left = self.horizon_steps - self.env_steps
        return steps_left > 0 and steps_left * self.config.control_dt <= seconds + 1e-9

    def follower_signals(self) -> FollowerSignals:
        """Load shares, internal forces and the object's speed after the last step
        (:mod:`coopenv.team.roles`), with the episode's true mass."""
        return follower_signals(self.sim, self.mass)

    # ------------------------------------------------------------------------- rendering
    def show_task(self) -> TaskOverlay:
        """The task's markers in the world (targets, obstacles, corridors: visual only), made at
        the first frame of the episode and taken out when it ends; the active target highlighted."""
        if self._overlay is None:
            self._overlay = TaskOverlay(self.sim.scene.world, self.task.formula)
        target = self.schedule.target(self.sim.time) if self.schedule is not None else None
        self._overlay.highlight(target)
        return self._overlay

    def _remove_markers(self) -> None:
        if self._overlay is not None and self.sim.scene is not None and self.sim.scene.world.connected:
            self._overlay.remove()
        self._overlay = None

    def render_rgb(self, width: int = 320, height: int = 240, look_at=None, distance: float = 2.6,
                   yaw: float = 35.0, pitch: float = -35.0, segmentation: bool = False):
        """An RGB frame (pybullet's software renderer) with the task's markers; the camera looks
        at ``look_at`` (default the object) from ``distance``, ``yaw`` and ``pitch`` (degrees).
        ``segmentation``: also the body id seen at each pixel (height, width; -1: none), as
        ``(rgb, ids)``: what a test reads to see that the robots are in view."""
        self.show_task()
        cid = self.sim.scene.world.client_id
        target = self.sim.scene.payload.state.p if look_at is None else np.asarray(look_at, dtype=float)
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(target), distance=distance, yaw=yaw, pitch=pitch, roll=0.0, upAxisIndex=2,
            physicsClientId=cid,
        )
        proj = pb.computeProjectionMatrixFOV(
            fov=60.0, aspect=width / height, nearVal=0.05, farVal=20.0, physicsClientId=cid
        )
        _, _, rgba, _, seg = pb.getCameraImage(
            width, height, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=cid,
            flags=0 if segmentation else pb.ER_NO_SEGMENTATION_MASK,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
        if not segmentation:
            return rgb
        ids = np.asarray(seg, dtype=np.int64).reshape(height, width)
        return rgb, np.where(ids >= 0, ids & ((1 << 24) - 1), -1)

    def release_scene(self) -> Scene | None:
        """Give the scene to the next episode (``Episode(config, rng, scene=...)``; None after a
        physics failure: the next episode builds a new one); this one can no longer step."""
        self._remove_markers()
        return self.sim.release_scene()

    def close(self) -> None:
        self._remove_markers()
        self.sim.close()

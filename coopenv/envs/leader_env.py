"""Gymnasium ``CoopManip-v1`` (and its variants): the leader learns, the followers run the paper's adaptive
stiffness controller inside (at every physics step).

Action: the leader's end-effector wrench normalised to [-1, 1]^6 (x ``leader_force_limit`` for the
force, ``leader_moment_limit`` for the moment; clipped to the space), held for ``control_substeps``
physics steps (default 12: 20 Hz over 240 Hz). Observation: :data:`coopenv.control.LEADER_LAYOUT`
(own measurements, the object, the active funnel target, time to its deadline, gamma and the online
monitor's robustness interval). Reward: the task's STL robustness, ``dense`` or ``sparse`` (see
:mod:`coopenv.stl.monitor`). Keyword arguments: the fields of :class:`EnvConfig`, plus
``follower_config``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..control import FollowerConfig
from ..control.observation import LEADER_LAYOUT
from ..stl.features import predicate_block_bounds
from ..stl.funnels import FragmentError
from ..stl.planning import compile_plan
from ..validation import check_number
from .common import BaselineAgent, action_to_wrench, make_follower, make_leader
from .config import EnvConfig
from .episode import Episode
from .scaffold import EpisodeOwner, resolve_config, with_observation_table

__all__ = ["CoopManipEnv", "ReplanningLeader", "baseline_leader"]


@with_observation_table
class CoopManipEnv(EpisodeOwner, gym.Env):
    """## Description

    The paper's cooperative manipulation with a learned leader: N_f youBots carry a slab with the
    paper's adaptive stiffness law (eq. (12)-(14), run inside at every physics step) while the
    agent, the leader, drives it to satisfy an STL task (the paper's Section VI formula, or a task
    family drawn per reset). The leader knows the task; the followers only carry.

    ## Action space

    ``Box(-1, 1, (6,), float64)``: the leader's end-effector wrench [force (3); moment (3)], world
    frame, normalised by ``leader_force_limit`` / ``leader_moment_limit`` (64 N / 8 N m for
    CoopManip-v0, 16 N / 2 N m for the short-task variants). Values outside [-1, 1] are clipped;
    NaN, inf or a wrong shape raise ValueError. The wrench is held for ``control_substeps`` physics
    steps (default 12: 20 Hz over 240 Hz physics).

    ## Observation space

    ``Box(low, high, (36,), float64)``, :data:`coopenv.control.LEADER_LAYOUT`, bounded where the
    quantity has a bound (:data:`coopenv.control.observation.FIELD_BOUNDS`: time, angles,
    funnel width, robustness), infinite elsewhere (positions and twists, which the model does not
    bound):

    OBSERVATION_TABLE

    ## Rewards

    The task's STL robustness through the online monitor (:mod:`coopenv.stl.monitor`): ``dense``
    (default) gives Phi_k - Phi_{k-1} with Phi_k the robustness if the sample of step k were held,
    so an episode's return is Phi_end - Phi_0; ``sparse`` gives Phi_end at the last step;
    ``windowed`` (formulas of the paper's fragment) rewards each F / G window's best so far as it
    closes, so the return is still the final robustness less a start value; ``smooth`` and
    ``cumulative`` pay the same differences of the formula's smooth (log-sum-exp) or cumulative
    value (:mod:`coopenv.stl.semantics`), for comparing reward semantics. ``target_potential``
    adds potential-based shaping toward the active funnel target that keeps the robustness's
    maximiser (:mod:`coopenv.stl.shaping`). A step that ends the episode by a failure subtracts
    ``failure_penalty`` (default 1).

    ## Starting state

    The slab at the task's start (0, 0, 0.4 m by default), each robot's configuration solved so
    its end-effector sits at its grasp; ``randomization`` draws the mass, start position, yaw and
    grasp radius from the reset seed.

    ## Episode end

    Terminates when the object drops or leaves its height band, a grasp tears, the pitch nears the
    J_or singularity or the physics fails (``info["termination"]``, a code:
    :func:`coopenv.envs.termination_reason` gives its name, one of
    :data:`coopenv.envs.TERMINATION_REASONS`); truncates at the task's horizon (350 s for the
    paper, ~15-30 s for reach and sequence).

    ## Info

    Numbers only, the same keys at reset and at every step (:mod:`coopenv.envs.info`): INFO_KEYS
    (time, termination code, robustness, the step's ``cost``: hard constraints broken, a torn
    grasp) and ``mass_estimates``; ``episode.follower_signals()`` gives the load shares and the
    internal force. The task's text is ``env.unwrapped.episode.task.text``.

    ## Arguments

    ``gymnasium.make("CoopManip-v1", **kwargs)`` (or ``-v0``, below) with the fields of :class:`~coopenv.envs.EnvConfig`
    as keywords (``task``, ``task_seed``, ``reward_mode``, ``object_mass``, ``n_followers``,
    ``control_substeps``, the force and moment limits, ``margin``, ``randomization``,
    ``termination``, ``world``, ``actuation``, ``failure_penalty``), or ``config=EnvConfig(...)``;
    ``render_mode`` (``"rgb_array"`` or ``"human"``); ``follower_config`` (the followers' gains;
    default the ``follower_law``'s).
    Variants: ``CoopManipReach-v0``, ``CoopManipSequence-v0`` (both with the paper's follower law),
    ``CoopManipLift-v1``, ``CoopManipReachSparse-v0``, and beyond the paper's fragment
    ``CoopManipAvoid-v0`` (an obstacle), ``CoopManipEither-v0`` (a choice of two targets),
    ``CoopManipUntil-v0`` (a corridor until the target), ``CoopManipMix-v0`` (one of reach,
    sequence, avoid, either and until per reset), ``CoopManipPatrol-v0``, ``CoopManipSlalom-v0``,
    ``CoopManipNarrow-v0`` (no PPC plan by design) and ``CoopManipDwell-v0``; the task families
    ``paper``, ``reach``, ``sequence``, ``lift``, ``avoid``, ``either``, ``until``, ``mix``,
    ``patrol``, ``slalom``, ``narrow`` and ``dwell``
    (:func:`coopenv.stl.make_task`) or any STL formula as ``task``. The PPC baseline runs on the
    funnels :mod:`coopenv.stl.planning` compiles (``episode.plan``); a formula it cannot compile
    soundly has none (``episode.schedule_error`` says why).

    ## Version history

    Each id's entries are :data:`coopenv.registration.VERSION_HISTORY` (docs/environments.md,
    "Versions"); an id's suffix goes up whenever its dynamics, rewards or defaults change.

    * v0 (all ids): the first versions. ``CoopManip-v0`` changed its followers' default law twice
      under the same id, before the rule above: the paper's law (2026-12-12), the fixed projection
      (2026-12-13), the settling band (2026-12-16); ``CoopManipLift-v0`` the last of these.
      ``follower_law`` selects any of them. Both are kept with the band of release 0.2
      (``follower_law="band_v02"``).
    * v1 (``CoopManip-v1``, ``CoopManipLift-v1``, 2026-12-19): the band that neither ratchets over
      lift-and-hold cycles nor learns a push in its learning window as weight
      (:class:`~coopenv.control.FollowerConfig`); task, rewards and leader limits as v0.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        config: EnvConfig | None = None,
        follower_config: FollowerConfig | None = None,
        **kwargs,
    ):
        config, self.metadata = resolve_config(config, kwargs, render_mode, self.metadata)
        if config.n_leaders != 1:
            raise ValueError(f"CoopManipEnv has one learned leader, got n_leaders={config.n_leaders}")
        if "leader" in config.baseline_roles:
            raise ValueError("baseline_roles: CoopManip-v0's leader is the learner; use the ParallelEnv for that")
        if config.release.probability > 0:
            raise ValueError(f"release.probability={config.release.probability}: release phases idle the leader, "
                             "which is CoopManip-v0's learner; they are the ParallelEnv's (followers as agents)")
        if config.leader_role.weight > 0:
            raise ValueError(f"leader_role.weight={config.leader_role.weight}: the leader's cost is the ParallelEnv's "
                             "(leader agents beside follower agents); CoopManip-v0's reward is the task's alone")
        if config.leader_action != "wrench":
            raise ValueError(f"leader_action={config.leader_action!r}: CoopManip-v0's leader acts with its wrench; "
                             "a force-only leader is the ParallelEnv's")
        if config.leader_start_delay > 0:
            raise ValueError(f"leader_start_delay={config.leader_start_delay}: it holds leader agents of the "
                             "ParallelEnv; CoopManip-v0's learner acts from the first step")
        self.config = config
        self.render_mode = render_mode
        self.follower_config = follower_config or config.follower_config()
        low, high = LEADER_LAYOUT.bounds(noisy_angles=config.perturbation.obs_noise_angle > 0)
        if config.predicate_features:
            block_low, block_high = predicate_block_bounds(config.predicate_features)
            low, high = np.concatenate((low, block_low)), np.concatenate((high, block_high))
        self._dtype = np.dtype(config.observation_dtype)
        self.observation_space = spaces.Box(low.astype(self._dtype), high.astype(self._dtype), dtype=self._dtype)
        self.action_space = spaces.Box(-1.0, 1.0, (6,), np.float64)
        self._episode: Episode | None = None
        self._followers = []
        self._over = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._next_episode(self.config, self.np_random)
        self._followers = [make_follower(self.follower_config) for _ in range(self.config.n_followers)]
        self._episode.sim.attach_followers(self._followers)
        self._action_delay = self._episode.action_delay(np.zeros(6))
        self._over = False
        return self._observation(), self._info()

    def step(self, action):
        if self._episode is None:
            raise RuntimeError("call reset() before step() (the environment is new or closed)")
        if self._over:
            raise RuntimeError("the episode is over (terminated or truncated): call reset() before step()")
        ep = self._episode
        u_leader = self._action_delay(action_to_wrench(action, ep.leader_limits, "leader_0"))
        ep.rollout(u_leader)
        reward, terminated, truncated, _ = ep.finish_step()
        self._over = terminated or truncated
        info = self._info()
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> np.ndarray:
        """The leader's observation in the configured dtype (``observation_dtype``)."""
        return self._episode.observation(self.config.n_followers).astype(self._dtype, copy=False)

    def _info(self) -> dict:
        """The step's info (:mod:`coopenv.envs.info`: INFO_KEYS and ESTIMATE_INFO_KEYS; the follower
        signals, TEAM_INFO_KEYS, are the ParallelEnv's: 45 us a step, 2 % of this env's)."""
        return self._episode.info(estimates=True)

    def render(self):
        if self._episode is None:
            return None
        if self.render_mode == "rgb_array":
            return self._episode.render_rgb()
        if self.render_mode == "human":  # the GUI shows itself: add the task's markers
            self._episode.show_task()
        return None

    def close(self):
        self._close_episode()

    @property
    def followers(self) -> list:
        """The followers the env runs inside (their ``m_hat`` and ``set_point``), this episode's."""
        return list(self._followers)

    @property
    def episode(self) -> Episode:
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode


def baseline_leader(env: gym.Env, leader_config=None, plan=None) -> BaselineAgent:
    """The PPC leader for a reset CoopManip env (unwrapped automatically): ``policy(obs)`` gives a
    normalised action. Call again after each reset. ``plan``: another :class:`~coopenv.stl.Plan`
    than the episode's (say, the task planned as if there were no obstacle, as a contrast).
    ValueError, with the compiler's reason, for a task with no sound plan."""
    base = env.unwrapped
    ep = base.episode
    if plan is not None:
        schedule, tracking = plan.schedule, plan.via_points > 0
    else:
        schedule, tracking = ep.schedule, ep.leader_tracking
    if schedule is None:
        raise ValueError(f"no PPC baseline for the task {ep.task.text!r}: {ep.schedule_error}")
    leader = make_leader(schedule, leader_config, ep.uses_paper_funnels, ep.leader_limits, tracking)
    return BaselineAgent(leader, ep.leader_limits, obs_size=LEADER_LAYOUT.size)


class ReplanningLeader:
    """The PPC leader of :func:`baseline_leader` that plans again (:func:`coopenv.stl.compile_plan`
    with ``start_time``) from wherever the object is once it has left its plan's funnel: the
    position error beyond ``off_plan`` x gamma(t) on an axis (1.0: outside the funnel, where PPC's
    guarantee no longer holds) on the way to a goal. Inside the funnel it is PPC itself; outside,
    its action is the one of PPC planning from that state (a disjunction's branch chosen again
    from there), not a correction back to a plan made for somewhere else. Nothing is planned
    again in a goal's own funnel (a plan from there would ask the object to converge in what is
    left of the window, at any cost; only the episode's own plan of the fragment, one funnel a
    goal from t = 0, is left from inside one), nor within ``min_lead`` seconds of the next goal's
    deadline (default 0: a late clone's states are then labelled with the old plan's catch-up,
    which cost DAgger on avoid). The goals are those of the current plan's branch.

    An expert to label a learner's states with (DAgger): the first plan commits to one side of an
    obstacle and to one branch at t = 0, and its action elsewhere points back to its own plan,
    through the obstacle if need be; planned again, it goes round the side the object is on.
    Where no plan can start (inside a goal's window, too near an obstacle, too little time left)
    the last plan is kept; the held orientation (eq. (16)'s eta_d) carries over. Every re-plan is
    given the trajectory so far (the object's position at each call, at the control rate the
    robustness is sampled at), so it keeps the formula's past: a branch whose earlier goal was
    never visited, or whose obstacle was entered, is not taken again.

    ``policy(obs)`` gives a normalised action, as :func:`baseline_leader`'s. Make one after each
    reset; :attr:`replans` counts the plans adopted."""

    def __init__(self, env: gym.Env, off_plan: float = 1.0, min_lead: float = 0.0, leader_config=None):
        check_number("off_plan", off_plan, low=0.0, low_open=True)
        check_number("min_lead", min_lead, low=0.0)
        self.env, self.leader_config = env, leader_config
        self.off_plan, self.min_lead = float(off_plan), float(min_lead)
        ep = env.unwrapped.episode
        self.schedule = ep.schedule
        self.via_points = ep.plan.via_points if ep.plan is not None else 0
        self.goals = ep.plan.goals if ep.plan is not None else ()  # the current plan's (its branch's)
        self.agent = baseline_leader(env, leader_config)
        self.replans = 0
        #: the object's positions at each call, from the first: the past a re-plan must keep
        self._times: list[float] = []
        self._positions: list[np.ndarray] = []

    def _may_replan(self, t: float, target: np.ndarray) -> bool:
        goals = self.goals
        ahead = [g[0] for g in goals if g[0] > t]
        if not ahead or min(ahead) - t < self.min_lead:
            return False
        # in a goal's funnel only while on the episode's own plan of the fragment (one funnel a goal)
        in_goal_funnel = any(np.allclose(target, g[2]) for g in goals)
        return not (in_goal_funnel and (self.replans > 0 or self.via_points > 0))

    def _replan(self, ep: Episode, p: np.ndarray, t: float) -> None:
        try:
            history = (np.asarray(self._times), np.asarray(self._positions))
            plan = compile_plan(ep.task.formula, p, ep.plan_config(), start_time=t, history=history)
        except FragmentError:
            return
        held = self.agent.policy.state[:4].copy()
        self.agent = baseline_leader(self.env, self.leader_config, plan=plan)
        self.agent.policy.state[:4] = held
        self.schedule, self.via_points, self.goals = plan.schedule, plan.via_points, plan.goals
        self.replans += 1

    def act(self, obs) -> np.ndarray:
        ep = self.env.unwrapped.episode
        t, p = ep.sim.time, ep.sim.scene.payload.state.p
        self._times.append(t)
        self._positions.append(p.copy())
        target = self.schedule.target(t)
        off = np.max(np.abs(p - target)) > self.off_plan * self.schedule.gamma(t)
        if t > 0.0 and off and self._may_replan(t, target):
            self._replan(ep, p, t)
        return self.agent(obs)

    __call__ = act

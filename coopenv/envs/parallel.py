"""PettingZoo ParallelEnv: every robot an agent (``follower_0``.., ``leader_0``..).

| | |
|---|---|
| import | ``coopenv.parallel_env(...)``, ``coopenv.env(...)`` (AEC) |
| actions | continuous |
| parallel API | yes |
| agents | ``follower_0`` .. ``follower_{N_f-1}``, ``leader_0`` .. ``leader_{N_l-1}`` (default 2 + 1) |
| action shape | (6,) for every agent |
| action values | [-1, 1]: the end-effector wrench / the agent's force and moment limits |
| observation shape | (28,) followers (FOLLOWER_LAYOUT), (36,) leaders (LEADER_LAYOUT) |
| observation values | float64, bounded where the quantity is (FIELD_BOUNDS: time, angles, funnel width, robustness) |
| state shape | (1 + 12 + 16 N + 8,): time, object pose and twist, every robot's q and qd, the task features |

A leader's action is its end-effector wrench normalised to [-1, 1]^6 (force components scaled by
its force limit, moments by its moment limit; values outside are clipped to the space), held for
``control_substeps`` physics steps. A follower's action (``follower_action``) is by default a
*residual*: a wrench (over ``residual_force_limit`` / ``residual_moment_limit``) added to the
paper's law (12)-(14), which runs inside the env at every physics step, so the zero action is the
paper's follower at 240 Hz; ``follower_action="damping"`` makes it a variable impedance on the
same law (the damping K_v of (14) scaled by ``damping_range ** a``: passive whatever the policy
does); ``follower_action="wrench"`` makes it the raw held wrench.
``baseline_roles`` (``"follower"``, ``"leader"``) drives whole roles by the paper's controllers
inside the env (the PPC leader compiled, at every physics step); their robots are not agents.
Rewards are the STL team reward (every agent gets it); observations follow
:data:`coopenv.control.FOLLOWER_LAYOUT` and, for leaders, :data:`coopenv.control.LEADER_LAYOUT`.
``state()`` is a global state for centralised critics. Episodes terminate when the team loses
the object, a grasp breaks, the orientation nears the J_or singularity or the physics fails
(``info["termination"]``, a code: :func:`coopenv.envs.termination_reason` names it), and
truncate at the task's horizon. Infos hold numbers only, the same keys at reset and at every step
(:mod:`coopenv.envs.info`); every agent's info carries the step's ``cost`` (hard constraints broken).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from ..control import FollowerConfig
from ..control.observation import FOLLOWER_LAYOUT, LEADER_LAYOUT
from .common import BaselineAgent, action_to_wrench, make_follower, make_leader
from .config import EnvConfig
from .episode import Episode
from .scaffold import EpisodeOwner, resolve_config, with_observation_table

__all__ = ["CoopManipParallelEnv", "parallel_env", "env", "baseline_policies"]


@with_observation_table
class CoopManipParallelEnv(EpisodeOwner, ParallelEnv):
    """## Description

    Every robot of the paper's team is an agent: followers and leaders alike send their
    end-effector wrench; the team shares one reward, the task's STL robustness. The paper's
    controllers are available as agents' policies (:func:`baseline_policies`).

    ## Action space

    For every agent ``Box(-1, 1, (6,), float64)``, clipped to the space; NaN, inf or a wrong shape
    raise ValueError naming the agent. Leaders: the end-effector wrench [force; moment] (world
    frame) over ``leader_force_limit`` / ``leader_moment_limit`` (default 64 N / 8 N m), held for
    ``control_substeps`` physics steps (default 12), and held at zero before ``leader_start_delay``
    (default 0 s); with ``leader_action="force"``, ``Box(-1, 1, (3,))``: the force alone, the
    moment held at zero. Followers, with ``follower_action="residual"`` (default): a wrench over
    ``residual_force_limit`` / ``residual_moment_limit`` (4 N / 0.5 N m) added to the paper's law,
    which runs at every physics step (zero: the paper's follower); with ``"damping"``: the law's
    damping K_v scaled entry by entry by ``damping_range ** a`` (default 4: K_v / 4 to 4 K_v; zero:
    the paper's follower); with ``"wrench"``: the raw wrench over ``follower_force_limit`` /
    ``follower_moment_limit`` (16 N / 2 N m), held like the leaders'. Roles in ``baseline_roles``
    are driven inside, not agents.

    ## Observation space

    ``Box(low, high, (28,))`` for followers (the first 28 rows below, FOLLOWER_LAYOUT) and
    ``Box(low, high, (36,))`` for leaders (LEADER_LAYOUT), bounded where the quantity has a bound
    (:data:`coopenv.control.observation.FIELD_BOUNDS`), infinite elsewhere:

    OBSERVATION_TABLE

    ``state()`` (``state_space``) is a global state for centralised critics.

    ## Rewards

    Every agent gets the team reward: the STL robustness, ``dense``, ``sparse``, ``windowed``,
    ``smooth`` or ``cumulative``
    (with the optional ``target_potential`` shaping), less ``failure_penalty`` on a step that ends
    the episode by a failure (see :class:`CoopManipEnv`); follower agents less their role term
    (``follower_role``, off by default), leader agents less their cost (``leader_role``: effort,
    squeeze, the force held at the handover, the object's tilt, motion left for the release; off by
    default). The task: a family (``paper``, ``reach``, ``sequence``, ``lift``, ``avoid``,
    ``either``, ``until``, ``mix``, ``patrol``, ``slalom``, ``narrow``, ``dwell``) or any STL formula.

    ## Starting state, episode end

    As :class:`~coopenv.envs.CoopManipEnv`: terminations (drop, torn grasp, orientation singularity,
    physics failure) in ``infos[agent]["termination"]`` (a code; ``termination_reason(info)``
    names it), truncation at the task's horizon; all agents end together.

    ## Info

    Numbers only, the same keys at reset and at every step, the same dict for every agent
    (:mod:`coopenv.envs.info`): INFO_KEYS (with ``cost``, the hard constraints broken at the
    step), TEAM_INFO_KEYS with followers, ESTIMATE_INFO_KEYS where the followers' law runs inside.

    ## Arguments

    ``coopenv.parallel_env(render_mode=None, **kwargs)`` with the fields of
    :class:`~coopenv.envs.EnvConfig` as keywords, or ``config=EnvConfig(...)``;
    ``follower_config`` (the gains of the law that runs inside).

    ## Version history

    * v0: the first version (the settling band the followers' default law since 2026-12-16, as
      ``CoopManip-v0``'s); from 0.2.0 on a change of the defaults, dynamics or rewards comes with a
      new version of this env, recorded here.
    * v1 (0.3.0, 2026-12-19): the followers of ``CoopManip-v1`` (the band's centre holds while the
      object is at rest; the learning window runs (13) as written and starts again on an estimate
      at or below zero). ``follower_law="band_v02"`` gives v0's followers, bit for bit.
    """

    metadata = {
        "name": "coopmanip_v1",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 20,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        config: EnvConfig | None = None,
        follower_config: FollowerConfig | None = None,
        **kwargs,
    ):
        config, self.metadata = resolve_config(config, kwargs, render_mode, self.metadata)
        self.config = config
        self.follower_config = follower_config or config.follower_config()
        self.render_mode = render_mode
        robots = [f"follower_{i}" for i in range(config.n_followers)] + [f"leader_{i}" for i in range(config.n_leaders)]
        if "leader" in config.baseline_roles and config.n_leaders != 1:
            raise ValueError(f"baseline_roles: the PPC baseline drives one leader, got n_leaders={config.n_leaders}")
        if "leader" in config.baseline_roles and config.n_followers and config.follower_action == "wrench":
            # the team loop runs the PPC leader on the robot after the followers whose law it runs
            raise ValueError("baseline_roles=('leader',) needs the followers' law inside: follower_action='residual' "
                             f"or 'damping', got {config.follower_action!r}")
        if config.predicate_features:
            raise ValueError(f"predicate_features={config.predicate_features}: the ParallelEnv's leaders observe "
                             "LEADER_LAYOUT only; the formula-generic block is CoopManip-v0's (use 0 here)")
        self._index = {a: i for i, a in enumerate(robots)}
        self.possible_agents = [a for a in robots if a.split("_")[0] not in config.baseline_roles]
        if not self.possible_agents:
            raise ValueError(f"baseline_roles={config.baseline_roles!r} leaves no agent to act")
        self.agents: list[str] = []
        #: the followers' law runs inside (residual or damping actions, or followers as baselines)
        self._laws_inside = config.n_followers > 0 and (
            config.follower_action != "wrench" or "follower" in config.baseline_roles
        )
        #: follower agents act on the law's damping (variable impedance) instead of adding a residual
        self._damping_actions = config.follower_action == "damping" and "follower" not in config.baseline_roles
        self._nominal_damping = np.broadcast_to(np.asarray(self.follower_config.damping, dtype=float), (6,)).copy()
        self._follower_agents = [a for a in self.possible_agents if a.startswith("follower")]
        self._leader_agents = [a for a in self.possible_agents if a.startswith("leader")]
        self._inside_leader = None
        self._residual_limits = np.array([config.residual_force_limit] * 3 + [config.residual_moment_limit] * 3)
        self._episode: Episode | None = None
        self._np_random, _ = seeding.np_random(None)
        self._dtype = np.dtype(config.observation_dtype)
        self.state_space = spaces.Box(*(b.astype(self._dtype) for b in state_bounds(len(robots))), dtype=self._dtype)
        def layout(agent):
            return LEADER_LAYOUT if agent.startswith("leader") else FOLLOWER_LAYOUT

        noisy_angles = config.perturbation.obs_noise_angle > 0
        self.observation_spaces = {
            a: spaces.Box(*(b.astype(self._dtype) for b in layout(a).bounds(noisy_angles)), dtype=self._dtype)
            for a in self.possible_agents
        }
        #: leader agents act with a force alone (leader_action="force"): 3 entries, the moment held at zero
        self._leader_force_only = config.leader_action == "force"
        self.action_spaces = {a: spaces.Box(-1.0, 1.0, (self._action_size(a),), np.float64)
                              for a in self.possible_agents}

    # ---------------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def _action_size(self, agent: str) -> int:
        return 3 if self._leader_force_only and agent.startswith("leader") else 6

    def _wrench(self, agent: str, action) -> np.ndarray:
        """An agent's action (checked: shape, NaN) as the wrench its robot applies (6 entries)."""
        size = self._action_size(agent)
        wrench = action_to_wrench(action, self._limits(agent)[:size], agent, size)
        return wrench if size == 6 else np.concatenate([wrench, np.zeros(6 - size)])

    def _limits(self, agent: str) -> np.ndarray:
        ep = self._episode
        if agent.startswith("leader"):
            return ep.leader_limits
        if self._laws_inside:
            return self._residual_limits
        return ep.follower_limits

    # ---------------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        ep = self._next_episode(self.config, self._np_random)
        cfg = self.config
        if self._laws_inside:
            ep.sim.attach_followers([make_follower(self.follower_config) for _ in range(cfg.n_followers)])
        self._inside_leader = None
        if "leader" in cfg.baseline_roles:
            self._inside_leader = make_leader(ep.schedule, None, ep.uses_paper_funnels, ep.leader_limits,
                                              ep.leader_tracking, ep.schedule_error)
        self.agents = self.possible_agents[:]
        self._action_delay = ep.action_delay({a: np.zeros(self._action_size(a)) for a in self.agents})
        obs = {a: self._observation(a) for a in self.agents}
        info = self._info()
        return obs, {a: dict(info) for a in self.agents}

    def step(self, actions: dict):
        if self._episode is None or not self.agents:
            raise RuntimeError("call reset() before step() (the episode is over)")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise ValueError(f"actions for agents that are not alive: {unknown} (alive: {self.agents})")
        ep = self._episode
        sim = ep.sim
        cfg = self.config
        if cfg.perturbation.action_delay:  # a bad action is refused when given, not when applied
            for a in self.agents:
                action_to_wrench(actions[a], 1.0, a, self._action_size(a))
            actions = self._action_delay(dict(actions))
        idle = ep.leader_idle  # a release phase: the leaders hold zero, whoever drives them
        inside_leader = None if idle else self._inside_leader
        if self._damping_actions:
            sim.set_follower_damping(np.array([self.damping(actions[a], a) for a in self._follower_agents]))
            held = self._leader_agents
        elif self._laws_inside:
            residuals = np.zeros((cfg.n_followers, 6))
            for a in self._follower_agents:
                residuals[self._index[a]] = action_to_wrench(actions[a], self._residual_limits, a)
            sim.set_follower_residuals(residuals)
            held = self._leader_agents  # an inside PPC leader is not an agent
        else:
            held = self.agents
        wrenches = [self._wrench(a, actions[a]) for a in held]  # checked even when idle
        if sim.time < cfg.leader_start_delay:  # leader agents wait while the followers learn the weight
            wrenches = [np.zeros(6) if a.startswith("leader") else w for a, w in zip(held, wrenches)]
        leader_force = None  # the force each leader agent applied (N): for its cost
        if cfg.leader_role.weight > 0:
            leader_force = {a: 0.0 if idle else float(np.linalg.norm(w[:3]))
                            for a, w in zip(held, wrenches) if a.startswith("leader")}
            handing_over = ep.in_final_seconds(cfg.leader_role.handover_seconds)
        if idle:  # every leader robot (an inside PPC leader's too) holds zero
            wrenches = [w for a, w in zip(held, wrenches) if not a.startswith("leader")]
            wrenches += [np.zeros(6)] * cfg.n_leaders
        ep.rollout(np.array(wrenches).reshape(-1, 6), leader=inside_leader)
        reward, terminated, truncated, _ = ep.finish_step()
        signals = ep.follower_signals() if cfg.n_followers and ep.termination_reason != "physics_failed" else None
        info = self._info(signals)
        agents = self.agents
        obs = {a: self._observation(a) for a in agents}
        rewards = {a: reward for a in agents}
        if signals is not None:
            if cfg.follower_role.weight > 0:
                for a in self._follower_agents:
                    rewards[a] = reward - cfg.follower_role.cost(signals, self._index[a], idle, cfg.control_dt)
            if cfg.leader_role.weight > 0:
                roll, pitch = sim.scene.payload.state.eta[:2]
                tilt = math.hypot(roll, pitch)
                for a in self._leader_agents:
                    rewards[a] = reward - cfg.leader_role.cost(signals, leader_force[a], cfg.leader_force_limit,
                                                               idle, handing_over, tilt, cfg.control_dt)
        terms = {a: terminated for a in agents}
        truncs = {a: truncated for a in agents}
        infos = {a: {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in info.items()} for a in agents}
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terms, truncs, infos

    def _observation(self, agent: str) -> np.ndarray:
        """``agent``'s observation in the configured dtype (``observation_dtype``)."""
        return self._episode.observation(self._index[agent]).astype(self._dtype, copy=False)

    def _info(self, signals=None) -> dict:
        """The step's info (:mod:`coopenv.envs.info`): INFO_KEYS, TEAM_INFO_KEYS with followers
        (``signals``: this step's, when the step has them already), ESTIMATE_INFO_KEYS where the
        followers' law runs inside."""
        return self._episode.info(followers=True, estimates=self._laws_inside, signals=signals)

    def state(self) -> np.ndarray:
        if self._episode is None:
            raise RuntimeError("call reset() before state()")
        return self._episode.state().astype(self._dtype, copy=False)

    def render(self, mode: str | None = None):
        """The frame for ``render_mode`` (``rgb_array``: an RGB array; ``human``: the GUI shows
        itself). ``mode``, if given, must be the env's own render_mode (RLlib's wrapper passes it)."""
        if mode is not None and mode != self.render_mode:
            raise ValueError(f"mode: this env renders as render_mode={self.render_mode!r}, got {mode!r}")
        if self.render_mode is None or self._episode is None:
            return None
        if self.render_mode == "rgb_array":
            return self._episode.render_rgb()
        self._episode.show_task()  # the GUI shows itself, with the task's markers
        return None

    def close(self):
        self._close_episode()
        self.agents = []

    # ---------------------------------------------------------------------- extras
    @property
    def follower_laws_inside(self) -> bool:
        """Whether the paper's follower law runs inside the env (residual actions, or the
        followers as a baseline role)."""
        return self._laws_inside

    def damping(self, action, agent: str = "follower") -> np.ndarray:
        """The damping K_v (6 diagonal entries) a follower's action means under
        ``follower_action="damping"``: the law's K_v times ``damping_range ** a``, a clipped to
        [-1, 1] (a wrong shape or NaN raises ValueError naming the agent)."""
        exponent = action_to_wrench(action, 1.0, agent)  # checked and clipped as every action
        return self._nominal_damping * self.config.damping_range ** exponent

    @property
    def residual_limits(self) -> np.ndarray:
        """The residual wrench an action of 1 means for a follower (force x3, moment x3; a copy)."""
        return self._residual_limits.copy()

    def robot_index(self, agent: str) -> int:
        """The row of ``agent``'s robot in the team (followers first, then leaders)."""
        return self._index[agent]

    @property
    def episode(self) -> Episode:
        """The running episode (task, schedule, simulation)."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode




def state_bounds(n_robots: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of :meth:`Episode.state` for ``n_robots`` robots: the time from 0, the object's
    roll-pitch-yaw (the true ones), the leader's task features as its observation bounds them;
    positions, twists and joint states unbounded."""
    low, high = FOLLOWER_LAYOUT.bounds()
    parts_low = [[0.0], np.full(3, -np.inf), low[FOLLOWER_LAYOUT.slice("eta_o")], np.full(6, -np.inf),
                 np.full(16 * n_robots, -np.inf)]
    parts_high = [[np.inf], np.full(3, np.inf), high[FOLLOWER_LAYOUT.slice("eta_o")], np.full(6, np.inf),
                  np.full(16 * n_robots, np.inf)]
    task_low, task_high = LEADER_LAYOUT.bounds()
    tail = slice(FOLLOWER_LAYOUT.size, LEADER_LAYOUT.size)
    return np.concatenate(parts_low + [task_low[tail]]), np.concatenate(parts_high + [task_high[tail]])


def parallel_env(render_mode: str | None = None, **kwargs) -> CoopManipParallelEnv:
    """The PettingZoo ParallelEnv (keyword arguments: the fields of :class:`EnvConfig`, and
    ``follower_config`` for the law that runs inside)."""
    return CoopManipParallelEnv(render_mode=render_mode, **kwargs)


def env(render_mode: str | None = None, **kwargs):
    """The AEC version, through PettingZoo's converter, with its order-enforcing wrapper."""
    aec = parallel_to_aec(parallel_env(render_mode=render_mode, **kwargs))
    return wrappers.OrderEnforcingWrapper(aec)


def baseline_policies(penv: CoopManipParallelEnv, follower_config=None, leader_config=None) -> dict:
    """The paper's controllers for every agent of a reset ParallelEnv: ``{agent: policy}`` where
    ``policy(obs)`` returns a normalised action. Call again after each reset (the leader's funnels
    follow the episode's task). Under ``leader_action="force"`` a leader agent's is the PPC's
    force part, its moment (22) dropped."""
    ep = penv.episode
    out = {}
    for a in penv.possible_agents:
        if a.startswith("leader"):
            leader = make_leader(ep.schedule, leader_config, ep.uses_paper_funnels, ep.leader_limits,
                                 ep.leader_tracking, ep.schedule_error)
            out[a] = BaselineAgent(leader, ep.leader_limits, force_only=penv.config.leader_action == "force")
        elif penv.follower_laws_inside:
            if follower_config is not None:
                raise ValueError("follower_config: with residual or damping actions the law runs inside the env; "
                                 "give it to parallel_env(follower_config=...)")
            out[a] = zero_residual
        else:
            out[a] = BaselineAgent(make_follower(follower_config), ep.follower_limits)
    return out


def zero_residual(obs) -> np.ndarray:
    """A follower agent's baseline when the law runs inside: the zero action (no residual added
    to the paper's law; under damping actions, the law's own K_v)."""
    return np.zeros(6)

"""Wrappers for learning: the leader's observation recast relative to its active target, or as
the formula-generic predicate block.

``TargetRelativeObservation(env)`` turns CoopManip-v0's 36-entry observation (absolute positions,
which a network must learn to subtract) into 17 float32 features of the active funnel segment, and
gives the env float32 spaces (what SB3's networks use). The wrapped env's dynamics, rewards and
episode ends are unchanged; the features are functions of the observation alone, so a policy
trained on them is still observation in, wrench out.

| index | feature | meaning |
|---|---|---|
| 0-2 | ``p_o - target`` | the object's position error to the active target (m) |
| 3-5 | ``v_o`` linear | its rate (m/s) |
| 6-8 | ``omega_o`` | the object's angular velocity (rad/s) |
| 9-11 | ``eta_o`` | roll, pitch, yaw (rad) |
| 12 | ``time_to_deadline`` | s until the active segment ends, divided by 10 |
| 13 | ``gamma`` | the active funnel half-width (m) |
| 14-15 | ``robustness_interval`` | the online monitor's [lower, upper] (clipped to +-10) |
| 16 | ``robustness_hold`` | robustness if the last sample were held |

A predicate block after LEADER_LAYOUT (``predicate_features`` > 0) is not read by it.

``PredicateObservation(env)`` (``"predicates"``), for envs with ``predicate_features`` > 0 (the
avoid, either, until and mix variants): no funnel target at all, only what any formula gives,
float32:

| index | feature | meaning |
|---|---|---|
| 0-5 | ``v_o`` | the object's twist |
| 6-8 | ``eta_o`` | roll, pitch, yaw (rad) |
| 9-10 | ``robustness_interval`` | the online monitor's [lower, upper] (clipped to +-10) |
| 11 | ``robustness_hold`` | robustness if the last sample were held |
| 12- | the predicate block | per row (:data:`coopenv.stl.features.PREDICATE_FIELDS`): mask, margin, |
| | | gradient, time to open and to close (/ 10), kind, role, signal |
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..control.observation import LEADER_LAYOUT
from ..stl.features import PREDICATE_SIZE, PREDICATE_SLICES

__all__ = ["TargetRelativeObservation", "PredicateObservation", "HorizonIsTerminal", "LeaderFeatures", "WRAPPERS",
           "SafetyGymnasiumStep", "CostPenalty"]

_L = LEADER_LAYOUT

_TIMES = [PREDICATE_SLICES["time_to_open"].start, PREDICATE_SLICES["time_to_close"].start]
# the LEADER_LAYOUT fields the features read, looked up once (features() runs at every env step)
_P_O, _TARGET, _V_O, _ETA_O = _L.slice("p_o"), _L.slice("target"), _L.slice("v_o"), _L.slice("eta_o")
_DEADLINE, _GAMMA = _L.slice("time_to_deadline").start, _L.slice("gamma").start
_INTERVAL, _HOLD = _L.slice("robustness_interval"), _L.slice("robustness_hold").start


class _FeatureObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A wrapper whose observation is ``features(obs)`` of the env's, a function of the
    observation alone (how a saved policy applies it), with float32 actions passed on as float64."""

    @staticmethod
    def features(obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self.features(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(np.asarray(action, dtype=np.float64))
        return self.features(obs), reward, terminated, truncated, info


class TargetRelativeObservation(_FeatureObservation):
    """Target-relative float32 features for a CoopManip leader (see the module docstring)."""

    size = 17

    def __init__(self, env: gym.Env):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        shape = env.observation_space.shape
        if len(shape) != 1 or (shape[0] - _L.size) % PREDICATE_SIZE:
            raise ValueError(f"env: need a LEADER_LAYOUT observation space (and predicate rows), got "
                             f"{env.observation_space}")
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.size,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, env.action_space.shape, np.float32)

    @staticmethod
    def features(obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float64)
        out = np.empty(TargetRelativeObservation.size, dtype=np.float32)
        out[0:3] = o[_P_O] - o[_TARGET]
        out[3:9] = o[_V_O]
        out[9:12] = o[_ETA_O]
        out[12] = o[_DEADLINE] / 10.0
        out[13] = o[_GAMMA]
        out[14:16] = o[_INTERVAL]
        out[16] = o[_HOLD]
        return out


class PredicateObservation(_FeatureObservation):
    """Formula-generic float32 features: the object's motion, the monitor and the predicate block
    (see the module docstring); for envs with ``predicate_features`` > 0."""

    head = 12

    def __init__(self, env: gym.Env):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        shape = env.observation_space.shape
        rows = (shape[0] - _L.size) // PREDICATE_SIZE if len(shape) == 1 else 0
        if rows <= 0 or shape[0] != _L.size + rows * PREDICATE_SIZE:
            raise ValueError(f"env: PredicateObservation needs an env with predicate_features > 0, got the "
                             f"observation space {env.observation_space}")
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.head + rows * PREDICATE_SIZE,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, env.action_space.shape, np.float32)

    @staticmethod
    def features(obs: np.ndarray) -> np.ndarray:
        """The features of one observation (its rows from its length: a function of the
        observation alone, as a saved policy is applied)."""
        o = np.asarray(obs, dtype=np.float64)
        block = o[_L.size:].reshape(-1, PREDICATE_SIZE).copy()
        block[:, _TIMES] *= 0.1  # seconds to tens of seconds, as TargetRelativeObservation's deadline
        out = np.empty(PredicateObservation.head + block.size, dtype=np.float32)
        out[0:6] = o[_V_O]
        out[6:9] = o[_ETA_O]
        out[9:11] = o[_INTERVAL]
        out[11] = o[_HOLD]
        out[PredicateObservation.head:] = block.reshape(-1)
        return out


#: name -> wrapper, as training configs and run.json name them
WRAPPERS = {"target_relative": TargetRelativeObservation, "predicates": PredicateObservation}


class HorizonIsTerminal(gym.Wrapper):
    """Report the end at the formula's horizon (and at the end of a release phase) as a
    termination, not a truncation.

    The envs call that end a truncation, the Gymnasium reading of a time limit. For a learner it is
    terminal: the robustness is final and nothing after it is rewarded, and its observation carries
    the time left. The difference matters to a learner that bootstraps gamma V(s_T) at a truncation
    (SB3's PPO does) when the reward holds a potential-based shaping with its refund of -psi at the
    last step (:mod:`coopenv.stl.shaping`): V(s_T) is learnt from V(s_{T-1}), which holds that
    refund, so the refund is paid twice and ending far from the target pays. Dynamics, rewards and
    observations are unchanged; failures stay terminations."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if truncated and info.get("truncated_by_horizon"):
            terminated, truncated = True, False
        return obs, reward, terminated, truncated, info


class CostPenalty(gym.Wrapper):
    """The reward less ``multiplier`` times the step's cost (``info["cost"]``): the Lagrangian
    relaxation r - lambda c that a Lagrangian learner maximises, ``multiplier`` set from outside
    (:meth:`set_multiplier`), for a learner that takes its reward from the env (coopenv's own
    PPO-Lagrangian applies the penalty in the learner instead). The info keeps the unpenalised
    reward as ``reward_unpenalised``."""

    def __init__(self, env: gym.Env, multiplier: float = 0.0):
        super().__init__(env)
        self.set_multiplier(multiplier)

    def set_multiplier(self, multiplier: float) -> None:
        multiplier = float(multiplier)
        if not (np.isfinite(multiplier) and multiplier >= 0):
            raise ValueError(f"multiplier must be a finite number >= 0, got {multiplier!r}")
        self.multiplier = multiplier

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["reward_unpenalised"] = float(reward)
        return obs, float(reward) - self.multiplier * float(info["cost"]), terminated, truncated, info


class SafetyGymnasiumStep(gym.Wrapper):
    """Safety-Gymnasium's (and OmniSafe's) step: ``step(action)`` returns the six-tuple
    ``(obs, reward, cost, terminated, truncated, info)``, the cost ``info["cost"]`` (the task's hard
    constraints broken at the step and a torn grasp: :data:`coopenv.envs.info.INFO_KEYS`). Reset,
    spaces, dynamics and rewards are the env's. The six-tuple is not Gymnasium's five: put this
    wrapper outermost, after every Gymnasium wrapper."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "cost" not in info:
            raise KeyError("info['cost']: the wrapped env reports no cost (a coopenv env does; was it wrapped "
                           "inside a wrapper that drops infos?)")
        return obs, reward, float(info["cost"]), terminated, truncated, info


class LeaderFeatures:
    """A ParallelEnv whose leaders observe ``CHOICES[wrapper].features`` of their LEADER_LAYOUT
    observation (``"target_relative"``: the 17 features a CoopManip-v0 leader learns on), float32;
    followers' observations, rewards, infos and ``state()`` pass through unchanged. What RLlib's
    leaders train on (``leader_wrapper`` in train/configs/rllib_*.yml): a learned leader sees the
    same features whichever library trains it."""

    #: the wrappers whose features a ParallelEnv leader's observation has (not ``predicates``: the
    #: ParallelEnv's leaders observe no predicate block)
    CHOICES = {"target_relative": TargetRelativeObservation}

    def __init__(self, env, wrapper: str = "target_relative"):
        if wrapper not in self.CHOICES:
            raise ValueError(f"wrapper: expected one of {sorted(self.CHOICES)} for a ParallelEnv's leaders, "
                             f"got {wrapper!r}")
        self.env, self.wrapper = env, wrapper
        self.features = self.CHOICES[wrapper].features
        self._size = self.CHOICES[wrapper].size
        self.observation_spaces = {a: self._space(a) for a in env.possible_agents}

    def __getattr__(self, name):  # possible_agents, agents, action_space, state, render, metadata ...
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.env, name)

    @property
    def unwrapped(self):
        return self.env.unwrapped

    @staticmethod
    def _is_leader(agent: str) -> bool:
        return agent.startswith("leader")

    def _space(self, agent: str):
        if self._is_leader(agent):
            return spaces.Box(-np.inf, np.inf, (self._size,), np.float32)
        return self.env.observation_space(agent)

    def observation_space(self, agent: str):
        return self.observation_spaces[agent]

    def _map(self, obs: dict) -> dict:
        return {a: self.features(o) if self._is_leader(a) else o for a, o in obs.items()}

    def reset(self, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return self._map(obs), infos

    def step(self, actions: dict):
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        return self._map(obs), rewards, terminations, truncations, infos

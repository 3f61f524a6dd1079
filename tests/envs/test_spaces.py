"""Spaces as a library expects them: finite bounds where the quantity has one, every observation
inside them, float32 on request, max_episode_steps where the task fixes the horizon."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv
from coopenv.control.observation import FIELD_BOUNDS, LEADER_LAYOUT
from coopenv.envs import baseline_leader, baseline_policies
from coopenv.registration import MAX_EPISODE_STEPS, VARIANTS


@pytest.mark.parametrize("env_id", ["CoopManipReach-v0", "CoopManipAvoid-v0"])
def test_every_observation_lies_in_its_bounded_space(env_id):
    env = gym.make(env_id)
    space = env.observation_space
    assert np.isfinite(space.low).any() and np.isfinite(space.high).any()
    for name in FIELD_BOUNDS:  # each bounded field is bounded in the space
        lo, hi = space.low[LEADER_LAYOUT.slice(name)], space.high[LEADER_LAYOUT.slice(name)]
        assert np.all(np.isfinite(lo) | np.isfinite(hi)), name
    obs, _ = env.reset(seed=10002)
    policy = baseline_leader(env)
    for _ in range(40):
        assert space.contains(obs), obs[~((obs >= space.low) & (obs <= space.high))]
        obs, *_ = env.step(policy(obs))
    env.close()


def test_the_parallel_env_observations_and_state_lie_in_their_spaces_and_float32_is_offered():
    for dtype in (np.float64, np.float32):
        penv = coopenv.parallel_env(task="reach", observation_dtype=np.dtype(dtype).name)
        obs, _ = penv.reset(seed=1)
        policies = baseline_policies(penv)
        for _ in range(20):
            for a, o in obs.items():
                assert o.dtype == dtype and penv.observation_space(a).contains(o), a
            state = penv.state()
            assert state.dtype == dtype and penv.state_space.contains(state)
            obs, *_ = penv.step({a: policies[a](o) for a, o in obs.items()})
        penv.close()
    with pytest.raises(ValueError, match="observation_dtype"):
        coopenv.parallel_env(observation_dtype="float16")


def test_angle_noise_unbounds_the_angles():
    quiet = gym.make("CoopManipReach-v0").observation_space
    noisy = gym.make("CoopManipReach-v0", perturbation={"obs_noise_angle": 0.01}).observation_space
    eta = LEADER_LAYOUT.slice("eta_o")
    assert np.all(quiet.high[eta] <= np.pi) and np.all(np.isinf(noisy.high[eta]))


def test_max_episode_steps_is_the_paper_episode_and_the_families_have_none():
    assert set(MAX_EPISODE_STEPS) <= set(VARIANTS)
    env = gym.make("CoopManip-v1")
    assert env.spec.max_episode_steps == MAX_EPISODE_STEPS["CoopManip-v1"]
    env.reset(seed=0)
    assert env.unwrapped.episode.end_steps == env.spec.max_episode_steps  # the env's own horizon
    env.close()
    for env_id in VARIANTS:  # the families draw their horizon per task: no fixed limit
        if env_id not in MAX_EPISODE_STEPS:
            assert gym.spec(env_id).max_episode_steps is None

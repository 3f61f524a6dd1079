"""The worker pool (train/sampling.py): an SB3 VecEnv whose workers collect PPO's segments
themselves. Pendulum (a 200-step time limit) makes episode ends and their bootstrap cheap to reach;
one test runs the pool on the reach env."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from coopenv.lab.common import make_env_fn
from coopenv.lab.sampling import NumpyGaussianPolicy, ObsNormalizer, SegmentPPO, WorkerPool


def pendulum():
    from stable_baselines3.common.monitor import Monitor

    return Monitor(gym.make("Pendulum-v1"))


@pytest.fixture(scope="module")
def ppo_policy():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = PPO("MlpPolicy", DummyVecEnv([pendulum]), seed=3, device="cpu",
                policy_kwargs={"net_arch": [32, 32], "log_std_init": -0.5})
    return model.policy


@settings(max_examples=25, deadline=None)
@given(obs=arrays(np.float32, (4, 3), elements=st.floats(-5, 5, width=32)),
       shift=arrays(np.float32, (4, 1), elements=st.floats(-2, 2, width=32)))
def test_the_numpy_policy_is_the_torch_policy(ppo_policy, obs, shift):
    import torch as th

    policy = NumpyGaussianPolicy.from_sb3(ppo_policy)
    with th.no_grad():
        dist = ppo_policy.get_distribution(th.as_tensor(obs))
        mean = dist.distribution.mean.numpy()
        actions = mean + shift
        log_prob = dist.log_prob(th.as_tensor(actions)).numpy()
        value = ppo_policy.predict_values(th.as_tensor(obs)).numpy()[:, 0]
    np.testing.assert_allclose(policy.mean(obs), mean, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(policy.value(obs), value, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(policy.log_prob(actions, policy.mean(obs)), log_prob, rtol=1e-5, atol=1e-4)


def test_a_policy_the_numpy_forward_cannot_run_is_refused():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    discrete = PPO("MlpPolicy", DummyVecEnv([lambda: gym.make("CartPole-v1")]), device="cpu")
    with pytest.raises(TypeError, match="diagonal Gaussian"):
        NumpyGaussianPolicy.from_sb3(discrete.policy)


def test_the_pool_steps_like_sb3s_dummy_vec_env():
    """The same seeds and actions give the same observations, rewards, episode ends (with the
    last observation and the time-limit flag in the info) as SB3's DummyVecEnv."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    pool, ref = WorkerPool([pendulum] * 4, envs_per_worker=2), DummyVecEnv([pendulum] * 4)
    try:
        assert pool.num_envs == 4 and pool.n_workers == 2
        for v in (pool, ref):
            v.seed(11)
        np.testing.assert_array_equal(pool.reset(), ref.reset())
        rng = np.random.default_rng(0)
        ended = 0
        for _ in range(205):
            actions = rng.uniform(-2, 2, (4, 1)).astype(np.float32)
            a, b = pool.step(actions), ref.step(actions)
            for x, y in zip(a[:3], b[:3]):
                np.testing.assert_array_equal(x, y)
            for ia, ib in zip(a[3], b[3]):
                assert ia["TimeLimit.truncated"] == ib["TimeLimit.truncated"]
                if "terminal_observation" in ib:
                    ended += 1
                    np.testing.assert_array_equal(ia["terminal_observation"], ib["terminal_observation"])
                    assert ia["episode"]["r"] == pytest.approx(ib["episode"]["r"])
        assert ended == 4
        assert pool.get_attr("spec", indices=[3])[0].id == "Pendulum-v1"
        assert pool.env_is_wrapped(gym.wrappers.TimeLimit) == [True] * 4
    finally:
        pool.close()
        ref.close()


def _segment(n_envs, per_worker, policy, steps=210):
    pool = WorkerPool([pendulum] * n_envs, envs_per_worker=per_worker)
    try:
        pool.seed(5)
        pool.reset()
        norm = ObsNormalizer(np.array([0.5, 0.0, 0.1]), np.array([0.3, 0.2, 4.0]), 10.0, 1e-8)
        return pool.collect(policy, norm, steps, 0.99, 0.99)
    finally:
        pool.close()


def test_a_segment_does_not_depend_on_how_the_envs_are_split_over_workers(ppo_policy):
    """One exploration-noise generator per env (seeded from the env's seed): the same segment
    from one worker with two envs and from two workers with one each."""
    policy = NumpyGaussianPolicy.from_sb3(ppo_policy)
    one, two = _segment(2, 2, policy), _segment(2, 1, policy)
    for key in ("raw_obs", "obs", "actions", "values", "log_probs", "rewards", "returns", "starts", "dones",
                "bootstrap", "last_obs", "last_values"):
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)
    def episodes(seg):  # the Monitor's episode returns and lengths (its wall time 't' aside)
        return [[(i["episode"]["r"], i["episode"]["l"]) for i in step if "episode" in i] for step in seg["infos"]]

    assert episodes(one) == episodes(two) and any(episodes(one))


def test_a_worker_starts_the_next_segment_when_it_hands_in_its_last(ppo_policy):
    """finish_collect(next_request): each worker goes on with the next segment as soon as its part
    of the last is in; the two segments are those of two collect() calls one after the other."""
    policy = NumpyGaussianPolicy.from_sb3(ppo_policy)
    first = ObsNormalizer(np.array([0.5, 0.0, 0.1]), np.array([0.3, 0.2, 4.0]), 10.0, 1e-8)
    second = ObsNormalizer(np.array([0.0, 0.2, 0.0]), np.array([1.0, 0.5, 2.0]), 10.0, 1e-8)
    segments = []
    for eager in (False, True):
        pool = WorkerPool([pendulum] * 3, envs_per_worker=1)
        try:
            pool.seed(5)
            pool.reset()
            if eager:
                pool.start_collect(policy, first, 50, 0.99, 0.99)
                a = pool.finish_collect((policy, second, 50, 0.99, 0.99))
                assert pool._pending
                b = pool.finish_collect()
            else:
                a = pool.collect(policy, first, 50, 0.99, 0.99)
                b = pool.collect(policy, second, 50, 0.99, 0.99)
            assert not pool._pending
            segments.append((a, b))
        finally:
            pool.close()
    for one, other in zip(*segments):
        for key in ("raw_obs", "obs", "actions", "values", "log_probs", "rewards", "returns", "last_obs"):
            np.testing.assert_array_equal(one[key], other[key], err_msg=key)


def test_a_segment_carries_what_ppo_needs(ppo_policy):
    policy = NumpyGaussianPolicy.from_sb3(ppo_policy)
    seg = _segment(2, 1, policy)
    n, k = 210, 2
    assert seg["obs"].shape == (n, k, 3) and seg["actions"].shape == (n, k, 1)
    # the normalised observations are the raw ones through the frozen statistics
    expected = np.clip((seg["raw_obs"] - [0.5, 0.0, 0.1]) / np.sqrt([0.3, 0.2, 4.0]), -10, 10)
    np.testing.assert_allclose(seg["obs"], expected, rtol=1e-5, atol=1e-6)
    # the acting policy's values and log-probabilities
    np.testing.assert_allclose(seg["values"][7], policy.value(seg["obs"][7]), rtol=1e-6)
    np.testing.assert_allclose(seg["log_probs"][7], policy.log_prob(seg["actions"][7], policy.mean(seg["obs"][7])),
                               rtol=1e-6)
    # the 200-step time limit: the episode ends at step 199, bootstrapped with gamma V(last obs)
    assert seg["dones"][199].all() and not seg["dones"][:199].any() and seg["starts"][200].all()
    assert np.all(seg["bootstrap"][199] != 0) and np.all(seg["bootstrap"][:199] == 0)
    assert all("episode" in info for info in seg["infos"][199])
    # discounted returns for the reward statistics, restarted after an episode ends
    np.testing.assert_allclose(seg["returns"][1], seg["returns"][0] * 0.99 + seg["rewards"][1], rtol=1e-6)
    np.testing.assert_allclose(seg["returns"][200], seg["rewards"][200], rtol=1e-6)


@pytest.mark.parametrize("overlap", [False, True])
def test_segment_ppo_fills_the_rollout_buffer_and_overlap_lags_one_update(overlap):
    """PPO's buffer from the pool's segments; with overlap, the segment trained on was acted by
    the policy before the last update (its log-probabilities say so)."""
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(WorkerPool([pendulum] * 2, envs_per_worker=1))
    model = SegmentPPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
                       overlap=overlap, policy_kwargs={"net_arch": [16, 16]})
    try:
        initial = NumpyGaussianPolicy.from_sb3(model.policy)
        model.learn(128)  # one segment of 64 steps x 2 envs, one update
        assert model.num_timesteps == 128
        buf = model.rollout_buffer
        assert buf.full and np.isfinite(buf.returns).all() and np.isfinite(buf.advantages).all()
        assert venv.obs_rms.count > 128  # the statistics were updated from the segment
        assert model.env.venv._pending is overlap  # with overlap the next segment is under way
        after_first = NumpyGaussianPolicy.from_sb3(model.policy)
        model.learn(64, reset_num_timesteps=False)  # the second segment and its update
        # (after training, SB3 keeps the buffer flattened: every env's steps, env after env)
        obs, actions, acted = buf.observations, buf.actions, buf.log_probs[:, 0]
        assert obs.shape == (128, 3) and acted.shape == (128,)
        acted_by, other = (initial, after_first) if overlap else (after_first, initial)

        def log_prob(policy):
            return policy.log_prob(actions, policy.mean(obs))

        np.testing.assert_allclose(acted, log_prob(acted_by), rtol=1e-4, atol=1e-4)
        assert np.max(np.abs(acted - log_prob(other))) > 1e-3
    finally:
        venv.close()


def test_the_pool_runs_the_reach_env():
    pool = WorkerPool([make_env_fn("CoopManipReach-v0", {}, "target_relative")] * 2, envs_per_worker=1)
    try:
        pool.seed(0)
        obs = pool.reset()
        assert obs.shape == (2, 17) and obs.dtype == np.float32
        obs, rewards, dones, infos = pool.step(np.zeros((2, 6), np.float32))
        assert np.isfinite(obs).all() and rewards.shape == (2,) and not dones.any()
    finally:
        pool.close()


@pytest.mark.parametrize("bad", [0, 3, 1.5, True])
def test_a_bad_split_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="envs_per_worker|multiple"):
        WorkerPool([pendulum] * 4, envs_per_worker=bad)


def test_the_pool_breakdown_times_both_workers_and_the_learner():
    """train/throughput.py --breakdown: each of the two workers' segments are timed inside the
    measured window (a fraction of it, at most all), and the learner's CPU is counted."""
    from coopenv.lab.throughput import pool_breakdown

    out = pool_breakdown(steps=1024)
    assert len(out["worker_busy"]) == 2 and all(0.2 < b <= 1.0 for b in out["worker_busy"]), out
    assert 0.0 < out["learner_cores"] < 1.5 and out["sb3_training_steps_per_s"] > 0, out


def test_the_contention_ceiling_runs_two_env_processes_at_once():
    """train/throughput.py --contention: two forked processes each report their rate, and the
    ceiling is their mean over the alone runs' mean (positive; a loaded test machine moves it,
    so only its sign and the shape are asserted)."""
    from coopenv.lab.throughput import contention

    out = contention(steps=40, repeats=1)
    assert len(out["side_by_side_steps_per_s"]) == 2 and min(out["side_by_side_steps_per_s"]) > 0, out
    mean = sum(out["side_by_side_steps_per_s"]) / 2
    assert out["contention_ceiling"] == pytest.approx(mean / out["single_env_steps_per_s"]), out

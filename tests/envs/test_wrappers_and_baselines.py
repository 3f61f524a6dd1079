"""The learning wrapper, and the PPC baseline keeping its own guarantee on held-out tasks."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv  # noqa: F401
from coopenv.control import LEADER_LAYOUT
from coopenv.envs import baseline_leader, termination_reason
from coopenv.envs.wrappers import TargetRelativeObservation


def test_target_relative_features_are_the_observation_recast():
    env = TargetRelativeObservation(gym.make("CoopManipReach-v0"))
    feats, _ = env.reset(seed=10_003)
    raw = env.unwrapped.episode.sim.observation(2)
    obs = env.unwrapped.episode.observation(2)
    assert feats.dtype == np.float32 and feats.shape == env.observation_space.shape == (17,)
    error = obs[LEADER_LAYOUT.slice("p_o")] - obs[LEADER_LAYOUT.slice("target")]
    np.testing.assert_allclose(feats[:3], error, atol=1e-6)
    np.testing.assert_allclose(feats[3:9], raw[7:13], atol=1e-6)
    assert feats[13] == pytest.approx(obs[LEADER_LAYOUT.slice("gamma")][0], rel=1e-6)
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["CoopManipReach-v0", "CoopManipSequence-v0"])
def test_ppc_keeps_its_funnels_on_held_out_tasks(env_id):
    """At the variants' 16 N / 2 N m: every held-out task met, no failure, no funnel violated."""
    for seed in range(20_000, 20_006):
        env = gym.make(env_id, task_seed=seed)
        obs, _ = env.reset(seed=seed)
        leader = baseline_leader(env)
        done, worst = False, 0.0
        while not done:
            gamma = obs[LEADER_LAYOUT.slice("gamma")][0]
            worst = max(worst, np.max(np.abs(obs[1:4] - obs[LEADER_LAYOUT.slice("target")])) / gamma)
            obs, _, terminated, truncated, info = env.step(leader(obs))
            done = terminated or truncated
        env.close()
        assert termination_reason(info) is None, (seed, termination_reason(info))
        assert info["robustness"] > 0.0 and worst < 1.0, (seed, info["robustness"], worst)


def test_the_predicate_block_follows_the_observation_and_changes_nothing_else():
    """The avoid/either/until/mix variants append 12 predicate rows to LEADER_LAYOUT: the first 36
    entries are the plain env's, step for step; PredicateObservation reads the block, not the
    funnel target; the ParallelEnv refuses the block."""
    from coopenv.envs.wrappers import PredicateObservation
    from coopenv.stl.features import PREDICATE_SIZE, PREDICATE_SLICES

    with_block = gym.make("CoopManipAvoid-v0")
    plain = gym.make("CoopManipAvoid-v0", predicate_features=0)
    assert with_block.observation_space.shape == (LEADER_LAYOUT.size + 12 * PREDICATE_SIZE,)
    a, _ = with_block.reset(seed=3)
    b, _ = plain.reset(seed=3)
    ppc = baseline_leader(with_block)
    for _ in range(20):
        np.testing.assert_array_equal(a[: LEADER_LAYOUT.size], b)
        rows = a[LEADER_LAYOUT.size:].reshape(12, PREDICATE_SIZE)
        p = a[LEADER_LAYOUT.slice("p_o")]
        obstacle = rows[1]  # ordered by window: F target [0, T], G obstacle [0, T + 5], G hold [T, T + 5]
        assert obstacle[PREDICATE_SLICES["kind"]].tolist() == [0.0, 1.0, 0.0]
        centre = np.array(with_block.unwrapped.episode.plan.keep_outs[0].center)
        radius = with_block.unwrapped.episode.plan.keep_outs[0].radius
        assert obstacle[PREDICATE_SLICES["margin"]][0] == pytest.approx(np.linalg.norm(p - centre) - radius)
        action = ppc(a)
        a, *_ = with_block.step(action)
        b, *_ = plain.step(action)
    wrapped = PredicateObservation(gym.make("CoopManipUntil-v0"))
    obs, _ = wrapped.reset(seed=1)
    assert obs.shape == (12 + 12 * PREDICATE_SIZE,) and obs.dtype == np.float32 and np.all(np.isfinite(obs))
    raw, _ = gym.make("CoopManipUntil-v0").reset(seed=1)
    np.testing.assert_array_equal(PredicateObservation.features(raw), obs)  # how a saved policy applies it
    with pytest.raises(ValueError, match="predicate_features > 0"):
        PredicateObservation(gym.make("CoopManipReach-v0"))
    with pytest.raises(ValueError, match="predicate_features=12: the ParallelEnv"):
        coopenv.parallel_env(task="avoid", predicate_features=12)
    for env in (with_block, plain, wrapped):
        env.close()


def test_leader_features_recast_only_the_parallel_envs_leaders():
    """LeaderFeatures: a learned leader in the ParallelEnv sees CoopManip-v0's target-relative
    features of its own observation; followers, rewards and the dynamics are the plain env's."""
    from coopenv.envs.wrappers import LeaderFeatures

    plain = coopenv.parallel_env(task="reach", task_seed=4)
    wrapped = LeaderFeatures(coopenv.parallel_env(task="reach", task_seed=4))
    assert wrapped.observation_space("leader_0").shape == (TargetRelativeObservation.size,)
    assert wrapped.observation_space("follower_0") == plain.observation_space("follower_0")
    obs_p, _ = plain.reset(seed=4)
    obs_w, _ = wrapped.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(5):
        assert wrapped.observation_space("leader_0").contains(obs_w["leader_0"])
        np.testing.assert_array_equal(obs_w["leader_0"], TargetRelativeObservation.features(obs_p["leader_0"]))
        np.testing.assert_array_equal(obs_w["follower_1"], obs_p["follower_1"])
        actions = {a: rng.uniform(-0.2, 0.2, 6) for a in plain.agents}
        obs_p, r_p, *_ = plain.step(actions)
        obs_w, r_w, *_ = wrapped.step(actions)
        assert r_w == r_p
    assert wrapped.state().shape == plain.state().shape and wrapped.unwrapped is wrapped.env
    with pytest.raises(ValueError, match="predicates"):
        LeaderFeatures(plain, "predicates")


def _pushed_episode(family: str, seed: int, replanning: bool) -> dict:
    """docs/replanning.py's episode: the leader pushed (0.6-5 s) away from its plan (the obstacle's
    other side, the other target), then handed back."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "docs" / "replanning.py"
    spec = importlib.util.spec_from_file_location("replanning_doc", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.pushed_episode(family, seed, replanning, push_until=5.0)


def test_the_replanning_leader_is_ppc_while_the_object_keeps_to_the_plan():
    from coopenv.envs import ReplanningLeader

    env = gym.make("CoopManipAvoid-v0")
    obs, _ = env.reset(seed=3)
    plain, replanning = baseline_leader(env), ReplanningLeader(env)
    done = False
    while not done:
        a, b = plain(obs), replanning(obs)
        np.testing.assert_array_equal(a, b)
        obs, _, terminated, truncated, info = env.step(a)
        done = terminated or truncated
    env.close()
    assert replanning.replans == 0 and info["robustness"] > 0.0
    with pytest.raises(ValueError, match="off_plan"):
        ReplanningLeader(env, off_plan=0.0)
    with pytest.raises(ValueError, match="min_lead"):
        ReplanningLeader(env, min_lead=-1.0)


@pytest.mark.parametrize("seed", [0, 4])
def test_pushed_round_the_other_side_the_replanning_leader_goes_round_that_side(seed):
    """The plan from t = 0 steers back to its own side, through the obstacle; planned again from
    where the push left it, PPC goes round the side the object is on and meets the task."""
    plain = _pushed_episode("avoid", seed, replanning=False)
    assert plain["obstacle_margin"] < 0.0 and not plain["satisfied"]
    again = _pushed_episode("avoid", seed, replanning=True)
    assert again["replans"] > 0 and again["obstacle_margin"] > 0.1 and again["robustness"] > 0.05

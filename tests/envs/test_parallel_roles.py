"""The ParallelEnv's follower action modes and roles driven inside the env."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv
from coopenv.envs import baseline_leader, baseline_policies


def _run(penv, seed, policies=None):
    obs, _ = penv.reset(seed=seed)
    pol = policies or baseline_policies(penv)
    trace = []
    while penv.agents:
        obs, rewards, terms, truncs, infos = penv.step({a: pol[a](obs[a]) for a in penv.agents})
        trace.append(next(iter(obs.values()))[1:4])
    return infos[penv.possible_agents[0]], np.array(trace)


def test_zero_residuals_are_the_papers_followers_bit_for_bit():
    """Residual actions (the default): the law runs inside at every physics step, so the paper's
    baselines through the ParallelEnv are CoopManipEnv's followers with its PPC leader, exactly."""
    penv = coopenv.parallel_env(task="reach", leader_force_limit=16.0, leader_moment_limit=2.0, follower_law="paper")
    info, p = _run(penv, 10000)
    penv.close()
    env = gym.make("CoopManipReach-v0")
    obs, _ = env.reset(seed=10000)
    lead, q, done = baseline_leader(env), [], False
    while not done:
        obs, _, te, tr, info_env = env.step(lead(obs))
        done = te or tr
        q.append(obs[1:4])
    env.close()
    np.testing.assert_array_equal(p, np.array(q))
    assert info["robustness"] == info_env["robustness"] > 0


@pytest.mark.parametrize("kwargs", [{}, {"baseline_roles": ("leader",)}], ids=["all agents", "PPC inside"])
def test_papers_baselines_meet_reach_tasks_through_the_parallel_env(kwargs):
    penv = coopenv.parallel_env(task="reach", **kwargs)
    for seed in (10000, 10001, 10002):
        info, _ = _run(penv, seed)
        assert info["termination_reason"] is None and info["robustness"] > 0, (seed, info)
    penv.close()


def test_roles_inside_the_env_are_not_agents_and_residuals_act():
    penv = coopenv.parallel_env(task="reach", baseline_roles=("leader",))
    assert penv.possible_agents == ["follower_0", "follower_1"]
    obs, _ = penv.reset(seed=3)
    assert set(obs) == {"follower_0", "follower_1"}
    z0 = obs["follower_0"][3]
    for _ in range(10):  # both followers push up with their whole residual
        obs, *_ = penv.step({a: np.array([0, 0, 1.0, 0, 0, 0]) for a in penv.agents})
    assert obs["follower_0"][3] > z0 + 0.005
    assert len(penv.state()) == penv.state_space.shape[0]
    penv.close()
    leader_only = coopenv.parallel_env(task="reach", baseline_roles=["follower"])
    assert leader_only.possible_agents == ["leader_0"]


def test_bad_roles_and_actions_are_refused():
    with pytest.raises(ValueError, match="baseline_roles"):
        coopenv.parallel_env(baseline_roles=("pilot",))
    with pytest.raises(ValueError, match="no agent"):
        coopenv.parallel_env(baseline_roles=("follower", "leader"))
    with pytest.raises(ValueError, match="one leader"):
        coopenv.parallel_env(n_leaders=2, baseline_roles=("leader",))
    with pytest.raises(ValueError, match="follower_action"):
        coopenv.parallel_env(follower_action="torque")
    with pytest.raises(ValueError, match="needs the followers' law inside"):
        coopenv.parallel_env(baseline_roles=("leader",), follower_action="wrench")
    with pytest.raises(ValueError, match="CoopManip-v0's leader is the learner"):
        gym.make("CoopManip-v0", baseline_roles=("leader",))


def test_follower_law_per_variant_and_its_validation():
    """Reach and sequence keep the paper's law (their benchmarks' model); lift and the paper task
    use the settling band (the default); a follower_config given to the env wins."""
    from coopenv.control import FollowerConfig

    assert gym.make("CoopManipReach-v0").unwrapped.follower_config == FollowerConfig.paper_law()
    assert gym.make("CoopManipSequence-v0").unwrapped.follower_config == FollowerConfig.paper_law()
    assert gym.make("CoopManipLift-v0").unwrapped.follower_config == FollowerConfig()
    assert gym.make("CoopManip-v0").unwrapped.follower_config == FollowerConfig()
    assert coopenv.parallel_env(follower_law="paper").follower_config == FollowerConfig.paper_law()
    assert coopenv.parallel_env(follower_law="projected").follower_config == FollowerConfig.fixed_projection()
    mine = FollowerConfig(adaptation_gain=2.0)
    assert gym.make("CoopManipReach-v0", follower_config=mine).unwrapped.follower_config is mine
    with pytest.raises(ValueError, match="follower_law"):
        coopenv.parallel_env(follower_law="stiff")

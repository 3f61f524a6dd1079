"""The infos: numbers only, the same keys at reset and at every step, each documented; the
termination's code; the step's cost, the Safety-Gymnasium step and the Lagrangian penalty."""

import gymnasium as gym
import numpy as np
import pytest

import coopenv
from coopenv.envs import TERMINATION_REASONS, baseline_leader, termination_code, termination_reason
from coopenv.envs.info import ESTIMATE_INFO_KEYS, INFO_KEYS, TEAM_INFO_KEYS, info_table
from coopenv.envs.wrappers import CostPenalty, SafetyGymnasiumStep


def _numeric(value) -> bool:
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "biuf" and value.size > 0
    return isinstance(value, (bool, int, float, np.bool_, np.integer, np.floating))


def _check(info: dict, keys: set) -> None:
    assert set(info) == keys, set(info) ^ keys
    bad = {k: type(v).__name__ for k, v in info.items() if not _numeric(v)}
    assert not bad, bad


def test_the_leader_env_infos_are_numbers_with_one_key_set_at_reset_and_every_step():
    env = gym.make("CoopManipAvoid-v0")
    obs, info = env.reset(seed=10001)
    keys = set(INFO_KEYS) | set(ESTIMATE_INFO_KEYS)  # the follower signals are the ParallelEnv's
    _check(info, keys)
    shapes = {k: np.shape(v) for k, v in info.items()}
    policy = baseline_leader(env)
    for _ in range(5):
        obs, _, _, _, info = env.step(policy(obs))
        _check(info, keys)
        assert {k: np.shape(v) for k, v in info.items()} == shapes  # stackable: the same shapes too
    assert info["mass_estimates"].shape == (2,)
    env.close()


@pytest.mark.parametrize("follower_action", ["residual", "wrench"])
def test_the_parallel_env_infos_are_numbers_with_one_key_set_for_every_agent(follower_action):
    penv = coopenv.parallel_env(task="until", follower_action=follower_action)
    _, infos = penv.reset(seed=3)
    keys = set(INFO_KEYS) | set(TEAM_INFO_KEYS)
    if follower_action == "residual":  # the law runs inside: its estimates are reported
        keys |= set(ESTIMATE_INFO_KEYS)
    for info in infos.values():
        _check(info, keys)
    for _ in range(3):
        _, _, _, _, infos = penv.step({a: np.zeros(penv.action_space(a).shape) for a in penv.agents})
        for info in infos.values():
            _check(info, keys)
    first, second = infos["follower_0"], infos["leader_0"]
    first["load_share"][0] = 123.0  # each agent's info is its own: no array shared between them
    assert second["load_share"][0] != 123.0
    penv.close()


def test_the_termination_code_names_each_reason_and_refuses_others():
    assert termination_code(None) == 0 and termination_reason({"termination": 0}) is None
    for reason in TERMINATION_REASONS:
        assert termination_reason({"termination": termination_code(reason)}) == reason
    assert len({termination_code(r) for r in TERMINATION_REASONS}) == len(TERMINATION_REASONS)
    with pytest.raises(ValueError, match="termination"):
        termination_reason(len(TERMINATION_REASONS) + 1)
    with pytest.raises(ValueError, match="termination reason"):
        termination_code("exploded")


def test_every_key_is_documented_in_the_table():
    table = info_table()
    for key in (*INFO_KEYS, *TEAM_INFO_KEYS, *ESTIMATE_INFO_KEYS):
        assert f"`{key}`" in table


# a keep-out ball around the start: the object's centre is inside it from the first sample on
INSIDE_OBSTACLE = "F[0,8](norm(p - [0.4,0,0.4]) <= 0.1) & G[0,8](norm(p - [0,0,0.4]) >= 0.05)"


def test_the_cost_is_paid_at_each_step_inside_an_obstacle_and_the_six_tuple_carries_it():
    env = SafetyGymnasiumStep(gym.make("CoopManip-v1", task=INSIDE_OBSTACLE, leader_force_limit=16.0,
                                       leader_moment_limit=2.0))
    _, info = env.reset(seed=0)
    assert info["cost"] == 0.0
    out = env.step(np.zeros(6))
    assert len(out) == 6
    obs, reward, cost, terminated, truncated, info = out
    assert cost == info["cost"] == 1.0 and isinstance(reward, float)
    env.close()
    plain = gym.make("CoopManip-v1", task="F[0,8](norm(p - [0.4,0,0.4]) <= 0.1)")
    plain.reset(seed=0)
    assert plain.step(np.zeros(6))[4]["cost"] == 0.0  # no constraint, no cost
    plain.close()


def test_the_lagrangian_penalty_subtracts_the_multiplier_times_the_cost():
    base = gym.make("CoopManip-v1", task=INSIDE_OBSTACLE, leader_force_limit=16.0, leader_moment_limit=2.0)
    env = CostPenalty(base, multiplier=0.5)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(6))
    assert info["cost"] == 1.0 and reward == pytest.approx(info["reward_unpenalised"] - 0.5)
    env.set_multiplier(0.0)
    _, reward, _, _, info = env.step(np.zeros(6))
    assert reward == info["reward_unpenalised"]
    with pytest.raises(ValueError, match="multiplier"):
        env.set_multiplier(-1.0)
    env.close()


def test_the_docs_show_the_table_as_the_code_documents_it():
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "ecosystem.md").read_text()
    assert info_table() in page  # regenerate: the block after "the table of coopenv.envs.info.info_table()"

"""Both environments around objects of other sizes and teams of other sizes: the config's object and
layout reach the scene, a follower observes the same entries in every team, bad values are refused."""

import gymnasium as gym
import pytest

import coopenv
from coopenv.envs import EnvConfig
from coopenv.lab.benchmark import parse_policy, run_leader_episode

BEAM = (1.5, 0.5, 0.02)
TABLE = (1.0, 1.0, 0.02)


def test_a_followers_observation_does_not_depend_on_the_team_size():
    """The same space, and the same entries for one follower's own grasp, in a team of 2 and of 8:
    nothing in it is indexed by, or sized with, the other robots."""
    spaces, firsts = {}, {}
    for n_followers, size in ((2, TABLE), (4, TABLE), (8, TABLE)):
        penv = coopenv.parallel_env(task="reach", n_followers=n_followers, object_size=size)
        try:
            obs, _ = penv.reset(seed=10000)
            spaces[n_followers] = penv.observation_space("follower_0")
            firsts[n_followers] = obs["follower_0"]
            assert len(penv.possible_agents) == n_followers + 1
            assert all(obs[f"follower_{i}"].shape == spaces[n_followers].shape for i in range(n_followers))
        finally:
            penv.close()
    assert spaces[2] == spaces[4] == spaces[8]
    assert all(f.shape == firsts[2].shape for f in firsts.values())


def test_the_configs_object_and_layout_reach_the_episodes_scene():
    env = gym.make("CoopManipReach-v0", n_followers=4, object_size=BEAM, object_com=[0.05, 0.0, 0.0])
    try:
        env.reset(seed=10000)
        scene = env.unwrapped.episode.sim.scene
        assert scene.config.object_size == BEAM and scene.config.object_com == (0.05, 0.0, 0.0)
        assert scene.config.layout == "perimeter" and len(scene.robots) == 5
    finally:
        env.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"object_size": (1.5, -0.5, 0.02)}, "object_size must be 3 positive lengths"),
    ({"object_com": (0.0, 0.3, 0.0)}, "object_com must be 3 numbers inside the box"),
    ({"grasp_layout": "ring"}, "grasp_layout must be one of"),
    ({"object_size": BEAM, "randomization": {"grasp_radius_noise": 0.05}},
     "grasp_radius_noise 0.05 would put grasps off the object"),
])
def test_a_bad_object_is_refused_where_it_enters(kwargs, message):
    from coopenv.envs.config import RandomizationConfig

    if "randomization" in kwargs:
        kwargs = {**kwargs, "randomization": RandomizationConfig(**kwargs["randomization"])}
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kwargs)


def test_ppc_and_four_default_followers_carry_the_beam_to_a_reach_goal():
    """The closed loop around the 1.5 m beam (a held-out reach task the 16 N leader can plan for a
    team of five): satisfied, no grasp torn, the object not dropped. (The followers' shared
    estimate is not asserted: on the beam it drifts as the beam tilts, docs/teams.md.)"""
    row = run_leader_episode("CoopManipReach-v0", 10001, parse_policy("ppc"), {"n_followers": 4, "object_size": BEAM})
    assert row["satisfied"] and row["termination"] is None and row["violation_rate"] == 0.0, row


def test_a_follower_run_is_evaluated_at_another_size_around_another_object():
    from coopenv.lab.evaluate_multiagent import episode_env_config, parse_args

    run = {"task": "reach", "n_followers": 2, "task_seed": 7, "follower_action": "damping"}
    config = episode_env_config(run, 8, TABLE)
    assert config == {"task": "reach", "n_followers": 8, "object_size": TABLE, "follower_action": "damping"}
    assert episode_env_config(run) == {"task": "reach", "n_followers": 2, "follower_action": "damping"}
    args = parse_args(["--run", "train/reference/rllib_followers", "--checkpoint", "train/reference/rllib_followers",
                       "--n-followers", "6", "--object", "1x1x0.02", "--env", "leader_force_limit=16"])
    assert args.object == TABLE and args.n_followers == 6 and args.env == {"leader_force_limit": 16}


def test_the_payload_check_reads_the_capacity_measured_around_the_box():
    from coopenv.team.capacity import OBJECT_CAPACITY_KG

    EnvConfig(n_followers=8, object_size=TABLE, object_mass=OBJECT_CAPACITY_KG[TABLE][8])
    with pytest.raises(ValueError, match=r"object_mass=0.2 kg is more than 2 followers and one leader can hold "
                                         r"around the 1.5x0.5x0.02 m box \(0.135 kg"):
        EnvConfig(object_size=BEAM, object_mass=0.2)
    EnvConfig(object_mass=0.2)  # the paper's slab holds 0.29 kg with two followers


def test_a_task_the_planner_refuses_for_a_large_team_is_a_row_that_says_so():
    """Eight followers around the table on a held-out team-reach task whose deadline the 16 N leader
    cannot give nine robots: the episode is not run, its row carries the planner's reason, and the
    table counts it apart from the episodes it scores."""
    from coopenv.lab.benchmark import SUITES
    from coopenv.lab.evaluate_multiagent import meets_targets, run_episode, summarise

    config = {**SUITES["team-reach/v1"].env_kwargs, "n_followers": 8, "object_size": TABLE, "leader_force_limit": 16}
    for leader_inside in ([], ["leader"]):  # PPC as an agent, or inside the env (made at reset)
        row = run_episode({**config, "baseline_roles": leader_inside}, 10001, None)
        assert "infeasible for the team" in row["no_baseline"] and not meets_targets(row, True)
        assert summarise("paper's controllers", [row])["no_baseline"] == 1

"""RLlib multi-agent training through the ParallelEnv: RLlib's env check, one tiny training
iteration on a local Ray instance, a checkpoint, and its policies acting on a held-out seed."""

import json
import os

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from coopenv.lab import evaluate_multiagent, train_multiagent
from coopenv.lab.configs import read_config


def test_rllibs_own_check_passes_on_the_wrapped_parallel_env():
    from ray.rllib.utils.pre_checks.env import check_multiagent_environments

    for roles in (["follower"], ["leader"], ["follower", "leader"]):
        env = train_multiagent.make_env(train_multiagent.env_config_for("reach", 2, roles))
        check_multiagent_environments(env)
        obs, _ = env.reset(seed=10000)
        assert {train_multiagent.policy_for(a) for a in obs} == set(roles)
        env.close()


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_clone")  # with the other tests that start Ray (test_clone_followers)
def test_one_iteration_checkpoint_restore_and_act(tmp_path):
    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    cfg["training"].update(train_batch_size_per_learner=256, minibatch_size=128, num_epochs=1)
    cfg["env_runners"]["rollout_fragment_length"] = 256
    (tmp_path / "tiny.yml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "run"
    rc = train_multiagent.main(["--roles", "follower", "--iterations", "1", "--num-env-runners", "0",
                                "--num-cpus", "1", "--config", str(tmp_path / "tiny.yml"), "--out", str(out),
                                "--validate-episodes", "1"])
    assert rc == 0
    meta = json.loads((out / "run.json").read_text())
    # no iter_N at iteration 1 (every 10): the final checkpoint is validated, on a training seed, and kept as best
    assert [v["checkpoint"] for v in meta["validation"]] == ["final"] and meta["best"]["checkpoint"] == "final"
    assert meta["best"]["episodes"] == 1 and 0 <= meta["best"]["passed"] <= meta["best"]["satisfied"] <= 1
    assert set(train_multiagent.load_policies(out / "checkpoints" / "best")) == {"follower"}
    assert evaluate_multiagent.parse_args(["--run", str(out), "--best"]).checkpoint == out / "checkpoints" / "best"
    assert meta["roles"] == ["follower"] and meta["env_config"]["baseline_roles"] == ["leader"]
    assert meta["iterations"][0]["env_steps"] >= 256
    policies = train_multiagent.load_policies(os.path.relpath(out / "checkpoints" / "final"))  # relative works
    assert set(policies) == {"follower"}
    action = policies["follower"](np.zeros(28))
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)
    assert meta["env_config"]["follower_role"]["weight"] > 0 and meta["env_config"]["release"]["probability"] > 0
    row = evaluate_multiagent.run_episode(meta["env_config"], 10000, policies)  # a held-out seed
    assert np.isfinite(row["robustness"]) and 0.0 <= row["violation_rate"] <= 1.0
    assert np.isfinite(row["load_share"]) and len(row["load_share_per_follower"]) == 2
    assert row["internal_force_N"] > 0 and "release_speed" in row
    # the follower policy on a larger team: its observation does not depend on N
    row3 = evaluate_multiagent.run_episode({**meta["env_config"], "n_followers": 3}, 10001, policies)
    assert len(row3["load_share_per_follower"]) == 3 and np.isfinite(row3["robustness"])
    # resumed from its final checkpoint: the iterations, wall time and env steps carry on
    assert train_multiagent.main(["--resume", str(out), "--iterations", "2", "--num-cpus", "1"]) == 0
    resumed = json.loads((out / "run.json").read_text())
    assert [r["iteration"] for r in resumed["iterations"]] == [1, 2] and len(resumed["resumed_by"]) == 1
    assert resumed["iterations"][1]["env_steps"] > resumed["iterations"][0]["env_steps"]
    assert resumed["iterations"][1]["wall_seconds"] > resumed["iterations"][0]["wall_seconds"]
    # validated after the fact: its saved checkpoints (here the final one, iteration 2), the earlier validation replaced
    assert train_multiagent.main(["--validate-run", str(out), "--validate-episodes", "1"]) == 0
    validated = json.loads((out / "run.json").read_text())
    assert [(v["checkpoint"], v["iteration"]) for v in validated["validation"]] == [("final", 2)]
    assert validated["best"]["iteration"] == 2 and (out / "checkpoints" / "best").is_dir()
    leader_only = train_multiagent.env_config_for("reach", 2, ["leader"], cfg["env_kwargs"])
    assert "release" not in leader_only and leader_only["baseline_roles"] == ["follower"]
    assert leader_only["leader_wrapper"] == "target_relative" and "leader_wrapper" not in meta["env_config"]


def test_a_learned_leader_observes_the_target_relative_features():
    """The config's leader_wrapper: RLlib's check passes on the wrapped env, the leader's space is
    the 17 features, and evaluation feeds a learned leader the same features and reports the force
    it applies (over its limit after the start delay, and in newtons in the last 2 s)."""
    from ray.rllib.utils.pre_checks.env import check_multiagent_environments

    from coopenv.envs.wrappers import TargetRelativeObservation

    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    env_config = train_multiagent.env_config_for("reach", 2, ["leader"], cfg["env_kwargs"])
    env = train_multiagent.make_env(env_config)
    check_multiagent_environments(env)
    assert env.observation_space["leader_0"].shape == (TargetRelativeObservation.size,)
    env.close()
    seen = []

    push = np.array([0.02, -0.01, 0.005, 0.0, 0.0, 0.0])

    def leader(obs):
        seen.append(np.asarray(obs))
        return push

    row = evaluate_multiagent.run_episode(env_config, 10002, {"leader": leader})
    assert seen and all(o.shape == (TargetRelativeObservation.size,) for o in seen)
    assert np.isfinite(row["robustness"])
    assert row["leader_force"] == pytest.approx(np.linalg.norm(push[:3]))
    assert row["handover_force_N"] == pytest.approx(np.linalg.norm(push[:3]) * 64.0)
    # --leader-quiet 1: full force until 2 s before the horizon, a 1 s ramp, then none
    quiet = evaluate_multiagent.run_episode(env_config, 10002, {"leader": leader}, leader_quiet=1.0)
    assert quiet["handover_force_N"] == pytest.approx(0.25 * np.linalg.norm(push[:3]) * 64.0, rel=0.1)
    assert quiet["leader_force"] < row["leader_force"]
    assert 0.0 <= row["release_tilt_deg"] < 90.0
    # the push moves the team to the end: the bases still roll when the leader lets go
    assert row["release_base_speed"] > 0.005 and row["release_spin_deg_s"] >= 0.0
    assert 0.0 <= row["release_turn_deg"] <= 180.0


def test_leader_forces_only_zeroes_a_learned_leaders_moments():
    """--leader-forces-only: a leader that only twists the slab about z turns it 34 degrees by the
    handover; with its moments zeroed the slab is not turned at all."""
    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    env_config = train_multiagent.env_config_for("reach", 2, ["leader"], cfg["env_kwargs"])
    env_config.pop("leader_wrapper", None)
    twist = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.05])

    def leader(obs):
        return twist

    turned = evaluate_multiagent.run_episode(env_config, 10002, {"leader": leader})
    still = evaluate_multiagent.run_episode(env_config, 10002, {"leader": leader}, leader_forces_only=True)
    assert turned["release_turn_deg"] > 5.0, turned
    assert still["release_turn_deg"] < 0.5, still


def test_a_force_only_leader_is_kept_where_the_leader_learns_and_the_papers_leader_keeps_its_wrench():
    """leader_action="force" is a learned leader's action: env_config_for drops it where the PPC
    leader runs inside; the evaluation's paper row runs the PPC leader with its wrench (the same
    episode as a config without it), and --leader-forces-only leaves a 3-entry leader as it is."""
    kwargs = {"follower_action": "damping", "leader_action": "force"}
    assert "leader_action" not in train_multiagent.env_config_for("reach", 2, ["follower"], kwargs)
    team = train_multiagent.env_config_for("reach", 2, ["follower", "leader"], kwargs)
    assert team["leader_action"] == "force"
    paper = evaluate_multiagent.run_episode(team, 10001, None)
    wrench = evaluate_multiagent.run_episode({k: v for k, v in team.items() if k != "leader_action"}, 10001, None)
    assert paper["robustness"] == wrench["robustness"] > 0 and paper["release_drift_m"] == wrench["release_drift_m"]
    push = np.array([0.01, 0.0, 0.0])
    pushed = [evaluate_multiagent.run_episode(team, 10001, {"leader": lambda obs: push}, leader_forces_only=only)
              for only in (False, True)]
    assert pushed[0]["robustness"] == pushed[1]["robustness"] and pushed[0]["leader_force"] > 0


def test_the_command_line_takes_the_leader_roles_and_refuses_a_bad_leader_wrapper(tmp_path):
    """The experiment (TeamExperiment.from_args) builds the env it will train on (the leader's
    wrapper included) before Ray starts."""
    import pytest

    for roles in (["leader"], ["follower", "leader"]):
        experiment = train_multiagent.experiment_from_argv(["--roles", *roles, "--out", str(tmp_path / "run")])
        assert experiment.cfg["env_kwargs"]["leader_wrapper"] == "target_relative"
    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    cfg["env_kwargs"]["leader_wrapper"] = "predicates"
    (tmp_path / "bad.yml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(SystemExit):
        train_multiagent.experiment_from_argv(["--roles", "leader", "--config", str(tmp_path / "bad.yml")])


def test_rllibs_wrapper_renders_the_parallel_env():
    """ParallelPettingZooEnv.render() calls render(render_mode): coopenv accepts its own mode."""
    import pytest
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    import coopenv

    env = ParallelPettingZooEnv(coopenv.parallel_env(task="reach", task_seed=10000, render_mode="rgb_array"))
    env.reset(seed=10000)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    with pytest.raises(ValueError, match="render_mode"):
        env.par_env.render("human")
    env.close()


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_clone")  # with the other tests that start Ray (test_clone_followers)
def test_observation_filter_and_initial_log_std_travel_in_the_checkpoint(tmp_path):
    """``observation_filter``: RLlib's MeanStdFilter on the env runner, its statistics in the
    checkpoint, and load_policies standardising as the connector does; ``log_std_init``: a free
    log standard deviation started there."""
    import pickle

    from ray.rllib.utils.filter import MeanStdFilter, RunningStat

    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    cfg["training"].update(train_batch_size_per_learner=256, minibatch_size=128, num_epochs=1, lr=1e-6)
    cfg["env_runners"]["rollout_fragment_length"] = 256
    cfg["observation_filter"] = {"clip": 5.0}
    cfg["log_std_init"] = -1.5
    (tmp_path / "tiny.yml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "run"
    assert train_multiagent.main(["--roles", "leader", "--iterations", "3", "--num-env-runners", "0",
                                  "--checkpoint-every", "1", "--num-cpus", "1",
                                  "--config", str(tmp_path / "tiny.yml"), "--out", str(out)]) == 0
    final = out / "checkpoints" / "final"
    modules = final / "learner_group" / "learner" / "rl_module"
    module_state = pickle.load(open(modules / "leader" / "module_state.pkl", "rb"))
    np.testing.assert_allclose(module_state["pi.log_std"], -1.5, atol=1e-3)  # lr 1e-6: barely moved
    filters = train_multiagent.observation_filters(final)
    assert set(filters) == {"leader"}
    mean, std, clip = filters["leader"]
    assert mean.shape == (17,) and clip == 5.0 and np.all(std >= 0)
    # RLlib's own filter, restored from the same state, maps an observation as load_policies does
    connectors = final / "env_runner" / "env_to_module_connector"  # the filter of train/rllib_connectors.py
    state = pickle.load(open(connectors / "PerAgentMeanStdFilter" / "state.pkl", "rb"))
    assert state["leader_0"]["running_stats"][0]["num_pushes"] >= 256
    reference = MeanStdFilter((17,), clip=5.0)
    reference.running_stats = RunningStat.from_state(state["leader_0"]["running_stats"][0])
    obs = np.random.default_rng(0).normal(size=17).astype(np.float32) * 3.0
    expected = reference(obs, update=False)
    np.testing.assert_allclose(np.clip((obs - mean) / (std + 1e-6), -clip, clip), expected, rtol=1e-5, atol=1e-5)
    policies = train_multiagent.load_policies(final)
    assert policies["leader"](obs).shape == (6,)
    # evaluated in two forked processes: the rows of one process, in the seeds' order
    meta = json.loads((out / "run.json").read_text())
    one, two = (evaluate_multiagent.run_episodes(meta["env_config"], [10003, 10004], final, jobs) for jobs in (1, 2))
    strip = [{k: v for k, v in row.items() if k != "wall_seconds"} for row in one]
    assert [r["seed"] for r in two] == [10003, 10004]
    assert strip == [{k: v for k, v in row.items() if k != "wall_seconds"} for row in two]
    # the learning curve over every second saved checkpoint, the last one always
    assert evaluate_multiagent.main(["--run", str(out), "--curve", "--episodes", "1", "--every", "2",
                                     "--out", str(tmp_path / "curve")]) == 0
    curve = json.loads((tmp_path / "curve" / "curve.json").read_text())
    assert [p["iteration"] for p in curve["points"]] == [1, 3]
    assert curve["points"][1]["env_steps"] == meta["iterations"][2]["env_steps"]
    assert (tmp_path / "curve" / "curve.png").is_file()


def test_bad_filter_and_log_std_settings_are_refused_naming_the_field(tmp_path, capsys):
    import pytest

    cfg = read_config(train_multiagent.CONFIG_DIR / "rllib_reach.yml", "training")
    for key, value, name in (("observation_filter", {"clip": -1.0}, "observation_filter.clip"),
                             ("log_std_init", "small", "log_std_init"),
                             ("log_std_init", {"follower": -2.0}, "['leader']"),
                             ("log_std_init", {"leader": "small"}, "role 'leader'")):
        bad = {**cfg, key: value}
        (tmp_path / "bad.yml").write_text(yaml.safe_dump(bad))
        with pytest.raises(SystemExit):
            train_multiagent.experiment_from_argv(["--roles", "leader", "--config", str(tmp_path / "bad.yml")])
        assert name in capsys.readouterr().err


def test_every_committed_rllib_config_is_accepted_for_its_role_set():
    """Each train/configs/rllib_*.yml parses and builds its ParallelEnv for the roles its name
    says (team: both; leader; followers otherwise), its log_std_init naming those roles (one
    whose roles start frozen from a clone needs --init-followers: tests/lab/test_clone_followers.py)."""
    files = sorted(train_multiagent.CONFIG_DIR.glob("rllib_*.yml"))
    assert any("team_wrench" in f.name for f in files)
    for path in files:
        if read_config(path, "training").get("frozen_roles"):
            continue
        roles = (["follower", "leader"] if "team" in path.stem else ["leader"] if "leader" in path.stem
                 else ["follower"])
        experiment = train_multiagent.experiment_from_argv(["--roles", *roles, "--config", str(path)])
        assert train_multiagent.initial_log_stds(experiment.cfg, roles) is None or set(
            train_multiagent.initial_log_stds(experiment.cfg, roles)) == set(roles)
    wrench = read_config(train_multiagent.CONFIG_DIR / "rllib_reach_team_wrench.yml", "training")
    penv = train_multiagent.parallel_env_for(train_multiagent.env_config_for(
        "reach", 2, ["follower", "leader"], wrench["env_kwargs"]))
    assert not penv.follower_laws_inside and penv.possible_agents == ["follower_0", "follower_1", "leader_0"]
    penv.close()


def test_initial_log_stds_serve_every_learning_role_from_a_number_or_name_each_in_a_mapping():
    import pytest

    initial = train_multiagent.initial_log_stds
    assert initial({}, ["leader"]) is None
    assert initial({"log_std_init": -1}, ["leader", "follower"]) == {"follower": -1.0, "leader": -1.0}
    assert initial({"log_std_init": {"follower": -2, "leader": -1.0}}, ["follower", "leader"]) == {
        "follower": -2.0, "leader": -1.0}
    with pytest.raises(ValueError, match="learning roles"):  # a role that does not learn
        initial({"log_std_init": {"follower": -2, "leader": -1}}, ["leader"])
    with pytest.raises(ValueError, match="'follower'"):
        initial({"log_std_init": {"follower": float("nan")}}, ["follower"])
    with pytest.raises(ValueError, match="got True"):
        initial({"log_std_init": True}, ["follower"])


@pytest.mark.slow
def test_the_reference_rllib_leader_meets_most_held_out_tasks():
    """train/reference/rllib_leader (the RLlib leader of the multi-agent record, docs/experiments, policies only: its
    RLModule and observation filter) beside the paper's followers: >= 8 of 10 held-out seeds
    never used in training, tuning or the docs' tables."""
    from pathlib import Path

    reference = Path(__file__).resolve().parents[2] / "train" / "reference" / "rllib_leader"
    meta = json.loads((reference / "run.json").read_text())
    assert meta["roles"] == ["leader"] and meta["env_config"]["baseline_roles"] == ["follower"]
    assert set(train_multiagent.observation_filters(reference)) == {"leader"}
    episodes = evaluate_multiagent.run_episodes(meta["env_config"], range(30_000, 30_010), reference, jobs=2)
    satisfied = sum(e["satisfied"] for e in episodes)
    assert satisfied >= 8, [(e["seed"], round(e["robustness"], 3), e["termination"]) for e in episodes]


@pytest.mark.slow
def test_the_reference_rllib_followers_keep_the_followers_promises():
    """train/reference/rllib_followers (the damping-action followers of the multi-agent record, docs/experiments,
    policies only) beside the PPC leader on held-out seeds 30000-30009, each episode followed by
    a 20 s release: the issue's follower targets on every episode (load share 0.8-1.2 for each
    follower, at rest after the release: < 0.01 m/s, drift < 5 cm), the internal force at most
    twice the paper's followers' on the same seeds, and >= 9 of 10 tasks met."""
    from pathlib import Path

    reference = Path(__file__).resolve().parents[2] / "train" / "reference" / "rllib_followers"
    meta = json.loads((reference / "run.json").read_text())
    assert meta["roles"] == ["follower"] and meta["env_config"]["follower_action"] == "damping"
    seeds = range(30_000, 30_010)
    learned = evaluate_multiagent.run_episodes(meta["env_config"], seeds, reference, jobs=2)
    paper = evaluate_multiagent.run_episodes(meta["env_config"], seeds, None, jobs=2)
    assert sum(e["satisfied"] for e in learned) >= 9, [(e["seed"], e["robustness"]) for e in learned]
    for e in learned:
        assert all(0.8 <= s <= 1.2 for s in e["load_share_per_follower"]), e
        assert e["release_speed"] < 0.01 and e["release_drift_m"] < 0.05, e
    internal = np.mean([e["internal_force_N"] for e in learned])
    assert internal <= 2.0 * np.mean([e["internal_force_N"] for e in paper]), internal


def test_the_observation_filter_merges_agents_of_different_sizes():
    """The team run's filter: RLlib's MeanStdFilter cannot merge its env runners' statistics when
    agents observe different sizes (a leader's 17 features, a follower's 28); ours merges each
    agent on its own, the pooled statistics those of both runners' observations."""
    from gymnasium import spaces
    from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter

    from coopenv.lab.rllib_connectors import PerAgentMeanStdFilter

    space = spaces.Dict({"follower_0": spaces.Box(-np.inf, np.inf, (28,)),
                         "leader_0": spaces.Box(-np.inf, np.inf, (17,))})
    rng = np.random.default_rng(0)

    def runner_state(cls, offset):
        f = cls(multi_agent=True, clip_by_value=10.0)
        f.input_observation_space = space  # as the env runner's pipeline sets it
        f.get_state()
        for agent, size in (("follower_0", 28), ("leader_0", 17)):
            stat = f._filters[agent].running_stats
            for x in rng.normal(offset, 1.0, (50, size)):
                stat.push(x)
        return f, f.get_state()

    ours, s0 = runner_state(PerAgentMeanStdFilter, 0.0)
    _, s1 = runner_state(PerAgentMeanStdFilter, 2.0)
    merged = ours.merge_states([s0, s1])
    assert set(merged) == {"follower_0", "leader_0"}
    rllib, r0 = runner_state(MeanStdFilter, 0.0)
    with pytest.raises(AssertionError):
        rllib.merge_states([r0, r0])
    stats = ours._filters["leader_0"].running_stats
    assert stats.n >= 100 and 0.5 < float(np.mean(stats.mean)) < 1.5  # both runners' observations pooled


def test_the_two_reference_teams_leaders_act_as_their_configs_say():
    """rllib_team's leader sends a force (3 entries), rllib_team_wrench's (the drift diagnostics
    of the multi-agent record, docs/experiments) a wrench (6), each on its own features; both within the space."""
    from pathlib import Path

    from coopenv.envs.wrappers import TargetRelativeObservation

    root = Path(__file__).resolve().parents[2] / "train" / "reference"
    for name, size in (("rllib_team", 3), ("rllib_team_wrench", 6)):
        meta = json.loads((root / name / "run.json").read_text())
        assert meta["env_config"].get("leader_action", "wrench") == ("force" if size == 3 else "wrench")
        leader = train_multiagent.load_policies(root / name)["leader"]
        action = leader(np.linspace(-1.0, 1.0, TargetRelativeObservation.size))
        assert action.shape == (size,) and np.all(np.abs(action) <= 1.0), (name, action)


@pytest.mark.slow
def test_the_reference_rllib_team_meets_the_targets_on_held_out_tasks_with_no_ppc_leader():
    """train/reference/rllib_team (both roles learned: the damping-action followers and a
    force-only leader, ``leader_action="force"``, on the target-relative features with its cost,
    ``leader_role``; policies only) on held-out seeds 30000-30009, against the issue's targets:
    >= 8 of 10 tasks met (and 10 of 10, what the docs' 50 of 50 allows), each follower's load share in
    0.8-1.2, after the release the slab at rest (< 0.01 m/s) within 5 cm of where the leader let go, the squeeze
    within twice the paper's
    followers' (2.08 N beside PPC), and the leader's force far below the team's learned without
    the cost (0.47 of 64 N there). Measured: 10 of 10, 3.5 N, 0.069, drift at most 8 mm."""
    from pathlib import Path

    reference = Path(__file__).resolve().parents[2] / "train" / "reference" / "rllib_team"
    meta = json.loads((reference / "run.json").read_text())
    assert meta["roles"] == ["follower", "leader"] and meta["env_config"]["baseline_roles"] == []
    assert meta["env_config"]["leader_role"]["weight"] > 0 and meta["env_config"]["leader_action"] == "force"
    assert set(train_multiagent.observation_filters(reference)) == {"follower", "leader"}
    episodes = evaluate_multiagent.run_episodes(meta["env_config"], range(30_000, 30_010), reference, jobs=2)
    assert_team_targets(episodes)
    # and no weaker than the docs' claim for it, 50 of 50 held-out tasks (a 100 % claim allows no miss)
    from tests.lab.test_reference import required

    assert sum(e["satisfied"] for e in episodes) >= required((50, 50)), [(e["seed"], e["robustness"]) for e in episodes]


def assert_team_targets(episodes):
    """A learned team's held-out episodes against the issue's targets: >= 80 % met, the squeeze
    within twice the paper's followers' 2.08 N, the leader's force under 0.15 of its limit, and
    every episode that ends without a failure inside every follower range."""
    rows = [(e["seed"], e["robustness"], e["termination"], e["internal_force_N"], e["leader_force"]) for e in episodes]
    assert sum(e["satisfied"] for e in episodes) >= 0.8 * len(episodes), rows
    assert np.mean([e["internal_force_N"] for e in episodes]) < 2 * 2.08, rows
    assert np.mean([e["leader_force"] for e in episodes]) < 0.15, rows
    for e in episodes:
        if e["termination"] is None:
            assert all(0.8 <= s <= 1.2 for s in e["load_share_per_follower"]), e
            assert e["release_speed"] < 0.01 and e["release_drift_m"] < 0.05, e


def _curve(run, satisfied):
    points = [{"env_steps": 4000.0 * (i + 1), "wall_minutes": 1.5 * (i + 1), "satisfaction_rate": s,
               "load_share": 1.0, "internal_force_N": 3.0, "release_speed": 1e-4, "release_drift_m": 1e-2}
              for i, s in enumerate(satisfied)]
    return {"run": run, "seeds": [10000], "env_config": {}, "points": points}


def test_plot_curves_draws_one_line_a_run_and_refuses_what_it_cannot_draw(tmp_path, capsys):
    from coopenv.lab import plot_curves

    paths = []
    for name, sat in [("team_s0", [0.0, 0.5, 1.0]), ("team_s1", [0.0, 0.2])]:
        (tmp_path / name).mkdir()
        paths.append(tmp_path / name / "curve.json")
        paths[-1].write_text(json.dumps(_curve(f"runs/{name}", sat)))
    out = tmp_path / "seeds.png"
    assert plot_curves.main([*map(str, paths), "--labels", "seed 0", "seed 1", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "seed 0, seed 1" in capsys.readouterr().out
    # the run folders name the lines without --labels; one curve as a dict is a list of one
    assert evaluate_multiagent.plot_curve([json.loads(p.read_text()) for p in paths], out) == ["team_s0", "team_s1"]
    assert evaluate_multiagent.plot_curve(json.loads(paths[0].read_text()), out) == ["team_s0"]
    with pytest.raises(SystemExit):
        plot_curves.main([str(paths[0]), "--labels", "a", "b", "--out", str(out)])
    assert "2 names for 1 curves" in capsys.readouterr().err
    empty = _curve("runs/empty", [0.5])
    empty["points"][0]["env_steps"] = None
    with pytest.raises(ValueError, match="empty: no point with logged env steps"):
        evaluate_multiagent.plot_curve(empty, out)


def _episode(satisfied=True, shares=(1.0, 1.0), speed=1e-4, drift=0.01, robustness=0.05):
    return {"satisfied": satisfied, "load_share_per_follower": list(shares), "release_speed": speed,
            "release_drift_m": drift, "robustness": robustness}


@given(st.booleans(), st.lists(st.floats(0.0, 2.0), min_size=1, max_size=4), st.floats(0.0, 0.05),
       st.floats(0.0, 0.2))
def test_an_episode_meets_the_follower_targets_only_inside_every_range(satisfied, shares, speed, drift):
    episode = _episode(satisfied, shares, speed, drift)
    inside = (all(0.8 <= s <= 1.2 for s in shares) and speed < 0.01 and drift < 0.05)
    assert evaluate_multiagent.meets_targets(episode, followers_learn=True) == (satisfied and inside)
    assert evaluate_multiagent.meets_targets(episode, followers_learn=False) == satisfied  # the leader's: the task


def test_validation_scores_by_targets_met_and_a_torn_episode_never_passes():
    torn = {"satisfied": False, "load_share_per_follower": [1.0, 1.0], "robustness": -0.5}  # no release ran
    drifting = _episode(drift=0.2)
    score = evaluate_multiagent.validation_score([_episode(), drifting, torn], ["follower", "leader"])
    followers = score.pop("followers")
    assert score == {"passed": 1, "satisfied": 2, "episodes": 3, "robustness_mean": pytest.approx(-0.4 / 3)}
    assert followers["load_share_min"] == followers["load_share_max"] == 1.0
    assert followers["release_drift_m"] == pytest.approx(0.105)  # the torn episode ran no release
    assert "followers" not in evaluate_multiagent.validation_score([drifting], ["leader"])
    assert evaluate_multiagent.validation_score([drifting], ["leader"])["passed"] == 1
    with pytest.raises(ValueError, match="no episodes"):
        evaluate_multiagent.validation_score([], ["leader"])


@pytest.mark.slow
def test_validation_runs_a_checkpoint_in_fresh_processes_and_keeps_the_validation_seeds_below_the_held_out(capsys):
    """validate() spawns its workers (the Ray driver is never forked) and leaves the driver's torch
    threads as they were; a validation range that reaches seed 10000 is refused by name."""
    from pathlib import Path

    import torch

    reference = Path(__file__).resolve().parents[2] / "train" / "reference" / "rllib_leader"
    meta = json.loads((reference / "run.json").read_text())
    threads = torch.get_num_threads()
    score = train_multiagent.validate(reference, meta["env_config"], meta["roles"], [9000, 9001])
    assert torch.get_num_threads() == threads
    assert score["episodes"] == 2 and 0 <= score["passed"] == score["satisfied"] <= 2 and score["seconds"] > 0
    with pytest.raises(SystemExit):
        train_multiagent.experiment_from_argv(["--roles", "leader", "--validate-episodes", "10",
                                               "--validate-seed-start", "9995"])
    assert "--validate-seed-start 9995" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_multiagent.experiment_from_argv(["--validate-run", str(reference)])
    assert "give --validate-episodes" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a run trained without validation has no best to evaluate
        evaluate_multiagent.parse_args(["--run", str(reference), "--best"])
    assert "trained without validation" in capsys.readouterr().err


@pytest.mark.xdist_group("tiny_clone")  # with the other tests that start Ray (test_clone_followers)
def test_plot_curves_draws_the_runs_validation_and_refuses_a_run_without_one(tmp_path, capsys):
    from coopenv.lab import plot_curves

    points = [{"checkpoint": f"iter_{20 * (i + 1)}", "env_steps": 80_000.0 * (i + 1), "wall_seconds": 240.0 * (i + 1),
               "passed": p, "episodes": 20} for i, p in enumerate([0, 19, 12])]
    (tmp_path / "leader_s2").mkdir()
    (tmp_path / "leader_s2" / "run.json").write_text(json.dumps({"validation": points, "best": points[1]}))
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "run.json").write_text(json.dumps({"iterations": []}))
    out = tmp_path / "validation.png"
    assert plot_curves.main(["--validation", str(tmp_path / "leader_s2"), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "leader_s2" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        plot_curves.main(["--validation", str(tmp_path / "leader_s2"), str(tmp_path / "plain"), "--out", str(out)])
    assert "plain: no validation in its run.json" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a curve.json where a run folder is wanted
        plot_curves.main(["--validation", str(tmp_path / "leader_s2" / "run.json"), "--out", str(out)])
    assert "no file" in capsys.readouterr().err

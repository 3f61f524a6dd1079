"""train/clone_followers.py: the paper's raw-wrench followers collected and cloned, and a run
started from the clone (its network on the learner, its statistics in the observation filter)."""

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import yaml

from coopenv.lab import clone_followers, train_multiagent
from coopenv.lab.configs import read_config
from tests.lab.test_multiagent import assert_team_targets

ROOT = Path(__file__).resolve().parents[2]

WRENCH_TEAM = train_multiagent.CONFIG_DIR / "rllib_reach_team_wrench.yml"
TEAM_FINETUNE = train_multiagent.CONFIG_DIR / "rllib_reach_team_finetune.yml"
TEAM_FINETUNE_SCALED = train_multiagent.CONFIG_DIR / "rllib_reach_team_finetune_scaled.yml"
REFERENCE_TEAM = ROOT / "train" / "reference" / "rllib_team_cloned"


#: the tests sharing :func:`tiny_clone` run on one xdist worker (``--dist loadgroup``): it is built once
#: one worker for every test that starts a Ray cluster (these and tests/lab/test_multiagent.py's): two
#: clusters starting at once on two cores timed out, or the second joined the first
ON_ONE_WORKER = pytest.mark.xdist_group("tiny_clone")


@pytest.fixture(scope="module")
def tiny_clone(tmp_path_factory):
    """A clone of the paper's followers from two short episodes (the pipeline, not a good fit)."""
    clone = tmp_path_factory.mktemp("clone")
    assert clone_followers.main(["--episodes", "2", "--epochs", "2", "--validate-episodes", "1", "--jobs", "1",
                                 "--release-seconds", "2", "--out", str(clone)]) == 0
    return clone


def _tiny(cfg: dict, path):
    """``cfg`` with iterations of 256 env steps, one epoch, written to ``path``."""
    cfg["training"].update(train_batch_size_per_learner=256, minibatch_size=128, num_epochs=1)
    cfg["env_runners"]["rollout_fragment_length"] = 256
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def _env_config():
    cfg = read_config(WRENCH_TEAM, "training")
    env_config = train_multiagent.env_config_for("reach", 2, ["follower", "leader"], cfg["env_kwargs"])
    return clone_followers.collection_config(env_config, 2.0)


def test_collected_actions_are_the_papers_followers_carrying_their_share_and_released():
    """The labels are the paper's law acting as an agent: after it has learned the weight each
    follower's vertical force is its share of the slab's weight, and the episode runs on through
    the release (the 2 s after the horizon)."""
    import coopenv

    config = _env_config()
    assert config["release"]["probability"] == 1.0 and "leader_action" not in config
    x, y = clone_followers.collect_episode((config, 8000, 0.0))
    penv = coopenv.parallel_env(task_seed=8000, **config)
    penv.reset(seed=8000)
    ep = penv.episode
    horizon_steps = int(round(ep.task.horizon / penv.config.control_dt))
    share = ep.mass * 9.81 / 2 / penv.config.follower_force_limit  # of an action unit
    penv.close()
    assert x.shape[1] == 28 and y.shape[1] == 6 and len(x) == len(y) >= 2 * horizon_steps
    settled = y[2 * 40:2 * 200:2, 2]  # follower_0 from 2 s to 10 s (20 Hz)
    assert abs(np.median(settled) / share - 1.0) < 0.1
    with pytest.raises(ValueError, match="follower_action"):
        clone_followers.collection_config({**config, "follower_action": "damping"}, 2.0)


def test_the_scaled_followers_units_hold_what_the_papers_followers_do_beside_a_noisy_leader():
    """rllib_reach_team_finetune_scaled.yml: an action of 1 is 1 N and 0.25 N m, and the paper's
    followers' wrenches in a collection episode (the PPC leader's noise at the collection's 0.3)
    stay inside, none at the clip: in these units the clone is fitted on what the law does."""
    cfg, env_config = clone_followers.run_config(str(TEAM_FINETUNE_SCALED), "reach", 2, 2.0)
    assert (env_config["follower_force_limit"], env_config["follower_moment_limit"]) == (1.0, 0.25)
    assert train_multiagent.experiment_from_argv(["--roles", "follower", "leader", "--config",
                                                  str(TEAM_FINETUNE_SCALED), "--init-leader",
                                                  str(REFERENCE_TEAM)]).cfg == cfg
    _, y = clone_followers.collect_episode((clone_followers.collection_config(env_config, 2.0), 8001, 0.3))
    assert 0.2 < np.abs(y).max() < 1.0  # the largest entry: the unit used, and nothing at the clip (1)


def test_collection_and_validation_seeds_stay_below_the_held_out_ones(capsys):
    for argv, message in ((["--seed-start", "8990", "--episodes", "20"], "below 9000"),
                          (["--validate-episodes", "1001"], "held-out")):
        with pytest.raises(SystemExit):
            clone_followers.parse_args(argv)
        assert message in capsys.readouterr().err


def test_the_fit_regresses_the_modules_mean_onto_a_known_function():
    """The regression reaches a smooth function of the observation, entry by entry, the small
    entries (an action's weight share is 0.015) as well as the large."""
    import torch

    rng = np.random.default_rng(0)
    x = rng.normal(size=(6000, 28)).astype(np.float32)
    y = np.stack([0.3 * np.tanh(x[:, 0]), 0.015 + 0.01 * x[:, 1], -0.2 * x[:, 2] * 0.5,
                  0.05 * x[:, 3], np.zeros(len(x)), 0.1 * np.sin(x[:, 4])], axis=1).astype(np.float32)
    module = clone_followers.build_module({"fcnet_hiddens": [64, 64], "fcnet_activation": "tanh"}, 28, 6)
    report = clone_followers.fit(module, x, y, epochs=120, seed=0)
    assert min(report["r2"][:4]) > 0.85 and report["r2"][5] > 0.6
    with torch.no_grad():
        mean = module.forward_train({"obs": torch.as_tensor(x[:500])})["action_dist_inputs"][:, :6].numpy()
    assert abs(mean[:, 1].mean() - 0.015) < 0.002  # the share's scale of bias, kept


@ON_ONE_WORKER
def test_a_run_starts_from_the_clone_its_network_and_its_observation_statistics(tiny_clone, tmp_path, capsys):
    clone = tiny_clone
    meta = json.loads((clone / "clone.json").read_text())
    assert meta["collection"]["seeds"] == [8000, 8001] and set(meta["validation"]) == {
        "clone + PPC leader", "paper's followers + PPC leader"}
    state, stats = clone_followers.load_clone(clone)
    cfg = read_config(WRENCH_TEAM, "training")
    cfg["training"]["lr"] = 1e-6
    cfg["frozen_roles"] = ["follower"]  # the clone acts, never trained: its weights stay exactly
    tiny = _tiny(cfg, tmp_path / "tiny.yml")
    out = tmp_path / "run"
    assert train_multiagent.main(["--roles", "follower", "leader", "--iterations", "1", "--num-env-runners", "0",
                                  "--num-cpus", "1", "--init-followers", str(clone),
                                  "--config", tiny, "--out", str(out)]) == 0
    final = out / "checkpoints" / "final"
    trained = pickle.load(open(final / "learner_group" / "learner" / "rl_module" / "follower" / "module_state.pkl",
                               "rb"))
    for key in ("encoder.actor_encoder.net.mlp.0.weight", "pi.net.mlp.0.weight", "pi.net.mlp.0.bias"):
        np.testing.assert_array_equal(trained[key], state[key])
    np.testing.assert_allclose(trained["pi.log_std"], cfg["log_std_init"]["follower"], atol=1e-3)
    from ray.rllib.utils.filter import RunningStat

    connectors = final / "env_runner" / "env_to_module_connector" / "PerAgentMeanStdFilter" / "state.pkl"
    filters = {a: RunningStat.from_state(s["running_stats"][0]) for a, s in pickle.load(open(connectors, "rb")).items()}
    sampled = filters["leader_0"].n  # the leader's filter saw the run's steps alone
    for agent in ("follower_0", "follower_1"):  # each follower's, the clone's data and then the same steps
        assert filters[agent].n == int(stats["count"]) + sampled
    run_meta = json.loads((out / "run.json").read_text())
    assert run_meta["init_followers"] == str(clone)
    # evaluate_multiagent.py --learned follower: the run's followers beside the paper's leader as an agent
    from coopenv.lab import evaluate_multiagent

    assert evaluate_multiagent.main(["--run", str(out), "--learned", "follower", "--episodes", "1", "--no-baseline",
                                     "--out", str(tmp_path / "eval")]) == 0
    row = json.loads((tmp_path / "eval" / "results.json").read_text())["episodes"]["learned follower"][0]
    direct = evaluate_multiagent.run_episode(evaluate_multiagent.episode_env_config(run_meta["env_config"]), 10000,
                                             {"follower": train_multiagent.load_policies(final)["follower"]})
    assert {k: v for k, v in row.items() if k != "wall_seconds"} == json.loads(json.dumps(
        {k: v for k, v in direct.items() if k != "wall_seconds"}))
    # what the clone cannot start
    damping = train_multiagent.CONFIG_DIR / "rllib_reach_team.yml"
    for argv, message in ((["--roles", "leader"], "followers must learn"),
                          (["--roles", "follower", "leader", "--config", str(damping)], "follower_action"),
                          (["--roles", "follower", "leader", "--resume", str(out)], "new run")):
        with pytest.raises(SystemExit):
            train_multiagent.experiment_from_argv([*argv, "--init-followers", str(clone)])
        assert message in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_multiagent.experiment_from_argv(["--roles", "follower", "leader", "--config", str(WRENCH_TEAM),
                                     "--init-followers", str(tmp_path)])
    assert "is neither a clone (module_state.pkl and observation_stats.npz) nor a checkpoint" in capsys.readouterr().err


def test_frozen_roles_are_learned_roles_started_from_a_clone_and_leave_one_to_train(tmp_path, capsys):
    assert train_multiagent.frozen_roles({"frozen_roles": ["follower"]}, ["follower", "leader"]) == ["follower"]
    assert train_multiagent.frozen_roles({}, ["leader"]) == []
    with pytest.raises(ValueError, match="no role left"):
        train_multiagent.frozen_roles({"frozen_roles": ["follower"]}, ["follower"])
    with pytest.raises(ValueError, match="learned roles"):
        train_multiagent.frozen_roles({"frozen_roles": ["follower"]}, ["leader"])
    cloned = train_multiagent.CONFIG_DIR / "rllib_reach_team_cloned.yml"
    with pytest.raises(SystemExit):  # a frozen role with nothing to start it from
        train_multiagent.experiment_from_argv(["--roles", "follower", "leader", "--config", str(cloned)])
    assert "starts from --init-followers" in capsys.readouterr().err


def test_role_training_overrides_one_learning_roles_training_and_refuses_the_rest():
    out = train_multiagent.role_training({"role_training": {"follower": {"lr": 3e-5}}}, ["follower", "leader"])
    assert out == {"follower": {"lr": 3e-5}}
    assert train_multiagent.role_training({}, ["leader"]) == {}
    with pytest.raises(ValueError, match="'follower' is not a learning role"):
        train_multiagent.role_training({"role_training": {"follower": {"lr": 1e-5}}}, ["leader"])
    with pytest.raises(ValueError, match="role_training.leader"):
        train_multiagent.role_training({"role_training": {"leader": {"learning_rate": 1e-5}}}, ["leader"])


@pytest.mark.slow
def test_the_reference_team_with_no_analytic_controller_meets_the_targets_on_held_out_tasks():
    """train/reference/rllib_team_cloned (raw-wrench followers cloned from the paper's, a leader
    learned by PPO beside them; policies and filter only) on held-out seeds 30000-30009: no law
    runs inside the env, >= 8 of 10 tasks met, each follower's load share in 0.8-1.2, after the
    release the slab at rest (< 0.01 m/s) within 5 cm of where the leader let go, the squeeze within
    twice the paper's followers' (2.08 N beside PPC), the leader's force far below the team's learned
    without its cost (0.47 of 64 N). Measured: 10 of 10, every follower target, 3.2 N, 0.065 of the
    leader's limit, load share 0.95-0.99, drift at most 2.5 cm."""

    from coopenv.lab import evaluate_multiagent

    reference = REFERENCE_TEAM
    meta = json.loads((reference / "run.json").read_text())
    assert meta["roles"] == ["follower", "leader"] and meta["env_config"]["baseline_roles"] == []
    assert meta["env_config"]["follower_action"] == "wrench" and meta["hyperparameters"]["frozen_roles"] == ["follower"]
    penv = train_multiagent.parallel_env_for(meta["env_config"])
    assert not penv.follower_laws_inside  # no analytic controller inside: every wrench is a policy's
    penv.close()
    assert_team_targets(evaluate_multiagent.run_episodes(meta["env_config"], range(30_000, 30_010), reference, jobs=2))


def _module_state(checkpoint, role="follower"):
    return pickle.load(open(checkpoint / "learner_group" / "learner" / "rl_module" / role / "module_state.pkl", "rb"))


def _optimizer_lr(checkpoint, role="follower"):
    state = pickle.load(open(checkpoint / "learner_group" / "learner" / "state.pkl", "rb"))
    return state["optimizer"][f"{role}_default_optimizer"]["state"]["param_groups"][0]["lr"]


@ON_ONE_WORKER
def test_critic_warmup_holds_the_clones_actor_while_its_critic_learns_then_releases_it(tiny_clone, tmp_path):
    """rllib_reach_team_finetune.yml: the followers from a clone, the leader from a finished team's
    checkpoint (frozen, its own log std and filter statistics kept). In the held iteration the
    followers' actor (its encoder, the Gaussian's head, the log std) stays the clone's bit for bit
    while their critic moves; the next iteration trains both; the leader never moves. After each
    iteration the learner holds the lr schedule's value at the env steps sampled so far, the lr of
    the next update (:func:`train_multiagent.iteration_lr`)."""
    from ray.rllib.utils.filter import RunningStat

    from coopenv.lab.rllib_learners import CRITIC_PARAMETER_PREFIXES

    state, _ = clone_followers.load_clone(tiny_clone)
    leader_state, leader_stats = train_multiagent.checkpoint_role(REFERENCE_TEAM, "leader")
    cfg = read_config(TEAM_FINETUNE, "training")
    cfg["training"]["lr"] = [[0, 1e-3], [256, 5e-4], [1024, 1e-4]]  # 256 env steps an iteration (_tiny)
    cfg["critic_warmup"] = {"follower": 1}
    out = tmp_path / "run"
    assert train_multiagent.main(["--roles", "follower", "leader", "--iterations", "2", "--num-env-runners", "0",
                                  "--num-cpus", "1", "--checkpoint-every", "1", "--init-followers", str(tiny_clone),
                                  "--init-leader", str(REFERENCE_TEAM), "--config", _tiny(cfg, tmp_path / "tiny.yml"),
                                  "--out", str(out)]) == 0
    held, released = (_module_state(out / "checkpoints" / name) for name in ("iter_1", "iter_2"))
    critic = [k for k in state if k.startswith(CRITIC_PARAMETER_PREFIXES)]
    actor = [k for k in state if k not in critic and k != "pi.log_std"]
    assert critic and actor and all(k.startswith(("encoder.actor_encoder.", "pi.")) for k in actor)
    for key in actor:
        np.testing.assert_array_equal(held[key], state[key])
    np.testing.assert_allclose(held["pi.log_std"], cfg["log_std_init"]["follower"], atol=1e-6)
    assert any(not np.array_equal(held[k], state[k]) for k in critic)
    assert any(not np.array_equal(released[k], held[k]) for k in [*actor, "pi.log_std"])
    leader = _module_state(out / "checkpoints" / "iter_2", "leader")
    for key, value in leader_state.items():  # frozen, and its log std the checkpoint's, not log_std_init's
        np.testing.assert_array_equal(leader[key], value)
    connectors = out / "checkpoints" / "iter_2" / "env_runner" / "env_to_module_connector"
    filters = pickle.load(open(connectors / "PerAgentMeanStdFilter" / "state.pkl", "rb"))
    seen = RunningStat.from_state(filters["leader_0"]["running_stats"][0]).n
    assert seen > leader_stats["count"]  # the checkpoint's statistics, then this run's steps
    for name, following in (("iter_1", 2), ("iter_2", 3)):  # the lr the learner keeps for the next update
        assert _optimizer_lr(out / "checkpoints" / name) == pytest.approx(
            train_multiagent.iteration_lr(cfg["training"]["lr"], following, 256))
    meta = json.loads((out / "run.json").read_text())
    assert [row["actors_held"] for row in meta["iterations"]] == [["follower"], []]
    assert meta["init_leader"] == str(REFERENCE_TEAM)


def test_init_leader_needs_a_learning_leader_a_checkpoint_with_one_and_matching_features(tmp_path, capsys):
    for argv, message in ((["--roles", "follower"], "leader must learn"),
                          (["--roles", "follower", "leader", "--init-leader", str(tmp_path)], "no leader module"),
                          (["--roles", "follower", "leader", "--resume", str(tmp_path)], "new run")):
        argv = argv if "--init-leader" in argv else [*argv, "--init-leader", str(REFERENCE_TEAM)]
        with pytest.raises(SystemExit):
            train_multiagent.experiment_from_argv([*argv, "--config", str(TEAM_FINETUNE)])
        assert message in capsys.readouterr().err
    cfg = read_config(TEAM_FINETUNE, "training")
    del cfg["env_kwargs"]["leader_wrapper"]  # the leader's raw observation, not the features it learned on
    (tmp_path / "raw.yml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(SystemExit):
        train_multiagent.experiment_from_argv(["--roles", "follower", "leader", "--config", str(tmp_path / "raw.yml"),
                                     "--init-leader", str(REFERENCE_TEAM)])
    assert "leader_wrapper must match" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a frozen leader with nothing to start it from
        train_multiagent.experiment_from_argv(["--roles", "follower", "leader", "--config", str(TEAM_FINETUNE)])
    assert "none for ['leader']" in capsys.readouterr().err


def test_critic_warmup_is_a_trained_roles_positive_count_with_separate_critic_layers():
    warmup = train_multiagent.critic_warmup
    cfg = {"model": {"vf_share_layers": False}}
    assert warmup({**cfg, "critic_warmup": {"follower": 3}}, ["follower"]) == {"follower": 3}
    assert warmup(cfg, ["leader"]) == {}
    assert train_multiagent.actors_held({"follower": 3, "leader": 1}, 2) == ["follower"]
    assert train_multiagent.actors_held({"follower": 3}, 4) == []
    for bad, message in (({"leader": 3}, "not a trained role"), ({"follower": 0}, "critic_warmup.follower"),
                         ({"follower": 2.5}, "critic_warmup.follower"), ({"follower": True}, "critic_warmup.follower"),
                         ([3], "mapping")):
        with pytest.raises(ValueError, match=message):
            warmup({**cfg, "critic_warmup": bad}, ["follower"])
    with pytest.raises(ValueError, match="not a trained role"):  # a frozen role has no actor to release
        warmup({**cfg, "critic_warmup": {"follower": 2}, "frozen_roles": ["follower"]}, ["follower", "leader"])
    with pytest.raises(ValueError, match="vf_share_layers"):
        warmup({"model": {"vf_share_layers": True}, "critic_warmup": {"follower": 2}}, ["follower"])


def test_a_released_actor_updates_at_the_schedules_lr_for_the_steps_sampled_before_it():
    """RLlib's learner sets an update's lr after the previous update, from the env steps sampled
    so far: iteration k updates at the schedule's value at (k - 1) batches. The committed fine-tune
    releases its followers' actor after 10 iterations of 4000 env steps at the tenth (3e-5); a drop
    placed inside the released iteration (40k-44k, the earlier config) is refused by name."""
    iteration_lr = train_multiagent.iteration_lr
    schedule = [[0, 1e-3], [8000, 1e-3], [12000, 1e-4]]
    assert [iteration_lr(schedule, k, 4000) for k in (1, 3, 4, 5)] == pytest.approx([1e-3, 1e-3, 1e-4, 1e-4])
    assert iteration_lr(schedule, 4, 2000) == pytest.approx(1e-3)  # 6000 env steps: not yet dropping
    assert iteration_lr(2e-4, 7, 4000) == 2e-4
    cfg = read_config(TEAM_FINETUNE, "training")
    warmup, batch = cfg["critic_warmup"]["follower"], cfg["training"]["train_batch_size_per_learner"]
    assert train_multiagent.critic_warmup(cfg, ["follower", "leader"]) == {"follower": warmup}
    assert iteration_lr(cfg["training"]["lr"], warmup, batch) == pytest.approx(3e-4)  # the last held iteration
    assert iteration_lr(cfg["training"]["lr"], warmup + 1, batch) == pytest.approx(3e-5)  # the first released
    cfg["training"]["lr"] = [[0, 3e-4], [40000, 3e-4], [44000, 3e-5]]
    with pytest.raises(ValueError, match=r"critic_warmup.follower: the lr schedule .* point at 44000 env steps"):
        train_multiagent.critic_warmup(cfg, ["follower", "leader"])
    cfg["role_training"] = {"follower": {"lr": 3e-5}}  # a role's own lr overrides the team's schedule
    assert train_multiagent.critic_warmup(cfg, ["follower", "leader"]) == {"follower": warmup}


@ON_ONE_WORKER
def test_compare_followers_measures_a_checkpoints_followers_against_the_clone(tiny_clone, tmp_path):
    from coopenv.lab import compare_followers

    out = tmp_path / "compare.json"
    assert compare_followers.main(["--clone", str(tiny_clone), "--checkpoints", str(REFERENCE_TEAM),
                                   "--seeds", "9000", "--release-seconds", "2", "--jobs", "1", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    row = report["checkpoints"][str(REFERENCE_TEAM)]
    assert report["observations"] > 100 and report["seeds"] == [9000]
    rms, bias = np.array(row["rms_change"]), np.array(row["mean_change"])
    assert np.all(np.isfinite(rms)) and np.all(rms >= np.abs(bias) - 1e-12)
    assert rms.max() > 0  # two different fits of the paper's followers
    assert np.isfinite(row["implied_release_speed_m_s"]) and row["implied_release_speed_m_s"] >= 0
    leader_only = ROOT / "train" / "reference" / "rllib_leader"
    with pytest.raises(ValueError, match="has no follower module"):
        compare_followers.main(["--clone", str(tiny_clone), "--checkpoints", str(leader_only), "--seeds", "9000",
                                "--release-seconds", "2", "--jobs", "1"])


REFERENCE_FOLLOWERS = ROOT / "train" / "reference" / "rllib_followers"
FOLLOWER_DR = train_multiagent.CONFIG_DIR / "rllib_reach_follower_dr.yml"


@ON_ONE_WORKER
def test_init_followers_from_a_trained_run_keeps_its_network_log_std_and_statistics(tmp_path):
    """``--init-followers CHECKPOINT`` (the fine-tune of the domain-randomised followers): the trained
    run's actor and log std, not ``log_std_init``, and its filter's statistics before this run's steps."""
    from ray.rllib.utils.filter import RunningStat

    state, stats = train_multiagent.checkpoint_role(REFERENCE_FOLLOWERS, "follower")
    cfg = read_config(FOLLOWER_DR, "training")
    cfg["critic_warmup"] = {"follower": 2}  # the actor held through the run: what it started from is what it saved
    out = tmp_path / "run"
    assert train_multiagent.main(["--roles", "follower", "--iterations", "1", "--num-env-runners", "0",
                                  "--num-cpus", "1", "--checkpoint-every", "1", "--init-followers",
                                  str(REFERENCE_FOLLOWERS), "--config", _tiny(cfg, tmp_path / "tiny.yml"),
                                  "--out", str(out)]) == 0
    held = _module_state(out / "checkpoints" / "iter_1")
    actor = [k for k in state if k.startswith(("encoder.actor_encoder.", "pi."))]
    assert "pi.log_std" in actor and float(np.max(state["pi.log_std"])) != cfg["log_std_init"]
    for key in actor:
        np.testing.assert_array_equal(held[key], state[key])
    connectors = out / "checkpoints" / "iter_1" / "env_runner" / "env_to_module_connector"
    filters = pickle.load(open(connectors / "PerAgentMeanStdFilter" / "state.pkl", "rb"))
    seen = RunningStat.from_state(filters["follower_0"]["running_stats"][0]).n
    assert seen > stats["count"]
    meta = json.loads((out / "run.json").read_text())
    assert meta["started_from_checkpoint"] == ["follower"] and meta["init_followers"] == str(REFERENCE_FOLLOWERS)
    assert meta["env_config"]["perturbation"]["randomize_levels"] is True


def test_a_follower_start_must_match_the_envs_observation_and_action():
    class Env:
        def observation_space(self, agent):
            return np.zeros(28)[:, None]  # shape (28, 1): only shape[0] is read

        def action_space(self, agent):
            return np.zeros(6)[:, None]

    stats = {"mean": np.zeros(28), "std": np.ones(28), "count": 5}
    train_multiagent.check_role_start(({"pi.log_std": np.zeros(6)}, stats), "follower", Env())
    with pytest.raises(ValueError, match="--init-followers: the checkpoint's follower observes 27 entries, "
                                         "this config's 28"):
        train_multiagent.check_role_start(({}, {**stats, "mean": np.zeros(27)}), "follower", Env())
    with pytest.raises(ValueError, match="acts with 2 entries, this config's 6 .its follower_action must match"):
        train_multiagent.check_role_start(({"pi.log_std": np.zeros(2)}, stats), "follower", Env())

"""Learning from demonstrations (train/imitate.py): BC, DAgger and BC -> PPO save train_leader.py
runs that evaluate.py and load_leader take; the clone fits the expert it copies."""

import json

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # collects and trains
minari = pytest.importorskip("minari")


@pytest.fixture()
def demos(tmp_path, monkeypatch):
    from coopenv import datasets

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    datasets.collect("ppc", "reach", episodes=2, dataset_id="coopenv/reach-ppc-v0", seed_start=60, jobs=2,
                     progress=False)
    return "coopenv/reach-ppc-v0"


def _run(tmp_path, *argv):
    from coopenv.lab import imitate

    return imitate.imitate(imitate.parse_args([*argv, "--out", str(tmp_path / "out")]))


def test_behaviour_cloning_fits_the_expert_and_saves_a_run_that_acts(tmp_path, demos):
    from coopenv.lab.common import load_leader

    run = _run(tmp_path, "--method", "bc", "--task", "reach", "--dataset", demos, "--epochs", "20")
    assert run["method"] == "bc" and run["demonstration_episodes"] == 2 and run["timesteps"] == 0
    ds = minari.load_dataset(demos)
    actions = np.concatenate([ep.actions for ep in ds.iterate_episodes()])
    # the clone explains most of the expert's action variance on its own demonstrations
    assert run["fit"]["action_mse"] < 0.2 * actions.var(axis=0).sum() / actions.shape[1]
    predict, meta = load_leader(tmp_path / "out")
    ep = next(ds.iterate_episodes())
    action = predict(ep.observations[40])
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)
    assert json.loads((tmp_path / "out" / "run.json").read_text())["wrapper"] == "target_relative"


def test_dagger_adds_the_expert_labels_of_the_clones_own_states(tmp_path, demos):
    run = _run(tmp_path, "--method", "dagger", "--task", "reach", "--dataset", demos, "--epochs", "3",
               "--rounds", "2", "--dagger-episodes", "2")
    rounds = run["dagger_rounds"]
    assert [r["beta"] for r in rounds] == [0.5, 0.25]
    assert rounds[1]["samples"] == run["fit"]["samples"] + rounds[0]["new_samples"] + rounds[1]["new_samples"]


def test_dagger_with_the_replanning_expert_records_it(tmp_path, demos):
    """--expert replan labels with coopenv.envs.ReplanningLeader (PPC planned again, as via-point
    funnels, from a clone's state outside the funnel); the run says which expert and threshold it
    used."""
    run = _run(tmp_path, "--method", "dagger", "--task", "reach", "--dataset", demos, "--epochs", "2",
               "--round-epochs", "1", "--rounds", "1", "--dagger-episodes", "2", "--expert", "replan",
               "--off-plan", "0.5")
    saved = json.loads((tmp_path / "out" / "run.json").read_text())
    assert saved["expert"] == run["expert"] == "replan" and saved["off_plan"] == 0.5
    assert run["dagger_rounds"][0]["new_samples"] > 0


def test_dagger_checkpoints_each_round_for_the_learning_curve(tmp_path, demos):
    """--checkpoints: the clone after BC and after each round, at the env steps behind it, laid out
    as train_leader.py's checkpoints (what train/curves.py reads); --net-arch sizes the policy."""
    import csv

    from coopenv.lab.common import load_leader

    run = _run(tmp_path, "--method", "dagger", "--task", "reach", "--dataset", demos, "--epochs", "2",
               "--round-epochs", "1", "--rounds", "2", "--dagger-episodes", "2", "--checkpoints",
               "--net-arch", "32", "32")
    folder = tmp_path / "out" / "checkpoints"
    with open(folder / "clock.csv") as fh:
        rows = list(csv.DictReader(fh))
    steps = [int(r["timesteps"]) for r in rows]
    assert steps == [run["fit"]["samples"], run["dagger_rounds"][0]["samples"], run["dagger_rounds"][1]["samples"]]
    walls = [float(r["wall_seconds"]) for r in rows]
    assert walls == sorted(walls) and walls[-1] <= run["wall_seconds"]
    for k in steps:
        assert (folder / f"model_{k}_steps.zip").is_file() and (folder / f"model_vecnormalize_{k}_steps.pkl").is_file()
    assert run["hyperparameters"]["policy_kwargs"]["net_arch"] == [32, 32]
    from stable_baselines3 import PPO

    policy = PPO.load(tmp_path / "out" / "model.zip", device="cpu").policy
    assert [m.out_features for m in policy.mlp_extractor.policy_net if hasattr(m, "out_features")] == [32, 32]
    predict, _ = load_leader(tmp_path / "out")
    ep = next(minari.load_dataset(demos).iterate_episodes())
    assert predict(ep.observations[10]).shape == (6,)
    # coopenv curves runs each checkpoint (its own model and statistics), not the final model
    from coopenv.lab.curves import curve

    points = curve(tmp_path / "out", [10_000])
    assert [p["timesteps"] for p in points] == steps and all(p["episodes"] == 1 for p in points)


def test_bc_then_ppo_trains_on_from_the_clone(tmp_path, demos):
    run = _run(tmp_path, "--method", "bc-ppo", "--task", "reach", "--dataset", demos, "--epochs", "2",
               "--ppo-steps", "1024")
    assert run["timesteps"] == 1024 and run["n_envs"] == 2


def test_a_dataset_of_another_env_is_refused(tmp_path, demos):
    with pytest.raises(ValueError, match="recorded on"):
        _run(tmp_path, "--method", "bc", "--task", "sequence", "--dataset", demos)

"""Minari datasets of the leader's view (coopenv.datasets): collected by PPC, loaded by Minari,
replayed bit for bit through recover_environment()."""

import json

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from coopenv import datasets  # noqa: E402


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("minari")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MINARI_DATASETS_PATH", str(path))
        yield path


@pytest.fixture(scope="module")
def reach(store):
    """One dataset for the module (collected once; the append test, last, adds to it)."""
    return datasets.collect("ppc", "reach", episodes=3, dataset_id="coopenv/reach-ppc-v0", seed_start=40, jobs=2,
                            progress=False)


def test_a_collected_dataset_loads_with_minari_and_holds_the_leaders_view(reach, store):
    ds = minari.load_dataset("coopenv/reach-ppc-v0")
    assert ds.total_episodes == 3 and (store / "coopenv" / "reach-ppc-v0").is_dir()
    assert datasets.episode_seeds(ds) == [40, 41, 42]
    assert ds.spec.env_spec.id == "CoopManipReach-v0" and ds.spec.env_spec.kwargs["task"] == "reach"
    for ep in ds.iterate_episodes():
        T = len(ep)
        assert ep.observations.shape == (T + 1, 36) and ep.actions.shape == (T, 6)
        assert np.all(np.abs(ep.actions) <= 1.0)
        assert ep.terminations[-1] or ep.truncations[-1]
        assert set(ep.infos) == set(datasets.INFO_KEYS) and ep.infos["robustness"].shape == (T + 1,)
        # PPC meets these training-seed tasks: the robustness at the end is positive and final
        assert ep.infos["robustness_final"][-1] and ep.infos["robustness"][-1] > 0


def test_every_episode_replays_bit_for_bit_through_recover_environment(reach):
    assert datasets.replay("coopenv/reach-ppc-v0") == 3


def test_a_changed_action_is_caught_by_the_replay(reach):
    ds = minari.load_dataset("coopenv/reach-ppc-v0")
    ep = next(ds.iterate_episodes([1]))

    class Tampered:  # the dataset with one action changed
        def __init__(self, ds):
            self.ds, self.storage = ds, ds.storage

        def recover_environment(self):
            return self.ds.recover_environment()

        def iterate_episodes(self, indices=None):
            ep.actions[30] = np.clip(ep.actions[30] + 0.5, -1, 1)
            yield ep

    with pytest.raises(AssertionError, match="after step 30"):
        datasets.replay(Tampered(ds))


def test_the_command_line_collects_and_replays(store, capsys):
    assert datasets.main(["collect", "--task", "reach", "--episodes", "1", "--seed-start", "7", "--no-progress",
                          "--out", "coopenv/cli-v0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dataset_id"] == "coopenv/cli-v0" and out["episodes"] == 1 and out["steps"] > 100
    assert datasets.main(["replay", "coopenv/cli-v0"]) == 0
    assert "1 episodes replayed" in capsys.readouterr().out


def test_a_bad_policy_is_refused_before_any_episode_runs(store):
    with pytest.raises(ValueError, match="model.zip"):
        datasets.collect("runs/no-such-model", "reach", episodes=1, progress=False)


def test_parallel_env_episodes_round_trip_through_hdf5_and_replay(tmp_path):
    from coopenv import multiagent_data

    path = multiagent_data.record_parallel(tmp_path / "team.h5", {"task": "reach", "n_followers": 2}, episodes=2,
                                           seed_start=5)
    meta, episodes = multiagent_data.load_parallel(path)
    assert meta["agents"] == ["follower_0", "follower_1", "leader_0"] and meta["policy"] == "baseline"
    assert [e["seed"] for e in episodes] == [5, 6]
    ep = episodes[0]
    T = len(ep["state"]) - 1
    assert T > 100 and ep["state"].shape == (T + 1, 69) and ep["robustness"][-1] > 0
    assert ep["agents"]["follower_0"]["observations"].shape == (T + 1, 28)
    assert ep["agents"]["leader_0"]["actions"].shape == (T, 6) and ep["agents"]["leader_0"]["rewards"].shape == (T,)
    assert multiagent_data.replay_parallel(path) == 2


def test_a_file_of_another_layout_is_refused(tmp_path):
    import h5py

    from coopenv import multiagent_data

    with h5py.File(tmp_path / "x.h5", "w") as fh:
        fh.attrs["format"] = "something else"
    with pytest.raises(ValueError, match="not a coopenv-parallel-episodes-v1 file"):
        multiagent_data.load_parallel(tmp_path / "x.h5")


def test_episodes_append_to_a_dataset_of_the_same_env_only(reach):
    ds = datasets.collect("ppc", "reach", episodes=1, dataset_id="coopenv/reach-ppc-v0", seed_start=50,
                          progress=False, append=True)
    assert ds.total_episodes == 4 and datasets.episode_seeds(ds)[-1] == 50
    with pytest.raises(ValueError, match="exists"):
        datasets.collect("ppc", "reach", episodes=1, dataset_id="coopenv/reach-ppc-v0", progress=False)
    with pytest.raises(ValueError, match="recorded on"):
        datasets.collect("ppc", "sequence", episodes=1, dataset_id="coopenv/reach-ppc-v0", progress=False,
                         append=True)

"""Hyperparameter files by composition: a base and each file's difference, found from any install."""

from pathlib import Path

import pytest
import yaml

from coopenv.lab.configs import CONFIG_DIR, compose, config_file, read_config
from coopenv.lab.rllib_common import default_config, load_config

ROOT = Path(__file__).resolve().parents[2]


def _leaves(cfg, prefix=""):
    for key, value in cfg.items():
        if isinstance(value, dict) and value:
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def test_compose_merges_mappings_replaces_the_rest_and_shares_nothing():
    base = {"a": {"x": 1, "y": [1, 2]}, "b": 2}
    out = compose(base, {"a": {"y": [3]}, "c": 4})
    assert out == {"a": {"x": 1, "y": [3]}, "b": 2, "c": 4}
    out["a"]["x"] = 99
    assert base["a"]["x"] == 1


def test_a_file_names_its_base_and_unsets_keys_of_it(tmp_path):
    (tmp_path / "root.yml").write_text("training: {lr: 1}\nenv_kwargs: {a: 1, b: 2}\n")
    (tmp_path / "mid.yml").write_text("base: root.yml\nunset: [env_kwargs.b]\nenv_kwargs: {c: 3}\n")
    (tmp_path / "top.yml").write_text("base: mid.yml\ntraining: {lr: 2}\n")
    assert read_config(tmp_path / "top.yml", "training") == {"training": {"lr": 2}, "env_kwargs": {"a": 1, "c": 3}}


@pytest.mark.parametrize("text, match", [
    ("base: nowhere.yml\n", "neither beside it nor a packaged config"),
    ("base: 3\n", "base must name"),
    ("unset: [a]\n", "unset needs a base"),
    ("base: root.yml\nunset: [env_kwargs.zzz]\n", "its base has no such key"),
    ("base: root.yml\nunset: env_kwargs.a\n", "unset must list"),
    ("base: loop.yml\n", "a cycle"),
    ("- a list\n", "must be a mapping"),
])
def test_bad_bases_are_refused_by_name(tmp_path, text, match):
    (tmp_path / "root.yml").write_text("training: {lr: 1}\nenv_kwargs: {a: 1}\n")
    (tmp_path / "loop.yml").write_text("base: loop.yml\n")
    (tmp_path / "bad.yml").write_text(text)
    with pytest.raises(ValueError, match=match):
        read_config(tmp_path / "bad.yml", "training")


def test_a_file_outside_the_package_can_build_on_a_packaged_base(tmp_path):
    (tmp_path / "mine.yml").write_text("base: rllib_reach_leader.yml\nlog_std_init: -2.0\n")
    cfg = read_config(tmp_path / "mine.yml", "training")
    assert cfg["log_std_init"] == -2.0 and cfg["observation_filter"] == {"clip": 10.0}


@pytest.mark.parametrize("path", sorted((ROOT / "train" / "configs").glob("*.yml")), ids=lambda p: p.name)
def test_each_committed_file_states_only_how_it_differs_from_its_base(path):
    raw = yaml.safe_load(path.read_text())
    assert path.read_text().startswith("#"), "a config says what it is for in its first line"
    assert config_file(path.name).read_bytes() == path.read_bytes()  # the packaged copy is the checkout's
    if "base" not in raw:
        return
    base = read_config(path.parent / raw["base"])
    base_leaves = dict(_leaves(base))
    own = {k: v for k, v in raw.items() if k not in ("base", "unset")}
    repeated = [key for key, value in _leaves(own) if key in base_leaves and base_leaves[key] == value]
    assert repeated == [], f"{path.name} repeats its base's {repeated}"


def test_each_role_set_trains_with_its_own_config_when_none_is_named():
    assert default_config("reach", ["leader"]).name == "rllib_reach_leader.yml"
    assert default_config("reach", ["follower"]).name == "rllib_reach_follower.yml"
    assert default_config("reach", ["leader", "follower"]).name == "rllib_reach_team.yml"
    assert load_config("reach", roles=["leader"]) == read_config(CONFIG_DIR / "rllib_reach_leader.yml", "training")
    assert "residual_force_limit" not in load_config("reach", roles=["follower"])["env_kwargs"]

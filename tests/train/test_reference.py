"""The committed reference leaders still load and act with the current code and observation layout."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "train" / "reference"


@pytest.mark.slow
@pytest.mark.parametrize("task", ["reach", "sequence"])
def test_reference_meets_most_held_out_tasks(task):
    """>= 8 of 10 held-out seeds never used in training, tuning or the README's tables."""
    from train.evaluate import model_source, run_episodes

    source = model_source(REFERENCES / f"ppo_{task}")
    meta = source[0]
    assert meta["task"] == task and meta["wrapper"] == "target_relative"
    requests = [(meta["env_id"], seed, "reference", source, meta.get("env_kwargs")) for seed in range(30_000, 30_010)]
    episodes = run_episodes(requests, jobs=2)
    satisfied = sum(e["satisfied"] for e in episodes)
    assert satisfied >= 8, [(e["seed"], round(e["robustness"], 3), e["termination"]) for e in episodes]

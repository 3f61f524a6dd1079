"""The committed reference leader still loads and acts with the current code and observation layout."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "train" / "reference" / "ppo_reach"


@pytest.mark.slow
def test_reach_reference_meets_most_held_out_tasks():
    from train.common import load_leader
    from train.evaluate import run_episode

    predict, meta = load_leader(REFERENCE)
    assert meta["task"] == "reach" and meta["wrapper"] == "target_relative"
    kwargs = meta.get("env_kwargs")
    episodes = [run_episode(meta["env_id"], seed, "reference", predict, kwargs) for seed in range(30_000, 30_010)]
    satisfied = sum(e["satisfied"] for e in episodes)
    assert satisfied >= 8, [(e["seed"], round(e["robustness"], 3), e["termination"]) for e in episodes]

"""The committed reference leaders still load and act with the current code and observation layout."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "train" / "reference"


#: (folder, task family, observation wrapper): PPO on the funnel fragment and on either, DAgger
#: from the extended compiler's PPC on avoid, until and the mixture (docs/stl-tasks.md)
LEADERS = [("ppo_reach", "reach", "target_relative"), ("ppo_sequence", "sequence", "target_relative"),
           ("dagger_avoid", "avoid", "predicates"), ("ppo_either", "either", "predicates"),
           ("dagger_until", "until", "predicates"), ("dagger_mix", "mix", "predicates")]


@pytest.mark.slow
@pytest.mark.parametrize(("folder", "task", "wrapper"), LEADERS, ids=[f for f, _, _ in LEADERS])
def test_reference_meets_most_held_out_tasks(folder, task, wrapper):
    """>= 8 of 10 held-out seeds never used in training, tuning or the README's tables."""
    from coopenv.lab.evaluate import model_source, run_episodes

    source = model_source(REFERENCES / folder)
    meta = source[0]
    assert meta["task"] == task and meta["wrapper"] == wrapper
    requests = [(meta["env_id"], seed, "reference", source, meta.get("env_kwargs")) for seed in range(30_000, 30_010)]
    episodes = run_episodes(requests, jobs=2)
    satisfied = sum(e["satisfied"] for e in episodes)
    assert satisfied >= 8, [(e["seed"], round(e["robustness"], 3), e["termination"]) for e in episodes]

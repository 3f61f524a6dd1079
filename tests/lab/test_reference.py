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
#: what the docs claim for each (seed 0's row: satisfied of 100 held-out tasks, docs/stl-tasks.md,
#: docs/training.md)
CLAIMED = {"ppo_reach": (100, 100), "ppo_sequence": (100, 100), "dagger_avoid": (97, 100), "ppo_either": (100, 100),
           "dagger_until": (100, 100), "dagger_mix": (98, 100)}
EPISODES = 10


def required(claimed: tuple[int, int], episodes: int = EPISODES, alpha: float = 0.05) -> int:
    """The least number of ``episodes`` to meet for the claimed rate to stand: the exact one-sided
    binomial test at ``alpha`` of "the policy meets tasks at the claimed rate k / n". A claim of
    100 % allows no miss; 98 % allows one in 10 (a 98 % policy misses one of ten 18 % of the time,
    two 1.6 %), so fewer than the returned count refutes the docs' figure."""
    from scipy.stats import binom

    k, n = claimed
    count = 0
    while count < episodes and binom.cdf(count, episodes, k / n) <= alpha:
        count += 1
    return count


def test_the_required_count_follows_the_claim():
    assert required((100, 100)) == 10 and required((50, 50)) == 10
    assert required((98, 100)) == 9 and required((97, 100)) == 9
    assert required((80, 100)) == 6 and required((8, 10), 10) == 6 and required((0, 10)) == 0
    # the bar rises with the claim and with the episodes
    assert [required((c, 100)) for c in (70, 80, 90, 95, 99, 100)] == sorted(
        required((c, 100)) for c in (70, 80, 90, 95, 99, 100))
    assert required((95, 100), 100) > required((95, 100), 10) * 5


@pytest.mark.slow
@pytest.mark.parametrize(("folder", "task", "wrapper"), LEADERS, ids=[f for f, _, _ in LEADERS])
def test_reference_meets_most_held_out_tasks(folder, task, wrapper):
    """No fewer tasks met on 10 held-out seeds (never used in training, tuning or the README's
    tables) than the claimed rate allows (:func:`required`)."""
    from coopenv.lab.evaluate import model_source, run_episodes

    source = model_source(REFERENCES / folder)
    meta = source[0]
    assert meta["task"] == task and meta["wrapper"] == wrapper
    requests = [(meta["env_id"], seed, "reference", source, meta.get("env_kwargs"))
                for seed in range(30_000, 30_000 + EPISODES)]
    episodes = run_episodes(requests, jobs=2)
    satisfied = sum(e["satisfied"] for e in episodes)
    assert satisfied >= required(CLAIMED[folder]), [(e["seed"], round(e["robustness"], 3), e["termination"])
                                                    for e in episodes]

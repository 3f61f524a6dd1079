"""The one summary of episode rows the benchmark and the evaluation scripts share."""

import math

import pytest

from coopenv.lab.metrics import finite_mean, summarise


def _row(seed, robustness, satisfied, **extra):
    return {"seed": seed, "robustness": robustness, "satisfied": satisfied, "termination": None, "effort_N": 2.0,
            **extra}


def test_the_summary_counts_satisfaction_failures_and_constraints():
    rows = [_row(0, 0.1, True, constraint_cost=0.0, constraint_margin=0.2),
            _row(1, -0.2, False, constraint_cost=1.0, constraint_margin=-0.05),
            {**_row(2, 0.0, False), "termination": "grasp torn"},
            {"seed": 3, "task": "x", "no_baseline": "no sound plan"}]
    s = summarise(rows)
    assert s["episodes"] == 4 and s["no_baseline"] == 1
    assert s["satisfaction_rate"] == pytest.approx(1 / 3) and s["failures"] == 1
    assert s["constraint_violations"] == 1 and s["constraint_margin_min"] == -0.05
    assert s["robustness_mean"] == pytest.approx(-0.1 / 3) and s["robustness_min"] == -0.2
    assert s["robustness_ci95"][0] <= s["robustness_mean"] <= s["robustness_ci95"][1]
    assert summarise([{"seed": 0, "no_baseline": "none"}]) == {"episodes": 1, "no_baseline": 1}


def test_means_skip_what_an_episode_did_not_report():
    rows = [_row(0, 0.1, True, effort=0.5, release_speed=0.002), _row(1, 0.1, True, release_speed=math.nan),
            _row(2, 0.1, True, release_speed=None)]
    assert finite_mean(rows, "release_speed") == 0.002 and math.isnan(finite_mean(rows, "load_share"))
    s = summarise(rows)
    assert s["release_speed_mean"] == 0.002 and "load_share_mean" not in s
    # the team rows' effort (a fraction of the limit) stands where a leader row has no effort_N
    team = [{k: v for k, v in r.items() if k != "effort_N"} | {"effort": 0.25} for r in rows]
    assert summarise(team)["effort_mean"] == 0.25

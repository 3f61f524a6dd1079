"""The benchmark under perturbations (--perturb, failure reasons) and coopenv sweep's curves and
breaking levels."""

import json
import math

import pytest

from coopenv.lab import benchmark, sweep
from coopenv.lab.benchmark import FAILURE_REASONS, failure_reason, parse_perturbation
from coopenv.lab.report import update_document


def test_perturb_items_become_a_validated_perturbation_naming_the_bad_field():
    assert parse_perturbation(["slab_force=1.5", "obs_delay=2", "mass_range=0.05:0.2",
                               "slab_force_shape=impulse", "randomize_levels=true"]) == {
        "slab_force": 1.5, "obs_delay": 2, "mass_range": (0.05, 0.2), "slab_force_shape": "impulse",
        "randomize_levels": True}
    assert parse_perturbation([]) == {}
    assert parse_perturbation(["mass_range=0.1"]) == {"mass_range": (0.1, 0.1)}
    for bad, field in (("gravity=2", "gravity"), ("obs_delay=1.5", "obs_delay"), ("slab_force=-1", "slab_force"),
                       ("obs_noise", "obs_noise"), ("randomize_levels=maybe", "randomize_levels")):
        with pytest.raises((ValueError, TypeError), match=field):
            parse_perturbation([bad])


def row(**fields):
    base = {"satisfied": False, "termination": None, "violation_rate": 0.0, "saturation_rate": 0.0,
            "saturated_outside_rate": 0.0, "estimate_error": 0.0}
    return {**base, **fields}


def test_each_failure_reason_is_read_from_the_episode_in_order():
    assert failure_reason(row(satisfied=True)) is None
    assert failure_reason({"no_baseline": "no plan", "satisfied": False}) is None
    assert failure_reason(row(termination="grasp_broken", estimate_error=3.0)) == "grasp_broken"
    outside = {"violation_rate": 0.2, "saturation_rate": 0.1, "saturated_outside_rate": 0.05}
    assert failure_reason(row(estimate_error=-0.5, **outside)) == "limit_reached"
    assert failure_reason(row(estimate_error=-0.5, violation_rate=0.2)) == "estimate_wrong"
    assert failure_reason(row(estimate_error=0.5)) == "estimate_wrong"
    assert failure_reason(row(**outside)) == "limit_reached"
    # at the limit only while inside the funnel: the funnel was left below it
    assert failure_reason(row(violation_rate=0.2, saturation_rate=0.1)) == "funnel_violated_below_limit"
    assert failure_reason(row(saturation_rate=0.1)) == "robustness_not_positive"
    assert failure_reason(row(violation_rate=0.2)) == "funnel_violated_below_limit"
    assert failure_reason(row()) == "robustness_not_positive"
    assert failure_reason(row(estimate_error=None, violation_rate=0.1)) == "funnel_violated_below_limit"
    assert set(FAILURE_REASONS) >= {"estimate_wrong", "limit_reached", "funnel_violated_below_limit"}


def synthetic(rates, name="slab_force", spec="ppc"):
    levels = []
    for level, rate in zip((1.0, 2.0, 4.0), rates):
        failed = round((1 - rate) * 20)
        levels.append({"level": level, "perturbation": {name: level}, "episodes": [],
                       "reasons": {"limit_reached": failed} if failed else {},
                       "summary": {"episodes": 20, "satisfaction_rate": rate, "satisfaction_ci95": [rate - 0.1, rate],
                                   "robustness_mean": rate / 10, "robustness_ci95": [rate / 10 - 0.01, rate / 10]}})
    document = {"schema": sweep.SWEEP_SCHEMA, "suite": "reach/v1", "policy": {"all": {"spec": spec}},
                "perturbation": name, "fixed": {}, "levels": levels}
    document["breaking"] = sweep.breaking_level(document)
    return document


def test_the_breaking_level_is_the_first_below_95_percent_with_its_reasons():
    assert sweep.breaking_level(synthetic((1.0, 0.95, 0.5))) == {"level": 4.0, "satisfaction": 0.5,
                                                                 "reasons": {"limit_reached": 10}}
    assert sweep.breaking_level(synthetic((1.0, 0.9, 1.0)))["level"] == 2.0  # the first, even if it recovers
    assert sweep.breaking_level(synthetic((1.0, 1.0, 0.95))) is None
    table = sweep.sweep_table([synthetic((1.0, 0.95, 0.5)), synthetic((1.0, 1.0, 1.0), spec="zeros")])
    assert "| 4 | limit reached 10 |" in table and "| holds | - |" in table and "1: 100%, 2: 95%, 4: 50%" in table


def test_the_levels_table_puts_the_policies_side_by_side_where_they_share_a_level():
    table = sweep.levels_table([synthetic((1.0, 0.95, 0.5)), synthetic((1.0, 0.9, 0.2), spec="zeros")])
    assert "| ppc: satisfied, robustness | zeros: satisfied, robustness |" in table
    assert "| `reach/v1` | slab_force | 4 | 50%, 0.050 | 20%, 0.020 |" in table
    alone = synthetic((1.0, 1.0, 1.0), name="obs_delay")
    assert "obs_delay" not in sweep.levels_table([synthetic((1.0, 1.0, 1.0)), alone])  # one policy: no row


def test_a_document_marker_regenerates_the_breaking_table(tmp_path):
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "s.json").write_text(json.dumps(synthetic((1.0, 0.8, 0.5))))
    doc = tmp_path / "page.md"
    doc.write_text("<!-- coopenv report: s.json by=sweep -->\nold\n<!-- end coopenv report -->\n")
    _, fresh = update_document(doc)
    assert "| 2 | limit reached 4 |" in fresh and "old" not in fresh


@pytest.fixture
def short_suite(monkeypatch):
    """A leader suite of one 3 s reach (the registered suites' episodes take seconds each)."""
    from dataclasses import replace

    task = "F[0,2](norm(p - [0.1,0,0.4]) <= 0.05) & G[2,3](norm(p - [0.1,0,0.4]) <= 0.05)"
    suite = replace(benchmark.SUITES["reach/v1"], id="short/v1", env_kwargs={"task": task})
    monkeypatch.setitem(benchmark.SUITES, "short/v1", suite)
    return suite


def test_a_sweep_runs_the_suite_at_each_level_and_records_why_episodes_failed(tmp_path, short_suite):
    """Two levels of a force on the slab, one episode each, the leader doing nothing: unsatisfied at
    both, the perturbation recorded per level."""
    out = tmp_path / "sweep.json"
    code = sweep.main(["--suite", "short", "--policy", "zeros", "--perturb", "slab_force", "--levels", "0.5,20",
                       "--set", "slab_force_shape=impulse", "--episodes", "1", "--out", str(out)])
    assert code == 0
    document = json.loads(out.read_text())
    assert document["schema"] == sweep.SWEEP_SCHEMA and document["perturbation"] == "slab_force"
    assert [e["perturbation"] for e in document["levels"]] == [
        {"slab_force": 0.5, "slab_force_shape": "impulse"}, {"slab_force": 20.0, "slab_force_shape": "impulse"}]
    assert document["breaking"]["level"] == 0.5
    for entry in document["levels"]:
        (episode,) = entry["episodes"]
        assert episode["failure_reason"] in (*FAILURE_REASONS, "object_dropped", "grasp_broken")
        assert entry["reasons"] == {episode["failure_reason"]: 1}
        assert 0.0 <= episode["saturated_outside_rate"] <= episode["saturation_rate"] <= 1.0
        assert 0.0 <= episode["saturated_outside_rate"] <= episode["violation_rate"]
        assert math.isfinite(episode["estimate_error"])
    assert document["levels"][0]["episodes"][0]["robustness"] != document["levels"][1]["episodes"][0]["robustness"]


def test_the_benchmark_records_its_perturbation(tmp_path, short_suite):
    out = tmp_path / "r.json"
    assert benchmark.main(["--suite", "short", "--policy", "zeros", "--episodes", "1", "--perturb", "obs_delay=2",
                           "--out", str(out)]) == 0
    assert json.loads(out.read_text())["perturbation"] == {"obs_delay": 2}


@pytest.mark.parametrize("argv, message", [
    (["--perturb", "slab_force", "--levels", "4,2"], "ascending"),
    (["--perturb", "slab_force_shape", "--levels", "1"], "not a level"),
    (["--perturb", "obs_delay", "--levels", "1,2.5"], "obs_delay"),
    (["--perturb", "mass_range", "--levels", "0.1,9"], "mass_range"),
])
def test_a_sweep_with_bad_levels_is_refused_before_any_episode(argv, message, capsys):
    with pytest.raises(SystemExit):
        sweep.parse_args(["--suite", "reach", "--policy", "zeros", *argv])
    assert message in capsys.readouterr().err

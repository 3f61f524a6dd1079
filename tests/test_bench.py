"""The bench's registry and its same-run ratios (short runs: the figures themselves are measured
by ``python -m coopenv.bench``, never in the timed suite)."""

from coopenv import bench


def test_the_fast_physics_keys_come_from_one_run_at_each_rate():
    values = bench.paper_real_time_factor(duration=3.0)
    assert set(values) == {"paper_real_time_factor", "paper_real_time_factor_fast", "fast_physics_speedup"}
    assert values["fast_physics_speedup"] == values["paper_real_time_factor_fast"] / values["paper_real_time_factor"]
    assert all(v > 0 for v in values.values())


def test_the_training_throughput_key_is_optional_and_registered():
    unit, description, fn, default = bench.BENCHES["sb3_training_efficiency"]
    assert not default and "2 workers" in description and callable(fn)
    assert bench.BENCHES["paper_real_time_factor"][3]


def test_the_coverage_key_reports_its_fractions_and_every_reason(monkeypatch):
    """The key's arithmetic on stand-in rows (coopenv coverage's own episodes are tested in
    tests/lab/test_coverage.py)."""
    from coopenv.lab import coverage
    from coopenv.stl.planning import REFUSAL_REASONS

    assert not bench.BENCHES["planner_coverage"][3]  # a minute of episodes: asked for by name
    rows = [{"ingredients": ["reach"], "accepted": True, "satisfied": True, "failure_reason": None},
            {"ingredients": ["reach"], "accepted": True, "satisfied": False, "failure_reason": "torn grasp"},
            {"ingredients": ["obstacle"], "accepted": False, "reason": "obstacle"},
            {"ingredients": ["reach"], "accepted": False, "reason": "force"}]
    monkeypatch.setattr(coverage, "run_coverage", lambda seeds: rows[: len(seeds)])
    values = bench.planner_coverage(formulas=4)
    assert values["planner_coverage"] == 0.5 and values["planner_coverage_satisfied_rate"] == 0.5
    assert values["planner_coverage_refused_obstacle"] == values["planner_coverage_refused_force"] == 1.0
    assert {f"planner_coverage_refused_{r}" for r, _ in REFUSAL_REASONS} | {"planner_coverage_refused_other"} <= set(
        values)

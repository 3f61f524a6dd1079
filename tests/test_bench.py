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

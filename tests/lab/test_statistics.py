"""The benchmark's statistics against their textbook values and independent implementations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.lab.statistics import iqm, stratified_bootstrap, wilson


def test_wilson_matches_its_textbook_values():
    low, high = wilson(100, 100)
    assert low == pytest.approx(0.963, abs=1e-3) and high == pytest.approx(1.0)
    low, high = wilson(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-3)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=60))
def test_iqm_is_rliables(values):
    metrics = pytest.importorskip("rliable.metrics")
    assert iqm(values) == pytest.approx(float(metrics.aggregate_iqm(np.array(values)[:, None])), abs=1e-12)


def test_the_bootstrap_interval_agrees_with_scipys_and_is_stratified():
    """One stratum: scipy's percentile bootstrap (rliable's own interval code needs arch, whose
    release does not import with the pandas installed here); several: each keeps its size."""
    from scipy.stats import bootstrap

    rng = np.random.default_rng(1)
    scores = rng.normal(0.1, 0.05, size=100)
    for statistic in (np.mean, iqm):
        ours = stratified_bootstrap([scores], statistic, resamples=5000)
        theirs = bootstrap((scores,), statistic, n_resamples=5000, method="percentile", vectorized=False,
                           random_state=np.random.default_rng(2)).confidence_interval
        width = theirs.high - theirs.low
        assert abs(ours[0] - theirs.low) < 0.1 * width and abs(ours[1] - theirs.high) < 0.1 * width
    # stratified: a stratum of constant values stays constant in every resample
    low, high = stratified_bootstrap([np.zeros(50), np.ones(50)], np.mean, resamples=500)
    assert low == high == 0.5
    assert stratified_bootstrap([scores], np.mean) == stratified_bootstrap([scores], np.mean)  # seeded

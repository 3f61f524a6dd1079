"""The benchmark's statistics: Wilson's interval for rates, the interquartile mean, and the stratified
percentile bootstrap rliable computes its intervals with."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wilson", "iqm", "stratified_bootstrap"]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson's score interval (95 % at z = 1.96) for k successes of n."""
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def iqm(values, axis=None):
    """The interquartile mean: the mean of the middle 50 % (scipy's trim_mean at 25 %, rliable's IQM);
    with ``axis``, one per row along it (an array)."""
    from scipy.stats import trim_mean

    if axis is not None:
        return trim_mean(np.asarray(values, dtype=np.float64), 0.25, axis=axis)
    return float(trim_mean(np.asarray(values, dtype=np.float64), 0.25))


#: statistics computed for every resample at once (along axis 1) instead of row by row
_ROWWISE = {np.mean: lambda draws: draws.mean(axis=1), iqm: lambda draws: iqm(draws, axis=1)}


def stratified_bootstrap(strata: list, statistic, resamples: int = 10_000, confidence: float = 0.95,
                         seed: int = 0) -> tuple[float, float]:
    """The percentile interval of ``statistic`` over bootstrap resamples drawn within each stratum
    (rliable's stratified bootstrap: each task family keeps its number of episodes). ``strata``: one
    array of per-episode values each; ``statistic`` maps the concatenated resample to a number."""
    rng = np.random.default_rng(seed)
    arrays = [np.asarray(s, dtype=np.float64) for s in strata]
    draws = np.concatenate([a[rng.integers(0, a.size, size=(resamples, a.size))] for a in arrays], axis=1)
    rowwise = _ROWWISE.get(statistic)
    values = rowwise(draws) if rowwise is not None else np.array([statistic(row) for row in draws])
    tail = (1.0 - confidence) / 2 * 100
    low, high = np.percentile(values, [tail, 100 - tail])
    return float(low), float(high)

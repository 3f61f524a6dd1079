"""Two other quantitative semantics of STL, for rewards: smooth (log-sum-exp) and cumulative.

Both are evaluated offline on a uniformly sampled trace (``times``, ``signals`` as
:meth:`Formula.robustness` takes them; a window past the trace's end is cut at the end, as there)
and return the value of the formula at t = 0.

* **smooth** (``smooth_robustness``): every min and max of the robustness (the conjunctions and
  disjunctions, the windows of G, F and U) replaced by its log-sum-exp approximation at
  ``temperature`` k (1/m): softmax(x) = log(sum exp(k x)) / k, softmin(x) = -softmax(-x). It is
  differentiable in the trace and within log(n) / k of the robustness, n the number of values
  reduced (a window of 300 samples at k = 100: within 5.7 cm), so its sign may differ from the
  robustness's near zero. After Pant, Abbas and Mangharam (2017), "Smooth operator: control
  using the smooth robustness of temporal logic".
* **cumulative** (``cumulative_robustness``): after Haghighi, Mehdipour, Bartocci and Belta
  (2019), "Control from signal temporal logic specifications with smooth cumulative quantitative
  semantics": a satisfied F[a,b] phi is worth the integral over its window of phi's positive part
  (seconds times metres: reaching a goal early and staying in it is worth more than touching it at
  the deadline), a violated G[a,b] phi the integral of phi's negative part (every moment outside
  counts, not only the worst); an unsatisfied F is worth its best value and a satisfied G its
  worst, as in the robustness, so the value is positive exactly where the robustness is (the
  Boolean semantics is kept). Conjunctions, disjunctions and until are the robustness's.

:class:`~coopenv.stl.RobustnessReward` pays the step differences of either, evaluated on the trace
so far held at its last sample (as ``dense`` does with the robustness): ``reward_mode="smooth"``
or ``"cumulative"``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .formula import (
    Always,
    And,
    Eventually,
    Formula,
    Not,
    Or,
    Predicate,
    TrueFormula,
    Until,
    _window_indices,
    sample_period,
)

__all__ = ["SEMANTICS", "smooth_robustness", "cumulative_robustness", "semantics_value", "DEFAULT_TEMPERATURE"]

SEMANTICS = ("smooth", "cumulative")
#: the smooth semantics' k (1/m): softmax(x) = log(sum exp(k x)) / k
DEFAULT_TEMPERATURE = 100.0
_BIG = 1e6  # stands in for +inf (true) in the soft operators


def _softmax(x: np.ndarray, k: float, axis: int = -1) -> np.ndarray:
    m = np.max(x, axis=axis, keepdims=True)
    return np.squeeze(m, axis=axis) + np.log(np.sum(np.exp(k * (x - m)), axis=axis)) / k


def _softmin(x: np.ndarray, k: float, axis: int = -1) -> np.ndarray:
    return -_softmax(-x, k, axis)


class _Evaluator:
    """Values of a formula at the sample indices asked for, each node evaluated only where its
    parent needs it (a reward asks for t = 0 alone at every step)."""

    def __init__(self, times, signals: Mapping[str, np.ndarray], mode: str, temperature: float):
        self.dt = sample_period(times)
        self.signals = {name: np.asarray(v, dtype=float) for name, v in signals.items()}
        self.n = len(times)
        self.mode = mode
        self.k = float(temperature)

    def _reduce(self, x: np.ndarray, low: bool, axis: int = -1):
        if self.mode == "smooth":
            return _softmin(x, self.k, axis) if low else _softmax(x, self.k, axis)
        return np.min(x, axis=axis) if low else np.max(x, axis=axis)

    def _window(self, idx: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Each index's window [t + lo, t + hi] as a matrix of sample indices and the mask of those
        inside the trace (a window wholly past the end keeps its last sample, as the robustness)."""
        offsets = np.arange(lo, hi + 1)
        raw = idx[:, None] + offsets[None, :]
        mask = raw <= self.n - 1
        mask[~mask.any(axis=1), 0] = True
        return np.minimum(raw, self.n - 1), mask

    def _gather(self, f: Formula, matrix: np.ndarray) -> np.ndarray:
        """The operand at every index of the matrix (evaluated once over their contiguous span)."""
        first, last = int(matrix.min()), int(matrix.max())
        return self.at(f, np.arange(first, last + 1))[matrix - first]

    def _reduce_masked(self, x: np.ndarray, mask: np.ndarray, low: bool) -> np.ndarray:
        fill = math.inf if low else -math.inf
        return self._reduce(np.where(mask, x, fill), low, axis=1)

    def at(self, f: Formula, idx: np.ndarray) -> np.ndarray:
        if isinstance(f, Predicate):
            return np.asarray(f.value(self.signals[f.signal][idx]), dtype=float)
        if isinstance(f, TrueFormula):
            return np.full(idx.size, _BIG)
        if isinstance(f, Not):
            return -self.at(f.operand, idx)
        if isinstance(f, (And, Or)):
            stacked = np.stack([self.at(o, idx) for o in f.operands])
            return stacked[0] if len(f.operands) == 1 else self._reduce(stacked, isinstance(f, And), axis=0)
        if isinstance(f, (Always, Eventually)):
            always = isinstance(f, Always)
            lo, hi = _window_indices(f.a, f.b, self.dt, "G" if always else "F")
            matrix, mask = self._window(idx, lo, hi)
            x = self._gather(f.operand, matrix)
            if self.mode != "cumulative":
                return self._reduce_masked(x, mask, always)
            x = np.where(mask, x, np.nan)
            part = np.where(x < 0, x, 0.0) if always else np.where(x > 0, x, 0.0)
            total = np.nansum(part, axis=1) * self.dt
            plain = np.nanmin(x, axis=1) if always else np.nanmax(x, axis=1)
            hit = np.any(x < 0, axis=1) if always else np.any(x > 0, axis=1)
            return np.where(hit, total, plain)
        if isinstance(f, Until):
            lo, hi = _window_indices(f.a, f.b, self.dt, "U")
            out = np.empty(idx.size)
            for j, t in enumerate(idx.tolist()):
                last = min(t + hi, self.n - 1)
                span = np.arange(t, last + 1)
                left, right = self.at(f.left, span), self.at(f.right, span)
                # phi over [t, s): the running min of left before s (none at s = t)
                before = np.concatenate(([math.inf], self._running_min(left)[:-1]))
                pairs = np.stack([np.minimum(before, _BIG), right])
                values = np.where(np.isinf(before), right, self._reduce(pairs, True, axis=0))
                first = min(t + lo, last) - t
                out[j] = self._reduce(values[first:], False)
            return out
        raise TypeError(f"no {self.mode} semantics for {type(f).__name__}")

    def _running_min(self, x: np.ndarray) -> np.ndarray:
        """min (soft-min, smooth) of x[0..i] for every i."""
        if self.mode != "smooth":
            return np.minimum.accumulate(x)
        m = float(np.min(x))
        return m - np.log(np.cumsum(np.exp(-self.k * (x - m)))) / self.k


def _cumulative_eventually(w: np.ndarray, dt: float) -> float:
    positive = w[w > 0]
    return float(np.sum(positive) * dt) if positive.size else float(np.max(w))


def _cumulative_always(w: np.ndarray, dt: float) -> float:
    negative = w[w < 0]
    return float(np.sum(negative) * dt) if negative.size else float(np.min(w))


def semantics_value(formula: Formula, times, signals: Mapping[str, np.ndarray], mode: str,
                    temperature: float = DEFAULT_TEMPERATURE) -> float:
    """The formula's value at t = 0 under ``mode`` (one of :data:`SEMANTICS`)."""
    if mode not in SEMANTICS:
        raise ValueError(f"mode must be one of {SEMANTICS}, got {mode!r}")
    if not (isinstance(temperature, (int, float)) and math.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature must be a positive number, got {temperature!r}")
    return float(_Evaluator(times, signals, mode, temperature).at(formula, np.array([0]))[0])


def smooth_robustness(formula: Formula, times, signals: Mapping[str, np.ndarray],
                      temperature: float = DEFAULT_TEMPERATURE) -> float:
    """The smooth (log-sum-exp) robustness at t = 0 (module docstring)."""
    return semantics_value(formula, times, signals, "smooth", temperature)


def cumulative_robustness(formula: Formula, times, signals: Mapping[str, np.ndarray]) -> float:
    """The cumulative robustness at t = 0 (module docstring)."""
    return semantics_value(formula, times, signals, "cumulative")

"""Online STL monitoring and robustness rewards.

:class:`OnlineMonitor` is fed one sample at a time (uniform sample period ``dt``) and keeps, for
the formula at time 0:

* the robust satisfaction interval ``[lower, upper]``: the robustness of every completion of the
  trace seen so far lies inside it. Future predicate values are bounded only by the predicates'
  own ranges (a ``norm(p - c) <= r`` margin never exceeds r); once the horizon has passed,
  ``lower == upper ==`` the offline robustness;
* ``hold``: the robustness of the completion that keeps the last sample forever. It lies in
  [lower, upper], is finite, and equals the offline robustness once the horizon has passed.

Cost: formulas whose temporal operators apply to Boolean combinations of predicates (the paper's
fragment of eq. (9), the named tasks, and until/or/not of predicates) are monitored incrementally
in O(1) per sample and node: each temporal node keeps a running min/max over its window. Deeper
nesting (a temporal operator inside another) is monitored exactly by re-evaluating the interval
semantics over the horizon at every sample (O(H) per sample); ``monitor.incremental`` tells which.

Rewards (:class:`RobustnessReward`), with Phi_k = ``hold`` after sample k:

* ``sparse``: 0 at every step but the last of the episode, which gets Phi_end (the final
  robustness; exact when the episode reaches the horizon);
* ``dense``: r_k = Phi_k - Phi_{k-1}. The rewards telescope: their sum over an episode is
  Phi_end - Phi_0, the final robustness minus the start value Phi_0, the robustness of a trace that
  stays at its first sample forever. Phi_0 does not depend on the policy, so maximising the return
  maximises the final robustness;
* ``windowed`` (for the paper's fragment, conjunctions of F[a,b] / G[a,b] over balls): r_k =
  Psi_k - Psi_{k-1}, where Psi_k is the min over the conjuncts of: for a window not yet open, the
  predicate's best value r (its upper bound); for an open or closed window, the max (F) or min
  (G) of its samples so far. Holding the last sample, as Phi does, scores a window that has not
  opened by where the object is now: for ``F[0,t1](ball_1) & F[t1,t2](ball_2) & ...`` the binding
  conjunct is then the farthest waypoint, and ``dense`` pays for moving away from ``ball_1``.
  Psi scores each window by what has happened in it, so the binding conjunct is the open one.
  Psi_0 depends on the start alone and Psi_end is the final robustness, so the rewards telescope
  as ``dense``'s do and the same argument keeps the maximiser of the return the maximiser of the
  robustness.
* ``smooth`` and ``cumulative``: r_k = Phi'_k - Phi'_{k-1} with Phi'_k the formula's value under
  :mod:`coopenv.stl.semantics`' smooth (log-sum-exp) or cumulative semantics of the trace so far
  held at its last sample to the horizon; they telescope to Phi'_end - Phi'_0. Each step evaluates
  the held trace offline (~0.2-2 ms for the families, ~20 ms for a patrol's nested windows).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..validation import check_positive
from .formula import (
    _TIME_TOL,
    Always,
    And,
    Eventually,
    Formula,
    NormBall,
    Not,
    Or,
    Predicate,
    TrueFormula,
    Until,
    _Temporal,
    _window_indices,
)
from .windows import until_kernel, window_max, window_min

__all__ = ["OnlineMonitor", "RobustnessReward", "WindowedValue", "REWARD_MODES"]

REWARD_MODES = ("dense", "sparse", "windowed", "smooth", "cumulative")
_INF = math.inf


# ------------------------------------------------------------------------------ pointwise
def _state_value(f: Formula, sample: Mapping[str, np.ndarray]) -> float:
    """Robustness of a formula without temporal operators at one sample."""
    if isinstance(f, Predicate):
        return f.value_at(sample[f.signal])
    if isinstance(f, TrueFormula):
        return _INF
    if isinstance(f, Not):
        return -_state_value(f.operand, sample)
    if isinstance(f, And):
        return min(_state_value(o, sample) for o in f.operands)
    if isinstance(f, Or):
        return max(_state_value(o, sample) for o in f.operands)
    raise TypeError(f"not a state formula: {f}")


def _as_floats(name: str, x) -> tuple:
    t = tuple(float(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x))
    if len(t) != 3:
        raise ValueError(f"sample of signal {name!r} must have 3 components, got {len(t)}")
    if not all(math.isfinite(v) for v in t):
        raise ValueError(f"sample of signal {name!r} holds NaN or inf: {t}")
    return t


class _Node:
    """Incremental monitor of one node at time 0: interval (lo, hi) and hold value."""

    lo = -_INF
    hi = _INF
    hold = 0.0

    def update(self, k: int, sample) -> None:
        raise NotImplementedError


class _StateNode(_Node):
    def __init__(self, f: Formula):
        self.f = f
        self.lo, self.hi = f.bounds
        self.known = False

    def update(self, k, sample):
        if k == 0:
            v = _state_value(self.f, sample)
            self.lo = self.hi = self.hold = v


class _WindowNode(_Node):
    """G or F at time 0 over a state formula: running extremum over the window [A, B]."""

    def __init__(self, f: _Temporal, dt: float):
        self.f = f
        self.A, self.B = _window_indices(f.a, f.b, dt, f.name)
        self.is_min = isinstance(f, Always)
        self.op_lo, self.op_hi = f.operand.bounds
        self.m = _INF if self.is_min else -_INF
        self.lo, self.hi = self.op_lo, self.op_hi

    def update(self, k, sample):
        x = _state_value(self.f.operand, sample)
        agg = min if self.is_min else max
        if self.A <= k <= self.B:
            self.m = agg(self.m, x)
        if k >= self.B:
            self.lo = self.hi = self.hold = self.m
        else:
            self.lo, self.hi, self.hold = agg(self.m, self.op_lo), agg(self.m, self.op_hi), agg(self.m, x)


class _UntilNode(_Node):
    """phi U[a,b] psi at time 0 over state formulas (strict until)."""

    def __init__(self, f: Until, dt: float):
        self.f = f
        self.A, self.B = _window_indices(f.a, f.b, dt, "U")
        self.phi_lo, self.phi_hi = f.left.bounds
        self.psi_lo, self.psi_hi = f.right.bounds
        self.best = -_INF  # max over j <= k in the window of min(psi_j, min_{i<j} phi_i)
        self.phi_min = _INF  # min_{i <= k} phi_i
        self.lo, self.hi = f.bounds
        self.lo = -_INF

    def _completion(self, k, phi_c, psi_c):
        j = max(self.A, k + 1)
        if j > self.B:
            return self.best
        prefix = self.phi_min if j == k + 1 else min(self.phi_min, phi_c)
        return max(self.best, min(psi_c, prefix))

    def update(self, k, sample):
        phi = _state_value(self.f.left, sample)
        psi = _state_value(self.f.right, sample)
        if self.A <= k <= self.B:
            self.best = max(self.best, min(psi, self.phi_min))
        self.phi_min = min(self.phi_min, phi)
        if k >= self.B:
            self.lo = self.hi = self.hold = self.best
        else:
            self.lo = self._completion(k, self.phi_lo, self.psi_lo)
            self.hi = self._completion(k, self.phi_hi, self.psi_hi)
            self.hold = self._completion(k, phi, psi)


class _BoolNode(_Node):
    def __init__(self, f: Formula, children: list[_Node]):
        self.f = f
        self.kids = children
        self.kind = "not" if isinstance(f, Not) else ("and" if isinstance(f, And) else "or")
        self._combine()

    def _combine(self):
        ks = self.kids
        if self.kind == "not":
            c = ks[0]
            self.lo, self.hi, self.hold = -c.hi, -c.lo, -c.hold
        elif self.kind == "and":
            self.lo = min(c.lo for c in ks)
            self.hi = min(c.hi for c in ks)
            self.hold = min(c.hold for c in ks)
        else:
            self.lo = max(c.lo for c in ks)
            self.hi = max(c.hi for c in ks)
            self.hold = max(c.hold for c in ks)

    def update(self, k, sample):
        for c in self.kids:
            c.update(k, sample)
        self._combine()


def _is_state(f: Formula) -> bool:
    return f.temporal_depth == 0


def _build_incremental(f: Formula, dt: float) -> _Node | None:
    """The O(1) node tree, or None when a temporal operator nests another."""
    if _is_state(f):
        return _StateNode(f)
    if isinstance(f, _Temporal):
        return _WindowNode(f, dt) if _is_state(f.operand) else None
    if isinstance(f, Until):
        return _UntilNode(f, dt) if _is_state(f.left) and _is_state(f.right) else None
    if isinstance(f, (Not, And, Or)):
        kids = [_build_incremental(c, dt) for c in f.children]
        return None if any(k is None for k in kids) else _BoolNode(f, kids)
    raise TypeError(f"unsupported formula node {type(f).__name__}")


# ------------------------------------------------------------------------------ general
def _interval_eval(f: Formula, n: int, dt: float, values: dict, cache: dict):
    """Interval semantics over n samples: (lo, hi) arrays; predicate intervals given in ``values``."""
    key = id(f)
    if key in cache:
        return cache[key]
    if isinstance(f, Predicate):
        out = values[key]
    elif isinstance(f, TrueFormula):
        out = (np.full(n, _INF), np.full(n, _INF))
    elif isinstance(f, Not):
        lo, hi = _interval_eval(f.operand, n, dt, values, cache)
        out = (-hi, -lo)
    elif isinstance(f, (And, Or)):
        parts = [_interval_eval(o, n, dt, values, cache) for o in f.operands]
        red = np.minimum.reduce if isinstance(f, And) else np.maximum.reduce
        out = (red([p[0] for p in parts]), red([p[1] for p in parts]))
    elif isinstance(f, (Always, Eventually)):
        lo_i, hi_i = _window_indices(f.a, f.b, dt, f.name)
        win = window_min if isinstance(f, Always) else window_max
        lo, hi = _interval_eval(f.operand, n, dt, values, cache)
        out = (win(lo, lo_i, hi_i), win(hi, lo_i, hi_i))
    elif isinstance(f, Until):
        lo_i, hi_i = _window_indices(f.a, f.b, dt, "U")
        l_lo, l_hi = _interval_eval(f.left, n, dt, values, cache)
        r_lo, r_hi = _interval_eval(f.right, n, dt, values, cache)
        out = (until_kernel(l_lo, r_lo, lo_i, hi_i), until_kernel(l_hi, r_hi, lo_i, hi_i))
    else:
        raise TypeError(f"unsupported formula node {type(f).__name__}")
    cache[key] = out
    return out


class OnlineMonitor:
    """Robust satisfaction interval of ``formula`` at time 0, updated one sample at a time."""

    def __init__(self, formula: Formula, dt: float, force_general: bool = False):
        if not isinstance(formula, Formula):
            raise TypeError(f"formula must be a Formula, got {type(formula).__name__}")
        check_positive("dt", dt)
        self.formula = formula
        self.dt = float(dt)
        #: index of the sample at which the horizon has passed
        self.horizon_index = int(math.ceil(formula.horizon / self.dt - _TIME_TOL))
        self._root = None if force_general else _build_incremental(formula, self.dt)
        self.incremental = self._root is not None
        if not self.incremental:
            self._preds = {}
            for p in formula.predicates():
                self._preds[id(p)] = p
            self._pred_values = {key: [] for key in self._preds}
        self.k = -1
        self.lower, self.upper = formula.bounds
        self.hold = math.nan

    @property
    def samples(self) -> int:
        return self.k + 1

    @property
    def done(self) -> bool:
        """True once the samples cover the formula's horizon (the interval has collapsed)."""
        return self.k >= self.horizon_index

    def update(self, sample: Mapping[str, np.ndarray]) -> tuple[float, float]:
        """Feed the next sample (signal name -> array of shape (3,)); return (lower, upper)."""
        if self.done:
            return self.lower, self.upper
        sample = {name: _as_floats(name, x) for name, x in sample.items()}
        self.k += 1
        if self.incremental:
            root = self._root
            root.update(self.k, sample)
            self.lower, self.upper, self.hold = root.lo, root.hi, root.hold
        else:
            self._update_general(sample)
        return self.lower, self.upper

    def _update_general(self, sample) -> None:
        n = self.horizon_index + 1
        k = self.k
        values, held = {}, {}
        for key, p in self._preds.items():
            self._pred_values[key].append(p.value_at(sample[p.signal]))
            known = np.asarray(self._pred_values[key])
            lo_b, hi_b = p.bounds
            lo = np.full(n, lo_b)
            hi = np.full(n, hi_b)
            hold = np.full(n, known[-1])
            lo[: k + 1] = hi[: k + 1] = hold[: k + 1] = known
            values[key] = (lo, hi)
            held[key] = (hold, hold)
        lo, hi = _interval_eval(self.formula, n, self.dt, values, {})
        h, _ = _interval_eval(self.formula, n, self.dt, held, {})
        self.lower, self.upper, self.hold = float(lo[0]), float(hi[0]), float(h[0])


class WindowedValue:
    """Psi_k of the ``windowed`` reward (module notes) for a formula of the paper's fragment, fed
    one sample at a time. ``value`` after the horizon equals the formula's robustness."""

    def __init__(self, formula: Formula, dt: float):
        conj = formula.operands if isinstance(formula, And) else (formula,)
        self._windows = []
        for c in conj:
            ball = getattr(c, "operand", None)
            if not (isinstance(c, (Eventually, Always)) and isinstance(ball, NormBall) and ball.inside
                    and ball.signal == "p"):
                raise ValueError(
                    "reward mode 'windowed' needs a conjunction of F[a,b] / G[a,b] over norm(p - c) <= r; "
                    f"this conjunct is not: {c}"
                )
            lo, hi = _window_indices(c.a, c.b, dt, "F" if isinstance(c, Eventually) else "G")
            self._windows.append((isinstance(c, Eventually), lo, hi, np.array(ball.center), ball.radius))
        self._seen = [math.nan] * len(self._windows)
        self.k = -1
        self.value = math.nan

    def update(self, p) -> float:
        self.k += 1
        k = self.k
        p = np.asarray(p, dtype=float)
        value = math.inf
        for i, (eventually, lo, hi, centre, radius) in enumerate(self._windows):
            if lo <= k <= hi:
                margin = radius - math.sqrt(float((p - centre) @ (p - centre)))
                seen = self._seen[i]
                if math.isnan(seen):
                    self._seen[i] = margin
                else:
                    self._seen[i] = max(seen, margin) if eventually else min(seen, margin)
            w = radius if math.isnan(self._seen[i]) else self._seen[i]
            value = min(value, w)
        self.value = value
        return value


class RobustnessReward:
    """Per-step rewards from an :class:`OnlineMonitor` (see the module notes for the definitions)."""

    def __init__(self, formula: Formula, dt: float, mode: str = "dense"):
        if mode not in REWARD_MODES:
            raise ValueError(f"reward mode must be one of {REWARD_MODES}, got {mode!r}")
        self.formula = formula
        self.dt = dt
        self.mode = mode
        self.monitor = OnlineMonitor(formula, dt)
        self.windowed = WindowedValue(formula, dt) if mode == "windowed" else None
        self.start_value = math.nan
        self._last = math.nan
        self._last_windowed = math.nan
        self._trace: dict[str, list] = {}
        self._last_semantic = math.nan

    def _semantic_value(self) -> float:
        """The smooth or cumulative value of the trace so far held at its last sample (horizon)."""
        from .semantics import semantics_value

        n = max(len(next(iter(self._trace.values()))), int(round(self.formula.horizon / self.dt)) + 1)
        signals = {}
        for name, rows in self._trace.items():
            arr = np.asarray(rows, dtype=float)
            signals[name] = np.concatenate([arr, np.repeat(arr[-1:], n - len(arr), axis=0)])
        return semantics_value(self.formula, np.arange(n) * self.dt, signals, self.mode)

    def _record(self, sample) -> None:
        for name, value in sample.items():
            self._trace.setdefault(name, []).append(np.array(value, dtype=float))

    def reset(self, sample) -> None:
        """Start an episode with its first sample (no reward for it)."""
        self.monitor = OnlineMonitor(self.formula, self.dt)
        self.monitor.update(sample)
        self.start_value = self._last = self.monitor.hold
        if self.windowed is not None:
            self.windowed = WindowedValue(self.formula, self.dt)
            self._last_windowed = self.windowed.update(sample["p"])
        if self.mode in ("smooth", "cumulative"):
            self._trace = {}
            self._record(sample)
            self._last_semantic = self._semantic_value()

    def step(self, sample, episode_over: bool = False) -> float:
        """Feed the next sample; its reward. ``episode_over`` marks the episode's last step."""
        self.monitor.update(sample)
        value = self.monitor.hold
        if self.mode == "dense":
            r = value - self._last
        elif self.mode == "windowed":
            psi = self.windowed.update(sample["p"])
            r = psi - self._last_windowed
            self._last_windowed = psi
        elif self.mode in ("smooth", "cumulative"):
            self._record(sample)
            value_now = self._semantic_value()
            r = value_now - self._last_semantic
            self._last_semantic = value_now
        else:
            r = value if episode_over else 0.0
        self._last = value
        return float(r)

    @property
    def value(self) -> float:
        """Phi: the robustness of the trace so far held at its last sample."""
        return self._last

"""STL formulas over the object's signals, with discrete-time quantitative semantics.

Signals: ``p`` (position), ``eta`` (roll-pitch-yaw), ``v`` (linear velocity), ``w`` (angular
velocity), each an array of shape (T, 3) sampled at uniformly spaced ``times``.

Semantics (robustness rho at sample k, the paper's eq. (10) and its satisfaction relation, with the
standard quantitative extension):

* predicate: its margin, e.g. ``norm(p - c) <= r`` has rho = r - ||p_k - c||;
* not: -rho; and / or: min / max of the operands;
* G[a,b] phi: min of rho_phi over the samples with time in [t_k + a, t_k + b]; F[a,b]: max;
* phi U[a,b] psi: max over j in that window of min(rho_psi(j), min_{i in [k, j)} rho_phi(i))
  (the strict until: phi must hold from now until just before psi does).

End of the trace: windows are cut at the last sample. :meth:`Formula.robustness_signal` therefore
gives, near the end, the robustness of what the trace shows (an F window with no sample left is
-inf, a G window +inf). :meth:`Formula.robustness` (the value at times[0]) needs the trace to cover
the formula's horizon and raises ``ValueError`` otherwise, so it never returns a value computed
from a cut window. Window bounds are converted to sample indices as ceil(a/dt) .. floor(b/dt).
Costs: O(N) per G/F node (van Herk / Gil-Werman), O(N log W) per until node.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .windows import until_kernel, window_max, window_min

__all__ = [
    "SIGNALS",
    "Formula",
    "Predicate",
    "NormBall",
    "Component",
    "TrueFormula",
    "Not",
    "And",
    "Or",
    "Always",
    "Eventually",
    "Until",
    "F",
    "G",
    "U",
    "norm_ball",
    "sample_period",
]

#: The object signals a formula may refer to.
SIGNALS = ("p", "eta", "v", "w")
_TIME_TOL = 1e-9


def _check_signal(name: str) -> str:
    if name not in SIGNALS:
        raise ValueError(f"unknown signal {name!r}: expected one of {', '.join(SIGNALS)}")
    return name


def sample_period(times) -> float:
    """The uniform sample period of ``times``; ValueError if they are not uniformly spaced."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.shape[0] < 1:
        raise ValueError(f"times must be a non-empty 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("times must be finite")
    if t.shape[0] == 1:
        return 1.0
    d = np.diff(t)
    dt = float(d.mean())
    if dt <= 0 or np.max(np.abs(d - dt)) > 1e-6 * dt:
        raise ValueError("times must be strictly increasing and uniformly spaced")
    return dt


def _window_indices(a: float, b: float, dt: float, what: str) -> tuple[int, int]:
    lo = int(math.ceil(a / dt - _TIME_TOL))
    hi = int(math.floor(b / dt + _TIME_TOL))
    if hi < lo:
        raise ValueError(f"{what}: the interval [{a}, {b}] holds no sample at sample period {dt}")
    return lo, hi


class Formula:
    """Base class. Compose with ``&``, ``|`` and ``~``; evaluate with :meth:`robustness`."""

    def __hash__(self) -> int:
        """By value, as ``==`` compares: equal formulas have equal hashes (cached; formulas are
        immutable)."""
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((type(self).__name__, self.to_text()))
            object.__setattr__(self, "_hash", h)
        return h

    # ------------------------------------------------------------------ composition

    def __and__(self, other: Formula) -> Formula:
        _check_formula(other)
        return And(*(_flatten(self, And) + _flatten(other, And)))

    def __or__(self, other: Formula) -> Formula:
        _check_formula(other)
        return Or(*(_flatten(self, Or) + _flatten(other, Or)))

    def __invert__(self) -> Formula:
        return Not(self)

    # ------------------------------------------------------------------ structure
    @property
    def children(self) -> tuple[Formula, ...]:
        return ()

    @property
    def horizon(self) -> float:
        """How far past t the robustness at t looks (seconds)."""
        raise NotImplementedError

    @property
    def bounds(self) -> tuple[float, float]:
        """A range [lo, hi] that holds the robustness of every trace (may be infinite)."""
        raise NotImplementedError

    def signals(self) -> set[str]:
        out: set[str] = set()
        for c in self.children:
            out |= c.signals()
        return out

    def predicates(self) -> list[Predicate]:
        out: list[Predicate] = []
        for c in self.children:
            out.extend(c.predicates())
        return out

    @property
    def temporal_depth(self) -> int:
        return max((c.temporal_depth for c in self.children), default=0)

    # ------------------------------------------------------------------ evaluation
    def _eval(self, ctx: _Context) -> np.ndarray:
        raise NotImplementedError

    def robustness_signal(self, times, signals: Mapping[str, np.ndarray]) -> np.ndarray:
        """rho at every sample (windows cut at the end of the trace, see the module notes)."""
        ctx = _Context.from_signals(self, times, signals)
        return ctx.evaluate(self)

    def robustness(self, times, signals: Mapping[str, np.ndarray]) -> float:
        """rho at times[0]. The trace must cover the formula's horizon."""
        ctx = _Context.from_signals(self, times, signals)
        covered = ctx.dt * (ctx.n - 1)
        if covered + _TIME_TOL * max(1.0, self.horizon) < self.horizon:
            raise ValueError(
                f"trace too short: it covers {covered:.6g} s but the formula's horizon is {self.horizon:.6g} s"
            )
        return float(ctx.evaluate(self)[0])

    def __str__(self) -> str:
        return self.to_text()

    def to_text(self) -> str:
        raise NotImplementedError


def _check_formula(f) -> None:
    if not isinstance(f, Formula):
        raise TypeError(f"expected a Formula, got {type(f).__name__}")


def _flatten(f: Formula, kind) -> list[Formula]:
    return list(f.operands) if isinstance(f, kind) else [f]


class _Context:
    """One evaluation: sample period, length, signals and (optionally) given predicate values."""

    def __init__(self, n: int, dt: float, signals: Mapping[str, np.ndarray], predicate_values=None):
        self.n = n
        self.dt = dt
        self.signals = signals
        self.predicate_values = predicate_values or {}
        self.cache: dict[int, np.ndarray] = {}

    @classmethod
    def from_signals(cls, formula: Formula, times, signals: Mapping[str, np.ndarray]) -> _Context:
        dt = sample_period(times)
        n = len(times)
        if not isinstance(signals, Mapping):
            raise TypeError(f"signals must map signal names to arrays, got {type(signals).__name__}")
        clean = {}
        for name in formula.signals():
            if name not in signals:
                raise ValueError(f"the formula uses signal {name!r}, which is not in signals ({sorted(signals)})")
            arr = np.asarray(signals[name], dtype=float)
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise ValueError(f"signal {name!r} must have shape (T, 3), got {arr.shape}")
            if arr.shape[0] != n:
                raise ValueError(f"signal {name!r} has {arr.shape[0]} samples but times has {n}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"signal {name!r} holds NaN or inf")
            clean[name] = arr
        return cls(n, dt, clean)

    def evaluate(self, f: Formula) -> np.ndarray:
        key = id(f)
        if key not in self.cache:
            self.cache[key] = f._eval(self)
        return self.cache[key]


# ---------------------------------------------------------------------------- predicates
class Predicate(Formula):
    """A predicate mu with predicate function value (the margin) of one signal sample."""

    signal: str

    def value(self, x: np.ndarray) -> np.ndarray:
        """The margin for samples x of shape (T, 3) (or (3,))."""
        raise NotImplementedError

    def value_at(self, x) -> float:
        """The margin at one sample (a sequence of 3 floats)."""
        return float(self.value(np.asarray(x, dtype=float)))

    @property
    def horizon(self) -> float:
        return 0.0

    def signals(self) -> set[str]:
        return {self.signal}

    def predicates(self) -> list[Predicate]:
        return [self]

    def _eval(self, ctx: _Context) -> np.ndarray:
        given = ctx.predicate_values.get(id(self))
        if given is not None:
            return given
        return self.value(ctx.signals[self.signal])


@dataclass(frozen=True, eq=True)
class NormBall(Predicate):
    """``norm(signal - center) <= radius`` (rho = radius - ||x - c||), or ``>=`` (the negation)."""

    signal: str
    center: tuple[float, float, float]
    radius: float
    inside: bool = True

    def __post_init__(self) -> None:
        _check_signal(self.signal)
        c = tuple(float(v) for v in self.center)
        if len(c) != 3 or not all(math.isfinite(v) for v in c):
            raise ValueError(f"center must be 3 finite numbers, got {self.center!r}")
        object.__setattr__(self, "center", c)
        if not (isinstance(self.radius, (int, float)) and math.isfinite(self.radius) and self.radius >= 0):
            raise ValueError(f"radius must be a non-negative finite number, got {self.radius!r}")
        object.__setattr__(self, "radius", float(self.radius))

    def value(self, x):
        d = np.linalg.norm(np.asarray(x, dtype=float) - np.asarray(self.center), axis=-1)
        return self.radius - d if self.inside else d - self.radius

    def value_at(self, x) -> float:
        """The margin at one sample given as a sequence of 3 floats."""
        c = self.center
        d = math.hypot(x[0] - c[0], x[1] - c[1], x[2] - c[2])
        return self.radius - d if self.inside else d - self.radius

    @property
    def bounds(self):
        return (-math.inf, self.radius) if self.inside else (-self.radius, math.inf)

    def to_text(self) -> str:
        c = ", ".join(_num(v) for v in self.center)
        op = "<=" if self.inside else ">="
        if all(v == 0.0 for v in self.center):
            return f"norm({self.signal}) {op} {_num(self.radius)}"
        return f"norm({self.signal} - [{c}]) {op} {_num(self.radius)}"

    __hash__ = Formula.__hash__


@dataclass(frozen=True, eq=True)
class Component(Predicate):
    """A linear predicate on one component: ``signal[i] <= c`` (rho = c - x_i) or ``>=``."""

    signal: str
    index: int
    threshold: float
    upper: bool = True  # True: x_i <= threshold

    def __post_init__(self) -> None:
        _check_signal(self.signal)
        if not isinstance(self.index, int) or isinstance(self.index, bool) or not 0 <= self.index <= 2:
            raise ValueError(f"component index must be 0, 1 or 2, got {self.index!r}")
        if not (isinstance(self.threshold, (int, float)) and math.isfinite(self.threshold)):
            raise ValueError(f"threshold must be a finite number, got {self.threshold!r}")
        object.__setattr__(self, "threshold", float(self.threshold))

    def value(self, x):
        xi = np.asarray(x, dtype=float)[..., self.index]
        return self.threshold - xi if self.upper else xi - self.threshold

    def value_at(self, x) -> float:
        xi = x[self.index]
        return self.threshold - xi if self.upper else xi - self.threshold

    @property
    def bounds(self):
        return (-math.inf, math.inf)

    def to_text(self) -> str:
        return f"{self.signal}[{self.index}] {'<=' if self.upper else '>='} {_num(self.threshold)}"

    __hash__ = Formula.__hash__


class TrueFormula(Formula):
    """The constant true (rho = +inf)."""

    @property
    def horizon(self) -> float:
        return 0.0

    @property
    def bounds(self):
        return (math.inf, math.inf)

    def _eval(self, ctx):
        return np.full(ctx.n, np.inf)

    def to_text(self) -> str:
        return "true"

    def __eq__(self, other):
        return isinstance(other, TrueFormula)

    __hash__ = Formula.__hash__


# ---------------------------------------------------------------------------- boolean
class Not(Formula):
    def __init__(self, operand: Formula):
        _check_formula(operand)
        self.operand = operand

    @property
    def children(self):
        return (self.operand,)

    @property
    def horizon(self):
        return self.operand.horizon

    @property
    def bounds(self):
        lo, hi = self.operand.bounds
        return (-hi, -lo)

    def _eval(self, ctx):
        return -ctx.evaluate(self.operand)

    def to_text(self):
        return f"!{_wrap(self.operand)}"

    def __eq__(self, other):
        return isinstance(other, Not) and self.operand == other.operand

    __hash__ = Formula.__hash__


class _NAry(Formula):
    symbol = ""

    def __init__(self, *operands: Formula):
        if len(operands) < 1:
            raise ValueError(f"{type(self).__name__} needs at least one operand")
        flat: list[Formula] = []
        for o in operands:
            _check_formula(o)
            # associativity: a & (b & c) is a & b & c
            flat.extend(o.operands if type(o) is type(self) else (o,))
        self.operands = tuple(flat)

    @property
    def children(self):
        return self.operands

    @property
    def horizon(self):
        return max(o.horizon for o in self.operands)

    def to_text(self):
        return f" {self.symbol} ".join(_wrap(o, allow=type(self)) for o in self.operands)

    def __eq__(self, other):
        return type(self) is type(other) and self.operands == other.operands

    __hash__ = Formula.__hash__


class _Lattice(_NAry):
    """And / Or: the robustness is the min / max of the operands'."""

    _pick = staticmethod(min)
    _reduce = np.minimum

    @property
    def bounds(self):
        bs = [o.bounds for o in self.operands]
        return (self._pick(b[0] for b in bs), self._pick(b[1] for b in bs))

    def _eval(self, ctx):
        vals = [ctx.evaluate(o) for o in self.operands]
        return self._reduce.reduce(vals) if len(vals) > 1 else vals[0]


class And(_Lattice):
    symbol = "&"


class Or(_Lattice):
    symbol = "|"
    _pick = staticmethod(max)
    _reduce = np.maximum


# ---------------------------------------------------------------------------- temporal
def _check_interval(a, b, what: str) -> tuple[float, float]:
    for name, v in (("a", a), ("b", b)):
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise ValueError(f"{what}: bound {name} must be a finite number, got {v!r}")
    if a < 0:
        raise ValueError(f"{what}: the interval [{a}, {b}] has a negative bound")
    if b < a:
        raise ValueError(f"{what}: the interval [{a}, {b}] has b < a")
    return float(a), float(b)


class _Temporal(Formula):
    name = ""

    def __init__(self, a: float, b: float, operand: Formula):
        self.a, self.b = _check_interval(a, b, self.name)
        _check_formula(operand)
        self.operand = operand

    @property
    def children(self):
        return (self.operand,)

    @property
    def horizon(self):
        return self.b + self.operand.horizon

    @property
    def bounds(self):
        return self.operand.bounds

    @property
    def temporal_depth(self):
        return 1 + self.operand.temporal_depth

    def to_text(self):
        return f"{self.name}[{_num(self.a)},{_num(self.b)}]{_wrap(self.operand, always=True)}"

    def __eq__(self, other):
        return type(self) is type(other) and (self.a, self.b) == (other.a, other.b) and self.operand == other.operand

    __hash__ = Formula.__hash__


class Always(_Temporal):
    """G[a,b] phi: phi holds at every time in [t + a, t + b]."""

    name = "G"

    def _eval(self, ctx):
        lo, hi = _window_indices(self.a, self.b, ctx.dt, "G")
        return window_min(ctx.evaluate(self.operand), lo, hi)


class Eventually(_Temporal):
    """F[a,b] phi: phi holds at some time in [t + a, t + b]."""

    name = "F"

    def _eval(self, ctx):
        lo, hi = _window_indices(self.a, self.b, ctx.dt, "F")
        return window_max(ctx.evaluate(self.operand), lo, hi)


class Until(Formula):
    """phi U[a,b] psi: psi holds at some t' in [t + a, t + b] and phi holds on [t, t')."""

    def __init__(self, a: float, b: float, left: Formula, right: Formula):
        self.a, self.b = _check_interval(a, b, "U")
        _check_formula(left)
        _check_formula(right)
        self.left, self.right = left, right

    @property
    def children(self):
        return (self.left, self.right)

    @property
    def horizon(self):
        return self.b + max(self.left.horizon, self.right.horizon)

    @property
    def bounds(self):
        (l0, _), (r0, r1) = self.left.bounds, self.right.bounds
        return (min(l0, r0), r1)

    @property
    def temporal_depth(self):
        return 1 + max(self.left.temporal_depth, self.right.temporal_depth)

    def _eval(self, ctx):
        lo, hi = _window_indices(self.a, self.b, ctx.dt, "U")
        return until_kernel(ctx.evaluate(self.left), ctx.evaluate(self.right), lo, hi)

    def to_text(self):
        return f"{_wrap(self.left, always=True)} U[{_num(self.a)},{_num(self.b)}] {_wrap(self.right, always=True)}"

    def __eq__(self, other):
        return (
            isinstance(other, Until)
            and (self.a, self.b) == (other.a, other.b)
            and self.left == other.left
            and self.right == other.right
        )

    __hash__ = Formula.__hash__


# ---------------------------------------------------------------------------- helpers
def _num(v: float) -> str:
    return repr(float(v)) if not float(v).is_integer() else str(int(v))


def _wrap(f: Formula, allow=None, always: bool = False) -> str:
    """Text of an operand, parenthesised where the grammar needs it."""
    text = f.to_text()
    if always or (isinstance(f, (_NAry, Until)) and not (allow is not None and isinstance(f, allow))):
        return f"({text})"
    return text


def F(a: float, b: float, phi: Formula) -> Eventually:
    """F[a,b] phi (eventually)."""
    return Eventually(a, b, phi)


def G(a: float, b: float, phi: Formula) -> Always:
    """G[a,b] phi (always)."""
    return Always(a, b, phi)


def U(a: float, b: float, phi: Formula, psi: Formula) -> Until:
    """phi U[a,b] psi (until)."""
    return Until(a, b, phi, psi)


def norm_ball(center, radius: float, signal: str = "p") -> NormBall:
    """norm(signal - center) <= radius."""
    return NormBall(signal, tuple(center), radius)

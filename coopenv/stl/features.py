"""Formula-generic task features: for each predicate of a task, where the object stands against it
and when it matters, so that one observation serves every formula (a learned leader that sees
only the active funnel target needs funnels, which most formulas do not have).

A predicate's **window** is the absolute time span over which the formula reads it, from the
temporal operators above it: ``F[a,b]`` and ``G[a,b]`` shift their operand's window by [a, b],
``phi U[a,b] psi`` reads ``psi`` on [a, b] and ``phi`` on [0, b] (shifted as its parents are); a
predicate under no operator is read at time 0. Its **role** is the operator that reads it
(eventually, always, until-left, until-right; ``always`` for one read at time 0), its **kind** the
predicate's shape, its **margin** the predicate function's value (positive: holds), negated below
a ``!``, and the **gradient** that margin's gradient with respect to the predicate's signal.

Per predicate, :data:`PREDICATE_FIELDS` (18 numbers); a block of ``max_predicates`` rows, the
unused ones all zero (``mask`` 0). Rows are ordered by window (opening, then closing time), ties in
the formula's order, so the same formula always fills the same rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .formula import SIGNALS, Always, Component, Eventually, Formula, NormBall, Not, Predicate, TrueFormula, Until

__all__ = ["PREDICATE_BOUNDS", "predicate_block_bounds", "PREDICATE_FIELDS", "PREDICATE_SLICES", "PREDICATE_SIZE",
           "PREDICATE_KINDS", "PREDICATE_ROLES",
           "PredicateEntry", "predicate_entries", "PredicateFeatures"]

#: (name, size) of one predicate's row.
PREDICATE_FIELDS = (
    ("mask", 1),            # 1 for a predicate of the task, 0 for an unused row
    ("margin", 1),          # the predicate function's value at the current sample (negated under !)
    ("gradient", 3),        # d margin / d signal (unit length for a ball, a unit axis for a half-space)
    ("time_to_open", 1),    # s until its window opens (negative once open)
    ("time_to_close", 1),   # s until its window closes (negative once closed)
    ("kind", 3),            # one-hot: inside a ball, outside a ball, a half-space
    ("role", 4),            # one-hot: eventually, always, until-left, until-right
    ("signal", 4),          # one-hot over SIGNALS (p, eta, v, w)
)
PREDICATE_SIZE = sum(size for _, size in PREDICATE_FIELDS)
PREDICATE_KINDS = ("inside_ball", "outside_ball", "half_space")
PREDICATE_ROLES = ("eventually", "always", "until_left", "until_right")
#: name -> slice of a row (the one definition the block's writer and its readers share)
PREDICATE_SLICES: dict[str, slice] = {}
_start = 0
for _name, _size in PREDICATE_FIELDS:
    PREDICATE_SLICES[_name] = slice(_start, _start + _size)
    _start += _size
_OFFSETS = {name: sl.start for name, sl in PREDICATE_SLICES.items()}
#: (low, high) of the row's bounded fields: the mask and the one-hots in [0, 1], the gradient's
#: components in [-1, 1] (a unit vector or a unit axis); margins and times are unbounded.
PREDICATE_BOUNDS = {"mask": (0.0, 1.0), "gradient": (-1.0, 1.0), "kind": (0.0, 1.0), "role": (0.0, 1.0),
                    "signal": (0.0, 1.0)}


def predicate_block_bounds(max_predicates: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of a block of ``max_predicates`` rows (:data:`PREDICATE_BOUNDS`)."""
    low, high = np.full(PREDICATE_SIZE, -math.inf), np.full(PREDICATE_SIZE, math.inf)
    for name, (lo, hi) in PREDICATE_BOUNDS.items():
        low[PREDICATE_SLICES[name]], high[PREDICATE_SLICES[name]] = lo, hi
    return np.tile(low, max_predicates), np.tile(high, max_predicates)


@dataclass(frozen=True)
class PredicateEntry:
    """One predicate as the formula reads it: its window [opens, closes] (s), role and sign."""

    predicate: Predicate
    opens: float
    closes: float
    role: str
    negated: bool = False

    @property
    def kind(self) -> str:
        if isinstance(self.predicate, NormBall):
            return "inside_ball" if self.predicate.inside else "outside_ball"
        return "half_space"


def predicate_entries(formula: Formula) -> list[PredicateEntry]:
    """Every predicate occurrence of the formula with its window and role (see the module)."""
    found: list[PredicateEntry] = []

    def walk(f: Formula, lo: float, hi: float, role: str, negated: bool) -> None:
        if isinstance(f, Predicate):
            if not isinstance(f, (NormBall, Component)):
                raise TypeError(f"predicate features: unknown predicate type {type(f).__name__}")
            found.append(PredicateEntry(f, lo, hi, role, negated))
        elif isinstance(f, TrueFormula):
            return
        elif isinstance(f, Not):
            walk(f.operand, lo, hi, role, not negated)
        elif isinstance(f, Eventually):
            walk(f.operand, lo + f.a, hi + f.b, "eventually", negated)
        elif isinstance(f, Always):
            walk(f.operand, lo + f.a, hi + f.b, "always", negated)
        elif isinstance(f, Until):
            walk(f.left, lo, hi + f.b, "until_left", negated)
            walk(f.right, lo + f.a, hi + f.b, "until_right", negated)
        else:  # And, Or
            for child in f.children:
                walk(child, lo, hi, role, negated)

    walk(formula, 0.0, 0.0, "always", False)
    order = sorted(range(len(found)), key=lambda i: (found[i].opens, found[i].closes, i))
    return [found[i] for i in order]


class PredicateFeatures:
    """The block of predicate rows for one task (see the module).

    Args:
        formula: the task's formula.
        max_predicates: rows in the block; a formula with more predicate occurrences is refused
            (ValueError naming the count), never cut short.
    """

    def __init__(self, formula: Formula, max_predicates: int):
        self.entries = predicate_entries(formula)
        self.max_predicates = int(max_predicates)
        if len(self.entries) > self.max_predicates:
            raise ValueError(
                f"predicate_features: the task has {len(self.entries)} predicate occurrences and the block holds "
                f"{self.max_predicates}; raise predicate_features to at least {len(self.entries)} ({formula})"
            )
        self.size = self.max_predicates * PREDICATE_SIZE
        # the constant part of every row, filled once
        self._static = np.zeros((self.max_predicates, PREDICATE_SIZE))
        for row, e in zip(self._static, self.entries):
            row[_OFFSETS["mask"]] = 1.0
            row[_OFFSETS["kind"] + PREDICATE_KINDS.index(e.kind)] = 1.0
            row[_OFFSETS["role"] + PREDICATE_ROLES.index(e.role)] = 1.0
            row[_OFFSETS["signal"] + SIGNALS.index(e.predicate.signal)] = 1.0

    def block(self, t: float, signals: dict) -> np.ndarray:
        """The flat block at time ``t`` for the current sample ``signals`` (name -> 3 values)."""
        out = self._static.copy()
        m, g, o, c = _OFFSETS["margin"], _OFFSETS["gradient"], _OFFSETS["time_to_open"], _OFFSETS["time_to_close"]
        for row, e in zip(out, self.entries):
            x = np.asarray(signals[e.predicate.signal], dtype=float)
            margin, grad = _margin_and_gradient(e.predicate, x)
            sign = -1.0 if e.negated else 1.0
            row[m] = sign * margin
            row[g:g + 3] = sign * grad
            row[o] = e.opens - t
            row[c] = e.closes - t
        return out.reshape(-1)


def _margin_and_gradient(p: Predicate, x: np.ndarray) -> tuple[float, np.ndarray]:
    if isinstance(p, NormBall):
        d = x - np.asarray(p.center)
        n = math.sqrt(float(d @ d))
        unit = d / n if n > 0 else np.zeros(3)
        return (p.radius - n, -unit) if p.inside else (n - p.radius, unit)
    grad = np.zeros(3)
    grad[p.index] = -1.0 if p.upper else 1.0
    return p.value_at(x), grad

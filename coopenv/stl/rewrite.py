"""Rewriting a formula into the branches the planner compiles: a disjunction of conjunctions of the
conjuncts :mod:`coopenv.stl.planning` takes, each branch implying the formula.

:func:`plan_branches` returns branches B_1 ... B_n with ``B_i -> formula`` for every i (each rule
below is an implication, most an equivalence), so a plan that satisfies one branch with
robustness >= margin satisfies the formula. The rules:

* ``&`` and ``|`` are multiplied out into a disjunction of conjunctions (at most
  :data:`MAX_BRANCHES` branches);
* ``F[a,b](A | B)`` is ``F[a,b] A | F[a,b] B``; ``G[a,b](A & B)`` is ``G[a,b] A & G[a,b] B``;
  ``phi U[a,b] (A | B)`` is implied by ``phi U[a,b] A`` and by ``phi U[a,b] B``;
* a region to be reached that is a box or a half-space (``p[i] <= c`` conjunctions) is replaced
  by a ball inside it (:func:`inscribed_ball`: the largest up to :data:`REGION_RADIUS`, centred on
  the region's middle along its bounded axes and nearest the plan's start along the others); the
  left side of an until that is a ball is replaced by the cube inside it (half-width r / sqrt(3));
* ``F[a,b] G[c,d] X`` (reach X sometime in [a, b], then stay for [c, d]) is implied by
  ``G[t+c,t+d] X`` for each t in [a, b]: one branch for t = b (the most time to get there), t = a
  and the middle;
* ``G[a,b] F[c,d] X`` (a patrol: in every window [t+c, t+d], t in [a, b], a visit to X) is implied
  by visits ``G[v,v] X`` at v_0 in [a+c, a+d] and every ``d - c - 2 PATROL_SLACK`` after, up to
  the first v >= b + c. Several patrols in one conjunction (``G[a,b](F[0,tau] A & F[0,tau] B)``)
  have their first visits staggered by a share of the period each, so the visits alternate.

Anything else is left as it is (the planner then names it as a conjunct it does not take). A
free axis of a region (no bound) takes the start's coordinate: a plan made again mid-episode from
another position may place the ball elsewhere in the region.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .formula import Always, And, Component, Eventually, Formula, NormBall, Or, Until

__all__ = ["plan_branches", "inscribed_ball", "box_of", "MAX_BRANCHES", "REGION_RADIUS", "PATROL_SLACK"]

#: the most branches a formula is multiplied out into (beyond: the planner refuses it)
MAX_BRANCHES = 64
#: the largest radius of the ball put inside a box or half-space to be reached (m)
REGION_RADIUS = 0.2
#: each patrol visit comes this much inside its window (s): the sampled robustness sees it
PATROL_SLACK = 0.1


class TooManyBranches(ValueError):
    """The formula multiplies out into more than :data:`MAX_BRANCHES` branches."""


def box_of(f: Formula) -> tuple[np.ndarray, np.ndarray] | None:
    """A conjunction of ``p[i] <= c`` / ``p[i] >= c`` as (lo, hi) (inf where free), else None."""
    parts = f.operands if isinstance(f, And) else (f,)
    lo, hi = np.full(3, -math.inf), np.full(3, math.inf)
    for c in parts:
        if not (isinstance(c, Component) and c.signal == "p"):
            return None
        if c.upper:
            hi[c.index] = min(hi[c.index], c.threshold)
        else:
            lo[c.index] = max(lo[c.index], c.threshold)
    return lo, hi


def inscribed_ball(lo, hi, start) -> NormBall | None:
    """The largest ball (radius up to :data:`REGION_RADIUS`) inside the box (lo, hi): centred on
    the box's middle along each axis bounded on both sides, and elsewhere at the point nearest
    ``start`` (shrunk by the radius); None for an empty box."""
    lo, hi, start = (np.asarray(v, dtype=float) for v in (lo, hi, start))
    widths = hi - lo
    if np.any(widths <= 0):
        return None
    radius = min(REGION_RADIUS, float(np.min(np.where(np.isfinite(widths), widths / 2, math.inf))))
    bounded = np.isfinite(lo) & np.isfinite(hi)
    center = np.where(bounded, 0.5 * (np.where(bounded, lo, 0.0) + np.where(bounded, hi, 0.0)),
                      np.clip(start, lo + radius, hi - radius))
    return NormBall("p", tuple(np.round(center, 6)), round(radius, 6))


def _region_as_ball(f: Formula, start) -> Formula:
    """A box or half-space to be reached as the ball inside it; anything else unchanged."""
    box = box_of(f)
    if box is None:
        return f
    ball = inscribed_ball(*box, start)
    return f if ball is None else ball


def _ball_as_box(f: Formula) -> Formula:
    """A ball to stay in (an until's left side) as the cube inside it; anything else unchanged."""
    if isinstance(f, NormBall) and f.signal == "p" and f.inside:
        half = f.radius / math.sqrt(3.0)
        parts = [Component("p", i, round(c + s * half, 6), upper=s > 0) for i, c in enumerate(f.center)
                 for s in (-1.0, 1.0)]
        return And(*parts)
    if isinstance(f, Or):
        return Or(*(_ball_as_box(o) for o in f.operands))
    return f


def _is_region(f: Formula) -> bool:
    return (isinstance(f, NormBall) and f.signal == "p" and f.inside) or box_of(f) is not None


def _product(parts: list[list[list[Formula]]]) -> list[list[Formula]]:
    size = math.prod(len(p) for p in parts)
    if size > MAX_BRANCHES:
        raise TooManyBranches(f"the formula multiplies out into {size} branches, more than {MAX_BRANCHES}")
    return [[c for conj in combo for c in conj] for combo in itertools.product(*parts)]


def _dnf(f: Formula, start) -> list[list[Formula]]:
    """A disjunction (list) of conjunctions (lists of conjuncts), each implying ``f``."""
    if isinstance(f, And):
        return _product([_dnf(o, start) for o in f.operands])
    if isinstance(f, Or):
        out = [conj for o in f.operands for conj in _dnf(o, start)]
        if len(out) > MAX_BRANCHES:
            raise TooManyBranches(f"the formula has {len(out)} branches, more than {MAX_BRANCHES}")
        return out
    if isinstance(f, Eventually):
        g = f.operand
        if isinstance(g, Or):
            return _dnf(Or(*(Eventually(f.a, f.b, o) for o in g.operands)), start)
        if isinstance(g, Always) and _is_region(g.operand):
            x = _region_as_ball(g.operand, start)
            times = sorted({f.b, f.a, 0.5 * (f.a + f.b)}, reverse=True)
            return [[Always(round(t + g.a, 6), round(t + g.b, 6), x)] for t in times]
        if box_of(g) is not None:
            return [[Eventually(f.a, f.b, _region_as_ball(g, start))]]
        return [[f]]
    if isinstance(f, Always):
        g = f.operand
        if isinstance(g, And) and box_of(g) is None:  # (a box stays one region)
            return _product([_dnf(Always(f.a, f.b, o), start) for o in g.operands])
        if isinstance(g, Eventually) and _is_region(g.operand):
            return [[Always(f.a, f.b, Eventually(g.a, g.b, _region_as_ball(g.operand, start)))]]
        return [[f]]
    if isinstance(f, Until):
        right = f.right
        if isinstance(right, Or):
            return _dnf(Or(*(Until(f.a, f.b, f.left, o) for o in right.operands)), start)
        return [[Until(f.a, f.b, _ball_as_box(f.left), _region_as_ball(right, start))]]
    return [[f]]


def _is_patrol(c: Formula) -> bool:
    return (isinstance(c, Always) and isinstance(c.operand, Eventually) and isinstance(c.operand.operand, NormBall)
            and c.operand.operand.inside and c.operand.b - c.operand.a > 2 * PATROL_SLACK)


def _patrol_visits(conjuncts: list[Formula]) -> list[Formula]:
    """Each patrol ``G[a,b] F[c,d] X`` of the conjunction as its visits ``G[v,v] X`` (module)."""
    patrols = [c for c in conjuncts if _is_patrol(c)]
    if not patrols:
        return conjuncts
    out = [c for c in conjuncts if not _is_patrol(c)]
    n = len(patrols)
    for j, c in enumerate(patrols):
        assert isinstance(c, Always) and isinstance(c.operand, Eventually)  # (_is_patrol)
        inner = c.operand
        period = inner.b - inner.a - 2 * PATROL_SLACK
        v = c.a + inner.b - PATROL_SLACK - period * j / n
        last = c.b + inner.a
        while True:
            out.append(Always(round(v, 6), round(v, 6), inner.operand))
            if v >= last - 1e-9:
                break
            v += period
    return out


def plan_branches(formula: Formula, start) -> list[Formula]:
    """The branches of ``formula`` (module docstring), each a conjunct or a conjunction; a formula
    already in that shape comes back as its own branches (equal formulas, the same text).
    :class:`TooManyBranches` (a ValueError) beyond :data:`MAX_BRANCHES`."""
    out = []
    for conj in _dnf(formula, start):
        conj = _patrol_visits(conj)
        out.append(conj[0] if len(conj) == 1 else And(*conj))
    return out

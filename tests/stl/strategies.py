"""Hypothesis strategies for random STL formulas over predicate signals, and the rtamt oracle."""

from __future__ import annotations

from functools import cache

import numpy as np
from hypothesis import strategies as st

from coopenv.stl import Always, And, Component, Eventually, Not, Or, Until

N_PREDICATES = 3


def predicates():
    # predicate m{i} >= 0 on signal p component i: its margin is p[:, i] itself
    return st.integers(0, N_PREDICATES - 1).map(lambda i: Component("p", i, 0.0, upper=False))


def intervals(dt: float, max_steps: int = 6):
    return st.tuples(st.integers(0, max_steps), st.integers(0, max_steps)).map(
        lambda ab: (ab[0] * dt, (ab[0] + ab[1]) * dt)
    )


@cache
def formulas(dt: float, max_leaves: int = 8):
    """Random nested formulas over :func:`predicates`, intervals on the grid of ``dt``. One strategy
    per ``(dt, max_leaves)``, built once: a strategy built afresh inside a ``flatmap`` is validated
    again on every draw, which cost Hypothesis more than the oracle it feeds."""
    def extend(children):
        return st.one_of(
            children.map(Not),
            st.tuples(children, children).map(lambda c: And(*c)),
            st.tuples(children, children).map(lambda c: Or(*c)),
            st.tuples(intervals(dt), children).map(lambda x: Always(x[0][0], x[0][1], x[1])),
            st.tuples(intervals(dt), children).map(lambda x: Eventually(x[0][0], x[0][1], x[1])),
            st.tuples(intervals(dt), children, children).map(lambda x: Until(x[0][0], x[0][1], x[1], x[2])),
        )

    return st.recursive(predicates(), extend, max_leaves=max_leaves)


def to_rtamt(f) -> str:
    """rtamt's syntax for a formula over predicates ``m{i} >= 0``."""
    if isinstance(f, Component):
        return f"(m{f.index} >= 0)"
    if isinstance(f, Not):
        return f"(not {to_rtamt(f.operand)})"
    if isinstance(f, And):
        return "(" + " and ".join(to_rtamt(o) for o in f.operands) + ")"
    if isinstance(f, Or):
        return "(" + " or ".join(to_rtamt(o) for o in f.operands) + ")"
    if isinstance(f, Always):
        return f"(always[{f.a:g},{f.b:g}] {to_rtamt(f.operand)})"
    if isinstance(f, Eventually):
        return f"(eventually[{f.a:g},{f.b:g}] {to_rtamt(f.operand)})"
    if isinstance(f, Until):
        return f"({to_rtamt(f.left)} until[{f.a:g},{f.b:g}] {to_rtamt(f.right)})"
    raise TypeError(type(f))


def rtamt_robustness_signal(f, times, p: np.ndarray, dt: float) -> np.ndarray:
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    for i in range(N_PREDICATES):
        spec.declare_var(f"m{i}", "float")
    spec.set_sampling_period(dt, "s", 0.1)
    spec.spec = to_rtamt(f)
    spec.parse()
    data = {"time": [float(t) for t in times]}
    for i in range(N_PREDICATES):
        data[f"m{i}"] = [float(v) for v in p[:, i]]
    out = spec.evaluate(data)
    return np.array([r for _, r in out], dtype=float)

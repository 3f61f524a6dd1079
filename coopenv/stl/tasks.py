"""Named tasks: the paper's Section VI formula and seeded task families for training and evaluation.

A :class:`Task` holds its formula (and the text it was parsed from), its horizon and the object's
start position. Families draw their parameters from a seed: training draws seeds below
:data:`EVAL_SEED_START`; held-out evaluation uses seeds from it up.

* ``paper``: the paper's formula (five F visits and a final G, radius 3 m, 350 s).
* ``reach``: reach a random target 0.4-1.2 m away within 10-16 s and hold it for 5 s (radius 0.1 m).
* ``sequence``: ``k`` waypoints (default 3), each 0.4-1.0 m from the last, each within its own
  10-15 s window, radius 0.15 m, the last held for 5 s.
* ``lift``: reach a target 0.2-0.8 m away that is also 5-10 cm higher or lower (heights inside
  :data:`LIFT_HEIGHTS`) within 15-20 s and hold it for 5 s (radius 0.1 m).

:data:`LIFT_HEIGHTS` is the band of object heights the lift family draws from: inside the default
team's vertical workspace (0.275-0.520 m for 2 or 3 followers, measured by
:func:`coopenv.sim.workspace.vertical_workspace`; a test keeps the two in step).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..validation import check_int
from .formula import Formula
from .funnels import FunnelSchedule, compile_funnels
from .parser import STLParseError, parse

__all__ = [
    "Task",
    "PAPER_FORMULA",
    "EVAL_SEED_START",
    "TASK_FAMILIES",
    "make_task",
    "paper_task",
    "reach_task",
    "sequence_task",
    "lift_task",
    "LIFT_HEIGHTS",
]

PAPER_FORMULA = (
    "F[0,55](norm(p - [1,1,0.4]) <= 3) & F[55,105](norm(p - [0,1.414,0.4]) <= 3) & "
    "F[105,155](norm(p - [-1,1,0.4]) <= 3) & F[155,205](norm(p - [-1.414,0,0.4]) <= 3) & "
    "F[205,255](norm(p - [0,0,0.4]) <= 3) & G[255,350](norm(p - [0,0,0.4]) <= 3)"
)
#: Seeds from here up are never drawn in training: held-out evaluation uses them.
EVAL_SEED_START = 10_000
DEFAULT_START = (0.0, 0.0, 0.4)
#: Object heights (m) the lift family's targets lie in: the team's workspace, less 2.5 cm.
LIFT_HEIGHTS = (0.30, 0.50)


@dataclass(frozen=True)
class Task:
    """An STL task for the object: formula, horizon (s), start position, family and seed."""

    name: str
    text: str
    formula: Formula
    start: tuple[float, float, float] = DEFAULT_START
    seed: int | None = None

    @property
    def horizon(self) -> float:
        return self.formula.horizon

    def schedule(self, margin: float = 0.02, **kwargs) -> FunnelSchedule:
        """The leader's funnel schedule compiled from the formula (the paper's fragment only)."""
        return compile_funnels(self.formula, self.start, margin=margin, **kwargs)


def _fmt(v: float) -> str:
    return f"{v:.3f}".rstrip("0").rstrip(".") if v != 0 else "0"


def _ball(c) -> str:
    return f"norm(p - [{_fmt(c[0])},{_fmt(c[1])},{_fmt(c[2])}])"


def paper_task(seed: int | None = None, start=DEFAULT_START) -> Task:
    return Task("paper", PAPER_FORMULA, parse(PAPER_FORMULA), tuple(start), seed)


def reach_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    rng = np.random.default_rng(seed)
    d, bearing = rng.uniform(0.4, 1.2), rng.uniform(-np.pi, np.pi)
    deadline = round(float(rng.uniform(10.0, 16.0)), 1)
    c = np.round(np.asarray(start) + [d * np.cos(bearing), d * np.sin(bearing), 0.0], 3)
    text = (
        f"F[0,{_fmt(deadline)}]({_ball(c)} <= {_fmt(radius)}) & "
        f"G[{_fmt(deadline)},{_fmt(deadline + hold)}]({_ball(c)} <= {_fmt(radius)})"
    )
    return Task("reach", text, parse(text), tuple(start), seed)


def sequence_task(seed: int, k: int = 3, start=DEFAULT_START, radius: float = 0.15, hold: float = 5.0) -> Task:
    check_int("k (waypoints)", k, low=1)
    rng = np.random.default_rng(seed)
    parts, t, pos = [], 0.0, np.asarray(start, dtype=float)
    for _ in range(k):
        d, bearing = rng.uniform(0.4, 1.0), rng.uniform(-np.pi, np.pi)
        pos = np.round(pos + [d * np.cos(bearing), d * np.sin(bearing), 0.0], 3)
        t_next = round(t + float(rng.uniform(10.0, 15.0)), 1)
        parts.append(f"F[{_fmt(t)},{_fmt(t_next)}]({_ball(pos)} <= {_fmt(radius)})")
        t = t_next
    parts.append(f"G[{_fmt(t)},{_fmt(t + hold)}]({_ball(pos)} <= {_fmt(radius)})")
    text = " & ".join(parts)
    return Task("sequence", text, parse(text), tuple(start), seed)


def lift_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    rng = np.random.default_rng(seed)
    d, bearing = rng.uniform(0.2, 0.8), rng.uniform(-np.pi, np.pi)
    dz = rng.uniform(0.05, 0.10) * rng.choice((-1.0, 1.0))
    deadline = round(float(rng.uniform(15.0, 20.0)), 1)
    z = float(np.clip(start[2] + dz, *LIFT_HEIGHTS))
    c = np.round([start[0] + d * np.cos(bearing), start[1] + d * np.sin(bearing), z], 3)
    text = (
        f"F[0,{_fmt(deadline)}]({_ball(c)} <= {_fmt(radius)}) & "
        f"G[{_fmt(deadline)},{_fmt(deadline + hold)}]({_ball(c)} <= {_fmt(radius)})"
    )
    return Task("lift", text, parse(text), tuple(start), seed)


TASK_FAMILIES: dict[str, Callable[..., Task]] = {
    "paper": paper_task, "reach": reach_task, "sequence": sequence_task, "lift": lift_task,
}


def make_task(spec: str, seed: int | None = None, start=DEFAULT_START) -> Task:
    """A named family (``paper``, ``reach``, ``sequence``, ``lift``) drawn with ``seed``, or a formula text."""
    if not isinstance(spec, str):
        raise TypeError(f"task must be a family name or formula text, got {type(spec).__name__}")
    if spec in TASK_FAMILIES:
        if spec != "paper" and seed is None:
            seed = 0
        return TASK_FAMILIES[spec](seed=seed, start=start)
    try:
        formula = parse(spec)
    except STLParseError:
        if spec.isidentifier():  # a misspelt family name rather than a formula
            families = sorted(TASK_FAMILIES)
            raise ValueError(f"unknown task {spec!r}: expected one of {families} or an STL formula") from None
        raise
    return Task("formula", spec, formula, tuple(start), seed)

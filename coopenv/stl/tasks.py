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

Beyond the paper's fragment (compiled by :mod:`coopenv.stl.planning`):

* ``avoid``: reach and hold while always outside an obstacle ball that the straight path enters;
* ``either``: two targets in different directions, either one within the window, then hold;
* ``until``: stay in an L-shaped corridor until the target at its end is reached, then hold;
* ``mix``: one of reach, sequence, avoid, either and until, drawn from the seed.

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
from .planning import Plan, PlanConfig, compile_plan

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
    "avoid_task",
    "either_task",
    "until_task",
    "mix_task",
    "MIX_FAMILIES",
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
        """The leader's funnel schedule: :func:`~coopenv.stl.planning.compile_plan` (the paper's
        fragment, obstacles, disjunctions, until over boxes); with keyword arguments,
        :func:`compile_funnels`' own (the fragment only). FragmentError where no sound plan exists."""
        if kwargs:
            return compile_funnels(self.formula, self.start, margin=margin, **kwargs)
        return self.plan(PlanConfig(margin=margin)).schedule

    def plan(self, config: PlanConfig | None = None) -> Plan:
        """The extended compiler's plan for this task (branch taken, via-points, demand)."""
        return compile_plan(self.formula, self.start, config)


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


def _planar(start, d: float, bearing: float) -> np.ndarray:
    return np.round(np.asarray(start, dtype=float) + [d * np.cos(bearing), d * np.sin(bearing), 0.0], 3)


def _reach_and_hold(c, deadline: float, radius: float, hold: float) -> str:
    return (f"F[0,{_fmt(deadline)}]({_ball(c)} <= {_fmt(radius)}) & "
            f"G[{_fmt(deadline)},{_fmt(deadline + hold)}]({_ball(c)} <= {_fmt(radius)})")


def avoid_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    """Reach and hold a target 1.0-1.4 m away within 18-24 s while always staying out of an
    obstacle ball (radius 0.15-0.25 m) centred within 5 cm of the straight path's midpoint, so
    that the straight path enters it: ``reach & G[0,T](norm(p - c_o) >= r_o)``."""
    rng = np.random.default_rng(seed)
    d, bearing = rng.uniform(1.0, 1.4), rng.uniform(-np.pi, np.pi)
    deadline = round(float(rng.uniform(18.0, 24.0)), 1)
    r_obs = round(float(rng.uniform(0.15, 0.25)), 3)
    lateral = rng.uniform(-0.05, 0.05)
    c = _planar(start, d, bearing)
    mid = 0.5 * (np.asarray(start, dtype=float) + c)
    o = np.round(mid + lateral * np.array([-np.sin(bearing), np.cos(bearing), 0.0]), 3)
    text = (f"{_reach_and_hold(c, deadline, radius, hold)} & "
            f"G[0,{_fmt(deadline + hold)}]({_ball(o)} >= {_fmt(r_obs)})")
    return Task("avoid", text, parse(text), tuple(start), seed)


def either_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    """Two reach-and-hold targets 0.4-1.2 m away in directions at least 90 degrees apart, the same
    window of 10-16 s: either one will do, ``(F A & G A) | (F B & G B)``."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.4, 1.2, size=2)
    bearing_a = rng.uniform(-np.pi, np.pi)
    bearing_b = bearing_a + rng.choice((-1.0, 1.0)) * rng.uniform(np.pi / 2, np.pi)
    deadline = round(float(rng.uniform(10.0, 16.0)), 1)
    a, b = _planar(start, d[0], bearing_a), _planar(start, d[1], bearing_b)
    text = f"({_reach_and_hold(a, deadline, radius, hold)}) | ({_reach_and_hold(b, deadline, radius, hold)})"
    return Task("either", text, parse(text), tuple(start), seed)


def _box_text(lo, hi) -> str:
    parts = []
    for i in range(2):
        parts += [f"p[{i}] >= {_fmt(lo[i])}", f"p[{i}] <= {_fmt(hi[i])}"]
    return "(" + " & ".join(parts) + ")"


def until_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    """Stay inside an L-shaped corridor (two axis-aligned strips 0.30-0.40 m wide, legs of
    0.4-0.7 m, in a random orientation) until the target at the end of the second leg is reached
    within 18-24 s, then hold it: ``(strip_1 | strip_2) U[0,T] target & G[T,T+5] target``. The
    straight path to the target leaves the corridor."""
    rng = np.random.default_rng(seed)
    first = int(rng.integers(0, 2))  # the axis of the first leg (0: x, 1: y)
    second = 1 - first
    signs = rng.choice((-1.0, 1.0), size=2)
    legs = rng.uniform(0.4, 0.7, size=2)
    w = round(float(rng.uniform(0.15, 0.20)), 3)
    deadline = round(float(rng.uniform(18.0, 24.0)), 1)
    s0 = np.asarray(start, dtype=float)
    corner = s0.copy()
    corner[first] += signs[0] * legs[0]
    target = corner.copy()
    target[second] += signs[1] * legs[1]
    target[first] += rng.uniform(-0.02, 0.02)
    target = np.round(target, 3)
    end_pad = radius + 0.15  # room for the tube past the corner and the target

    def strip(a, b, axis):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        lo, hi = lo - w, hi + w
        lo[axis], hi[axis] = min(a[axis], b[axis]) - end_pad, max(a[axis], b[axis]) + end_pad
        return np.round(lo, 3), np.round(hi, 3)

    box1, box2 = strip(s0, corner, first), strip(corner, target, second)
    ball = f"{_ball(target)} <= {_fmt(radius)}"
    text = (f"({_box_text(*box1)} | {_box_text(*box2)}) U[0,{_fmt(deadline)}] ({ball}) & "
            f"G[{_fmt(deadline)},{_fmt(deadline + hold)}]({ball})")
    return Task("until", text, parse(text), tuple(start), seed)


#: The families a ``mix`` task is drawn from, with equal probability.
MIX_FAMILIES = ("reach", "sequence", "avoid", "either", "until")


def mix_task(seed: int, start=DEFAULT_START) -> Task:
    """One of :data:`MIX_FAMILIES` drawn from the seed, then that family's task (for a leader
    trained on several at once); the task's ``name`` is the family drawn."""
    rng = np.random.default_rng([seed, 0x313])
    family = MIX_FAMILIES[int(rng.integers(0, len(MIX_FAMILIES)))]
    return TASK_FAMILIES[family](seed=seed, start=start)


TASK_FAMILIES: dict[str, Callable[..., Task]] = {
    "paper": paper_task, "reach": reach_task, "sequence": sequence_task, "lift": lift_task,
    "avoid": avoid_task, "either": either_task, "until": until_task, "mix": mix_task,
}


def make_task(spec: str, seed: int | None = None, start=DEFAULT_START) -> Task:
    """A named family (:data:`TASK_FAMILIES`) drawn with ``seed``, or a formula text."""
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

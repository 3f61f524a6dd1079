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
* ``mix``: one of reach, sequence, avoid, either and until, drawn from the seed;
* ``patrol``: visit two regions again and again, ``G[0,T](F[0,tau] A & F[0,tau] B)``;
* ``slalom``: reach a target past two or three obstacles, each in the straight path's way;
* ``narrow``: reach a target through the gap between two obstacles, inside a lane that leaves no way
  round them; the gap is narrower than the compiler's tubes need, so PPC has no plan (the env says
  so) while the straight path through the gap satisfies the task;
* ``dwell``: reach a ball sometime in a window and then stay in it, ``F[a,b] G[0,h] A`` (nested).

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
    "patrol_task",
    "slalom_task",
    "narrow_task",
    "dwell_task",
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


def patrol_task(seed: int, start=DEFAULT_START, radius: float = 0.15) -> Task:
    """Two balls A and B, each 0.3-0.6 m from the start and 0.4-0.7 m apart; in every window of
    ``tau`` (14-18 s) from t = 0 to T (16-30 s) the object visits both:
    ``G[0,T](F[0,tau] A & F[0,tau] B)`` (horizon T + tau)."""
    rng = np.random.default_rng(seed)
    s0 = np.asarray(start, dtype=float)
    for _ in range(100):
        a, b = (_planar(start, rng.uniform(0.3, 0.6), rng.uniform(-np.pi, np.pi)) for _ in range(2))
        if 0.4 <= np.linalg.norm(a - b) <= 0.7 and min(np.linalg.norm(a - s0), np.linalg.norm(b - s0)) >= 0.3:
            break
    tau = round(float(rng.uniform(14.0, 18.0)), 1)
    horizon = round(float(rng.uniform(16.0, 30.0)), 1)
    text = (f"G[0,{_fmt(horizon)}](F[0,{_fmt(tau)}]({_ball(a)} <= {_fmt(radius)}) & "
            f"F[0,{_fmt(tau)}]({_ball(b)} <= {_fmt(radius)}))")
    return Task("patrol", text, parse(text), tuple(start), seed)


def _lateral(bearing: float) -> np.ndarray:
    return np.array([-np.sin(bearing), np.cos(bearing), 0.0])


def slalom_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    """Reach and hold a target 1.4-1.8 m away within 26-32 s past two or three obstacle balls
    (radius 0.12-0.16 m) spread along the straight path, alternately 3-8 cm to its left and right,
    so that the straight path enters each: ``reach & G[0,T+5](out of o_1) & ...``."""
    rng = np.random.default_rng(seed)
    d, bearing = rng.uniform(1.4, 1.8), rng.uniform(-np.pi, np.pi)
    deadline = round(float(rng.uniform(26.0, 32.0)), 1)
    n = int(rng.integers(2, 4))
    c = _planar(start, d, bearing)
    s0 = np.asarray(start, dtype=float)
    side = rng.choice((-1.0, 1.0))
    parts = [_reach_and_hold(c, deadline, radius, hold)]
    for k in range(n):
        along = s0 + (k + 1) / (n + 1) * (c - s0)
        o = np.round(along + side * (-1) ** k * rng.uniform(0.03, 0.08) * _lateral(bearing), 3)
        parts.append(f"G[0,{_fmt(deadline + hold)}]({_ball(o)} >= {_fmt(round(float(rng.uniform(0.12, 0.16)), 3))})")
    text = " & ".join(parts)
    return Task("slalom", text, parse(text), tuple(start), seed)


def narrow_task(seed: int, start=DEFAULT_START, radius: float = 0.1, hold: float = 5.0) -> Task:
    """Reach and hold a target 1.0-1.4 m away within 20-26 s through the gap (0.10-0.16 m between
    their surfaces) between two obstacle balls of radius 0.15 m either side of the straight path,
    65 % of the way along it (clear of the robots at the start), inside a lane (an axis-aligned box
    about the path) whose sides leave no way round them: ``reach & G[0,T+5](out of o_1) &
    G[0,T+5](out of o_2) & G[0,T+5](lane)``. The gap is narrower than a funnel tube the compiler
    would need (``NoSoundPlanError``: no PPC baseline); the straight path through it satisfies the
    task with robustness up to half the gap."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(1.0, 1.4)
    axis = int(rng.integers(0, 2))
    bearing = [0.0, np.pi / 2][axis] + float(rng.choice((0.0, np.pi)))  # along an axis: the lane is a box
    deadline = round(float(rng.uniform(20.0, 26.0)), 1)
    gap, r_obs = float(rng.uniform(0.10, 0.16)), 0.15
    s0 = np.asarray(start, dtype=float)
    c = _planar(start, d, bearing)
    mid = s0 + 0.65 * (c - s0)
    side = _lateral(bearing)
    o1, o2 = (np.round(mid + sign * (r_obs + gap / 2) * side, 3) for sign in (-1.0, 1.0))
    lo, hi = np.minimum(s0, c) - 0.3, np.maximum(s0, c) + 0.3
    other = 1 - axis
    # the lane's sides run through the balls' centres: no way round them
    lo[other], hi[other] = s0[other] - (r_obs + gap / 2), s0[other] + (r_obs + gap / 2)
    lo, hi = np.round(lo, 3), np.round(hi, 3)
    t_end = _fmt(deadline + hold)
    text = (f"{_reach_and_hold(c, deadline, radius, hold)} & G[0,{t_end}]({_ball(o1)} >= {_fmt(r_obs)}) & "
            f"G[0,{t_end}]({_ball(o2)} >= {_fmt(r_obs)}) & G[0,{t_end}]{_box_text(lo, hi)}")
    return Task("narrow", text, parse(text), tuple(start), seed)


def dwell_task(seed: int, start=DEFAULT_START, radius: float = 0.1) -> Task:
    """Reach a ball 0.4-1.2 m away sometime in a window [a, b] (a 8-12 s, b 4-8 s later) and stay in
    it for h (4-6 s) from then: ``F[a,b] G[0,h] A`` (nested; horizon b + h)."""
    rng = np.random.default_rng(seed)
    d, bearing = rng.uniform(0.4, 1.2), rng.uniform(-np.pi, np.pi)
    a = round(float(rng.uniform(8.0, 12.0)), 1)
    b = round(a + float(rng.uniform(4.0, 8.0)), 1)
    h = round(float(rng.uniform(4.0, 6.0)), 1)
    c = _planar(start, d, bearing)
    text = f"F[{_fmt(a)},{_fmt(b)}](G[0,{_fmt(h)}]({_ball(c)} <= {_fmt(radius)}))"
    return Task("dwell", text, parse(text), tuple(start), seed)


TASK_FAMILIES: dict[str, Callable[..., Task]] = {
    "paper": paper_task, "reach": reach_task, "sequence": sequence_task, "lift": lift_task,
    "avoid": avoid_task, "either": either_task, "until": until_task, "mix": mix_task,
    "patrol": patrol_task, "slalom": slalom_task, "narrow": narrow_task, "dwell": dwell_task,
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

"""The extended STL compiler: funnel plans for obstacles, choices and "until".

:func:`compile_funnels` handles the paper's fragment (eq. (9)): a conjunction of F[a,b] / G[a,b]
over balls the object must be inside. :func:`compile_plan` keeps PPC's guarantee on more:

* **a disjunction** at the top (``A | B``): every branch is compiled and the leader commits at
  the start to the one that asks the least of the team (:attr:`Plan.demand`: the largest fraction
  of a usable limit any of its legs asks, below), so the most margin against those limits; the
  others are not needed;
* **keep-out balls** ``G[a,b](norm(p - c) >= r)`` (obstacles): the leg that would cross one is
  re-planned around it (tangent lines and an arc, in the horizontal plane) and cut into
  via-points, each a short funnel whose whole tube clears the ball by the margin;
* **until** ``phi U[a,b] psi`` with ``psi`` a ball to be inside and ``phi`` a box or a union of
  boxes (axis-aligned half-spaces ``p[i] <= c``, ``p[i] >= c``: a corridor, an L-shaped passage):
  ``psi`` becomes the goal F[a,b] psi and the route runs through the boxes (via the centres of
  their overlaps), every tube inside one box shrunk by the margin until the goal is reached.

Soundness. PPC keeps each axis of the position error inside its funnel, |p_i - target_i| < gamma(t)
(Section V.D), so at every time the object lies in the box ``target +- gamma``. Each segment's
box at its widest (gamma_0) is checked against every constraint whose window overlaps the time
the segment is active: distance from a keep-out centre to the box >= r + margin, the box inside
a corridor box shrunk by margin, and the goals as :func:`compile_funnels` sizes them. A plan is
returned only when every check passes, so a trajectory inside the funnels satisfies the branch
(and the disjunction) with robustness >= margin; tests check that on random instances with
trajectories pushed to the boxes' worst points. Where no sound plan exists (a conjunct of
another shape, a start inside an obstacle, a corridor that does not reach the goal, an
infeasible window), :class:`NoSoundPlanError` says which conjunct and why: nothing is dropped
silently. ``ignore_keep_outs=True`` plans as if there were no obstacle: the contrast that shows
why the avoid family exists, never a baseline.

Feasibility. A plan is returned only when the team can follow it (:class:`TeamLimits`, on every
path, the fragment's too): no goal is due before the leader's ``start_delay``; every leg, from rest
at the last goal (or at the start delay) to rest inside the next goal by its funnels' settle time,
asks at most ``usable`` of the leader's force for the whole team's mass (at the least 4 L / S^2 of
acceleration, the bang-bang profile, plus the followers' damping at its peak speed 2 L / S), of the
bases' speed, and of the vertical force for the arms' and object's mass; and no funnel lasts less
than a control period. These are necessary conditions, checked against the least any trajectory
needs: a plan they pass can still ask PPC for more than the limits when the object strays to a
funnel's edge.

Via-point funnels use the planned (cosine) shape of :class:`FunnelSegment` with
gamma_0 = worst initial error + ``slack`` (rather than compile_funnels' 1.25 x + 5 cm), so that a
tube stays narrow: spacing + via bound + slack = ``tube``, the widest a constrained tube gets.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..validation import check_number, check_positive
from .formula import Always, And, Eventually, Formula, NormBall, Or, Until
from .funnels import FragmentError, FunnelSchedule, FunnelSegment, compile_funnels, group_by_centre
from .rewrite import TooManyBranches, box_of, plan_branches

__all__ = ["NoSoundPlanError", "MarginError", "REFUSAL_REASONS", "refusal_reason", "TeamLimits", "PlanConfig",
           "KeepOut", "StayIn", "Plan", "compile_plan",
           "branch_constraints", "hard_constraint", "past_violations", "constraint_margins", "box_distance", "box_of"]


class NoSoundPlanError(FragmentError):
    """No funnel plan that implies the formula exists (or none this compiler can find).

    :attr:`reason` groups the refusal: ``shape`` (a conjunct the compiler does not take),
    ``obstacle`` (no tube clears a keep-out), ``corridor`` (no tube stays in a region),
    ``force`` (a leg asks more than the team's limits), ``timing`` (a window too early or too short
    for the funnels), ``past`` (a plan made again whose branch is already broken)."""

    @property
    def reason(self) -> str:
        return refusal_reason(str(self))


#: the words of each refusal's message, by :attr:`NoSoundPlanError.reason` (first match wins)
REFUSAL_REASONS = (
    ("past", ("has broken", "every goal's window", "is being held", "give the trajectory so far")),
    ("force", ("infeasible for the team",)),
    ("obstacle", ("of the obstacle", "inside the obstacle")),
    ("corridor", ("corridor", "two untils overlap", "the region of")),
    ("timing", ("before the leader starts", "while the previous goal is held", "shorter than a control period",
                "do not hold", "must hold", "too short")),
    ("shape", ("no sound funnel plan for this conjunct", "left side of an until", "has no goal", "branches")),
)


def refusal_reason(message: str) -> str:
    """The group of a refusal's message (:data:`REFUSAL_REASONS`; ``other`` where none matches)."""
    for reason, words in REFUSAL_REASONS:
        if any(w in message for w in words):
            return reason
    return "other"


class MarginError(ValueError):
    """The plan's margin is not below a goal's radius: a setting the task cannot meet (not a
    refusal of the formula, so an env raises it rather than offering no funnels)."""


@dataclass(frozen=True)
class TeamLimits:
    """What the team can do: the numbers :func:`compile_plan` checks every leg of a plan against.

    The leader's wrench moves the whole team (eq. (8): the object and every robot, the bases
    following it in the null space), so a leg of horizontal length L from rest to rest in S seconds
    needs at least a peak acceleration 4 L / S^2 and a peak speed 2 L / S (the bang-bang profile, the
    least any trajectory can ask); against it stand the leader's force, less the followers' damping
    at that speed, and the bases' speed. The vertical part moves only the object and the arms. A
    plan may ask ``usable`` of each limit at most: the rest is PPC's to correct with.

    Attributes:
        mass: kg the leader moves horizontally (default 84.2: three youBots of 28.07 kg and the 0.05 kg
            slab; :func:`coopenv.team.team_limits` reads a scene's).
        vertical_mass: kg it moves vertically (default 18.2: the slab and the three arms).
        force: the leader's horizontal force (N; default 16, the short-task variants' limit).
        lift_force, press_force: its upward and downward force (N; defaults 1.2 and 6.0, what the
            compiled-funnel leader clips them to: an arm adds at most 1.54 N up, 7.66 N down).
        damping: the followers' summed damping on the object's velocity (N s/m; default 2.0: two
            followers with K_v = 1).
        max_speed: the bases' speed (m/s; default 0.8, the URDF's limit).
        usable: the fraction of every limit a plan may ask (default 0.5).
        control_period: the shortest a funnel segment may last (s; default 0.05, the envs' 20 Hz).
    """

    mass: float = 84.2
    vertical_mass: float = 18.2
    force: float = 16.0
    lift_force: float = 1.2
    press_force: float = 6.0
    damping: float = 2.0
    max_speed: float = 0.8
    usable: float = 0.5
    control_period: float = 0.05

    def __post_init__(self) -> None:
        for name in ("mass", "vertical_mass", "force", "lift_force", "press_force", "max_speed", "control_period"):
            check_positive(name, getattr(self, name))
        check_number("damping", self.damping, low=0.0)
        check_number("usable", self.usable, low=0.0, high=1.0, low_open=True)

    def leg_demand(self, length: float, rise: float, seconds: float) -> tuple[float, str]:
        """``(fraction, what)``: the largest fraction of a usable limit that moving ``length`` m
        horizontally and ``rise`` m vertically (negative: down) from rest to rest in ``seconds``
        asks at the least, and which limit that is (above 1: infeasible)."""
        if seconds <= 0.0:
            return math.inf, "no time"
        accel, speed = 4.0 * length / seconds**2, 2.0 * length / seconds
        vertical = self.vertical_mass * 4.0 * abs(rise) / seconds**2
        asks = {
            f"{self.mass * accel + self.damping * speed:.3g} N of the leader's {self.force:g} N": (
                self.mass * accel + self.damping * speed) / (self.usable * self.force),
            f"{speed:.3g} m/s of the bases' {self.max_speed:g} m/s": speed / (self.usable * self.max_speed),
            f"{vertical:.3g} N {'up' if rise > 0 else 'down'} of the leader's "
            f"{self.lift_force if rise > 0 else self.press_force:g} N": vertical / (
                self.usable * (self.lift_force if rise > 0 else self.press_force)),
        }
        what = max(asks, key=asks.get)
        return asks[what], what


@dataclass(frozen=True)
class PlanConfig:
    """Settings of :func:`compile_plan`.

    Attributes:
        margin: robustness every plan guarantees (m, default 0.02, as compile_funnels).
        tube: the widest a funnel gets on a leg with a keep-out or corridor (per axis, m;
            default 0.10): gamma_0 of each via-point funnel is at most this.
        via_bound: gamma_inf of a via-point funnel (m, default 0.03).
        slack: gamma_0 above the worst initial error (m, default 0.02).
        settle_fraction: a funnel settles after this fraction of its time (default 0.8).
        ignore_keep_outs: plan as if there were no obstacle (default False): the contrast
            "PPC ignoring the obstacle", not a sound baseline.
        start_delay: the time before the leader acts (s; default 0.6, the default
            :class:`~coopenv.control.LeaderConfig` ``start_delay``): a constrained first leg holds
            the start in a fixed funnel of width ``slack`` until then, rather than ask the object
            to converge while nobody pushes it.
        ramp: along a constrained leg the time per via-point follows a speed profile that
            rises from a quarter of its top over the first ``ramp`` metres and falls again over
            the last (m; default 0.2), so that the team is not asked to start or stop at once
            (a plan made mid-episode, ``start_time`` > 0, starts at the top: the object is moving).
        team: what the team can do (:class:`TeamLimits`; default the default team with the
            short-task variants' 16 N leader): every leg is checked against it.
        narrower: where a keep-out or a region leaves no room for a branch's tubes, the branch is
            planned again with ``tube``, ``via_bound`` and ``slack`` scaled by each of these in
            turn (default (0.8, 0.65); () plans at the full width only). A plan that fits at the
            full width is the same with or without them.
    """

    margin: float = 0.02
    tube: float = 0.10
    via_bound: float = 0.03
    slack: float = 0.02
    settle_fraction: float = 0.8
    ignore_keep_outs: bool = False
    start_delay: float = 0.6
    ramp: float = 0.2
    team: TeamLimits = field(default_factory=TeamLimits)
    narrower: tuple[float, ...] = (0.8, 0.65)

    def __post_init__(self) -> None:
        if not isinstance(self.narrower, tuple) or not all(
                isinstance(f, (int, float)) and not isinstance(f, bool) and 0 < f < 1 for f in self.narrower):
            raise ValueError(f"narrower must be a tuple of scales in (0, 1), got {self.narrower!r}")
        if not isinstance(self.team, TeamLimits):
            raise TypeError(f"team must be a TeamLimits, got {type(self.team).__name__}")
        for name in ("margin", "tube", "via_bound", "slack"):
            check_positive(name, getattr(self, name))
        check_number("start_delay", self.start_delay, low=0.0)
        check_positive("ramp", self.ramp)
        check_number("settle_fraction", self.settle_fraction, low=0.0, high=1.0, low_open=True)
        if self.spacing <= 0:
            raise ValueError(
                f"tube ({self.tube}) must exceed via_bound + slack ({self.via_bound} + {self.slack}): "
                "no room is left to move between via-points"
            )

    @property
    def spacing(self) -> float:
        """Distance between via-points (m): tube - via_bound - slack."""
        return self.tube - self.via_bound - self.slack


@dataclass(frozen=True)
class KeepOut:
    """``G[a,b](norm(p - center) >= radius)``: an obstacle the object must stay out of on [a, b]."""

    a: float
    b: float
    center: tuple[float, float, float]
    radius: float
    text: str


@dataclass(frozen=True)
class StayIn:
    """A union of boxes the object stays in on [since, until] (``lo``/``hi`` per box, +-inf where an
    axis is free): the left side of ``phi U[a,b] psi`` (since 0, until b, the right side's ``goal``)
    or a region ``G[a,b](box | ...)`` (since a, until b, no goal)."""

    until: float
    boxes: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...]
    text: str
    #: the right side's ball (centre, radius): once the object is in it, the corridor no longer binds
    goal: tuple[tuple[float, float, float], float] | None = None
    since: float = 0.0
    #: an until's a: its goal counts from then on, so the corridor binds at least until then
    goal_from: float = 0.0


@dataclass(frozen=True)
class Plan:
    """A compiled plan: the funnels, the branch they satisfy, and what went into them."""

    schedule: FunnelSchedule
    branch: int
    branch_text: str
    goals: tuple = ()  # (need, end, centre, radius, text) of the branch, as fragment_tasks gives them
    keep_outs: tuple[KeepOut, ...] = ()
    stay_ins: tuple[StayIn, ...] = ()
    via_points: int = 0
    demand: float = 0.0  # the largest fraction of a usable team limit a leg asks (TeamLimits.leg_demand)
    others: tuple[str, ...] = field(default=())  # why each other branch was not taken


# ------------------------------------------------------------------------------ decomposition

def _inside_ball(f: Formula) -> bool:
    return isinstance(f, NormBall) and f.signal == "p" and f.inside


def hard_constraint(c: Formula) -> KeepOut | StayIn | None:
    """A conjunct as the hard constraint it states: a keep-out ball ``G[a,b](norm(p - c) >= r)``,
    the corridor (left side) of ``box-union U[a,b] ball``, a region ``G[a,b](box | ...)``; None for
    any other conjunct (a goal, or a shape the compiler does not take). NoSoundPlanError for an
    until whose left side is not a union of boxes."""
    if isinstance(c, Always) and isinstance(c.operand, NormBall) and c.operand.signal == "p" and not c.operand.inside:
        ball = c.operand
        return KeepOut(c.a, c.b, ball.center, ball.radius, str(c))
    if isinstance(c, Always):
        options = c.operand.operands if isinstance(c.operand, Or) else (c.operand,)
        boxes = [box_of(o) for o in options]
        if all(b is not None for b in boxes):
            return StayIn(c.b, tuple((tuple(lo), tuple(hi)) for lo, hi in boxes), str(c), since=c.a)
        return None
    if isinstance(c, Until) and _inside_ball(c.right):
        options = c.left.operands if isinstance(c.left, Or) else (c.left,)
        boxes = [box_of(o) for o in options]
        if any(b is None for b in boxes):
            raise NoSoundPlanError(
                f"compile_plan: the left side of an until must be a box or a union of boxes "
                f"(p[i] <= c, p[i] >= c); this conjunct is not: {c}"
            )
        return StayIn(c.b, tuple((tuple(lo), tuple(hi)) for lo, hi in boxes), str(c),
                      goal=(tuple(c.right.center), float(c.right.radius)), goal_from=c.a)
    return None


def branch_constraints(branch: Formula):
    """A branch's conjuncts sorted into (goals, keep-outs, stay-ins); goals are
    (need, end, centre, radius, text) as :func:`coopenv.stl.fragment_tasks` gives them.
    NoSoundPlanError names the first conjunct of another shape."""
    goals, keep_outs, stay_ins = [], [], []
    for c in branch.operands if isinstance(branch, And) else (branch,):
        if isinstance(c, (Eventually, Always)) and _inside_ball(c.operand):
            need = c.b if isinstance(c, Eventually) else c.a
            goals.append((need, c.b, np.array(c.operand.center), c.operand.radius, str(c)))
            continue
        constraint = hard_constraint(c)
        if isinstance(constraint, KeepOut):
            keep_outs.append(constraint)
        elif isinstance(constraint, StayIn):
            if constraint.goal is not None:
                goals.append((c.b, c.b, np.array(c.right.center), c.right.radius, str(c)))
            stay_ins.append(constraint)
        else:
            raise NoSoundPlanError(
                "compile_plan: no sound funnel plan for this conjunct (the compiler takes F/G over "
                "norm(p - c) <= r, G over norm(p - c) >= r, box U[a,b] ball, and a disjunction of "
                f"such conjunctions at the top): {c}"
            )
    if not goals:
        raise NoSoundPlanError(
            f"compile_plan: the branch has no goal to reach (an F, a G inside a ball, an until): {branch}")
    return sorted(goals, key=lambda g: (g[0], g[1])), keep_outs, stay_ins


def past_violations(branch: Formula, history, start_time: float) -> list[str]:
    """The conjuncts of ``branch`` that the trajectory so far, ``history`` = (times, positions)
    sampled uniformly from t = 0 (as the robustness is) up to ``start_time``, has already broken:
    a goal whose window is over and was not met, or the part before ``start_time`` of a keep-out or
    of an until's corridor (left side) that the trajectory did not keep. A re-plan (compile_plan
    with ``start_time``) cannot mend these, so a branch with any of them is violated."""
    times, positions = (np.asarray(x, dtype=float) for x in history)
    if times.ndim != 1 or positions.shape != (times.size, 3) or times.size < 2:
        raise ValueError(f"history must be (times (T,), positions (T, 3)) with T >= 2, got {times.shape}, "
                         f"{positions.shape}")
    signals, broken = {"p": positions}, []
    for c in branch.operands if isinstance(branch, And) else (branch,):
        if isinstance(c, (Eventually, Always)) and _inside_ball(c.operand) and c.b < start_time:
            part = c  # the whole window is over: it was met or it is lost
        elif isinstance(c, Always) and c.a < start_time:  # a keep-out in force: its past part
            part = Always(c.a, min(c.b, float(times[-1])), c.operand)
        elif isinstance(c, Until) and c.b < start_time:
            part = c
        elif isinstance(c, Until):  # the corridor so far
            part = Always(0.0, min(start_time, float(times[-1])), c.left)
        else:
            continue
        if part.horizon > times[-1] - times[0] + 1e-9 or part.robustness(times, signals) < 0.0:
            broken.append(str(c))
    return broken


# ------------------------------------------------------------------------------ geometry

def box_distance(center, box_lo, box_hi) -> float:
    """Euclidean distance from a point to an axis-aligned box (0 inside)."""
    c = np.asarray(center, dtype=float)
    d = np.maximum(np.maximum(box_lo - c, c - box_hi), 0.0)
    return float(np.sqrt(d @ d))


def _box_inside(lo, hi, box, margin: float) -> bool:
    blo, bhi = np.asarray(box[0]), np.asarray(box[1])
    return bool(np.all(lo >= blo + margin - 1e-12) and np.all(hi <= bhi - margin + 1e-12))


def _point_in_box(p, box, inset: float) -> bool:
    blo, bhi = np.asarray(box[0]), np.asarray(box[1])
    return bool(np.all(p >= blo + inset) and np.all(p <= bhi - inset))


def _entry_point(b: np.ndarray, stay: StayIn, inset: float, reach: float) -> np.ndarray | None:
    """Where a route may stop short of an until's goal ``b`` that lies outside the corridor: the
    point of a box (shrunk by ``inset``) nearest ``b``, if it is within ``reach`` of ``b`` (a funnel
    settled there lies inside the goal ball, so the corridor binds no longer); else None."""
    if stay.goal is None or not np.allclose(stay.goal[0], b) or reach <= 0:
        return None
    best = None
    for lo, hi in stay.boxes:
        lo_in, hi_in = np.asarray(lo) + inset, np.asarray(hi) - inset
        if np.any(lo_in > hi_in):
            continue
        e = np.clip(b, lo_in, hi_in)
        if np.linalg.norm(e - b) <= reach and (best is None or np.linalg.norm(e - b) < np.linalg.norm(best - b)):
            best = e
    return best


def _corridor_route(a: np.ndarray, b: np.ndarray, stay: StayIn, inset: float,
                    reach: float = 0.0, start_inset: float | None = None) -> tuple[list[np.ndarray], bool]:
    """Points from a to b through the union of boxes, each step inside one box (shrunk by
    ``inset``): the shortest chain of overlapping boxes, through the centres of the overlaps. Where
    ``b`` is an until's goal outside the shrunk boxes, the route runs to :func:`_entry_point` (within
    ``reach`` of ``b``) and then to ``b``: the second value says so. A start nearer a box's side
    than ``inset`` but not than ``start_inset`` first moves straight in to the shrunk box (a move
    inwards keeps each via funnel's box as far from the side as the one before)."""
    boxes = stay.boxes
    start = [i for i, bx in enumerate(boxes) if _point_in_box(a, bx, inset)]
    if not start and start_inset is not None:
        for bx in boxes:
            lo_in, hi_in = np.asarray(bx[0]) + inset, np.asarray(bx[1]) - inset
            if _point_in_box(a, bx, start_inset) and np.all(lo_in <= hi_in):
                points, entered = _corridor_route(np.clip(a, lo_in, hi_in), b, stay, inset, reach)
                return [a, *points], entered
    goal = {i for i, bx in enumerate(boxes) if _point_in_box(b, bx, inset)}
    entry = None if goal else _entry_point(b, stay, inset, reach)
    if entry is not None:
        points, _ = _corridor_route(a, entry, stay, inset)
        return [*points, b], True
    if not start:
        raise NoSoundPlanError(f"compile_plan: the leg starts at {np.round(a, 3).tolist()}, outside the corridor "
                               f"(by the tube's width) of {stay.text}")
    if not goal:
        raise NoSoundPlanError(f"compile_plan: the goal {np.round(b, 3).tolist()} lies outside the corridor "
                               f"(by the tube's width) of {stay.text}")
    # breadth-first over boxes that overlap with room for a tube
    parent = {i: None for i in start}
    frontier = list(start)
    while frontier and not goal.intersection(parent):
        nxt = []
        for i in frontier:
            for j, bx in enumerate(boxes):
                if j in parent:
                    continue
                lo = np.maximum(boxes[i][0], bx[0])
                hi = np.minimum(boxes[i][1], bx[1])
                if np.all(hi - lo > 2 * inset):
                    parent[j] = i
                    nxt.append(j)
        frontier = nxt
    reached = goal.intersection(parent)
    if not reached:
        raise NoSoundPlanError(f"compile_plan: no chain of corridor boxes wide enough for the tube joins "
                               f"{np.round(a, 3).tolist()} to the goal in {stay.text}")
    chain, i = [], min(reached)
    while i is not None:
        chain.append(i)
        i = parent[i]
    chain.reverse()
    points = [a]
    for i, j in zip(chain, chain[1:]):
        lo = np.maximum(boxes[i][0], boxes[j][0])
        hi = np.minimum(boxes[i][1], boxes[j][1])
        mid = points[-1] + 0.5 * (b - points[-1])  # along a free axis: halfway
        bounded = np.isfinite(lo) & np.isfinite(hi)
        mid[bounded] = 0.5 * (lo[bounded] + hi[bounded])
        points.append(np.clip(mid, lo + inset, hi - inset))
    points.append(b)
    return points, False


def _tangent_angles(p: np.ndarray, o: np.ndarray, radius: float) -> tuple[float, float]:
    """Bearings (around o) of the two tangent points from p to the circle (o, radius), xy only."""
    d = p[:2] - o[:2]
    dist = math.hypot(*d)
    base = math.atan2(d[1], d[0])
    half = math.acos(min(radius / dist, 1.0))
    return base + half, base - half


def _detour(a: np.ndarray, b: np.ndarray, o: np.ndarray, radius: float, step: float) -> list[np.ndarray]:
    """a -> b around the circle (o, radius) in the horizontal plane when the straight segment
    cuts it: the tangent from a, the shorter arc, the tangent to b (z interpolated)."""
    ab = b[:2] - a[:2]
    L2 = float(ab @ ab)
    s = 0.0 if L2 == 0 else float(np.clip((o[:2] - a[:2]) @ ab / L2, 0.0, 1.0))
    if math.hypot(*(a[:2] + s * ab - o[:2])) >= radius:
        return [a, b]
    best = None
    for side in (0, 1):
        ta = _tangent_angles(a, o, radius)[side]
        tb = _tangent_angles(b, o, radius)[1 - side]
        # side 0 goes round counter-clockwise (from a's tangent at base + half), side 1 clockwise
        sweep = (tb - ta) % (2 * math.pi) if side == 0 else -((ta - tb) % (2 * math.pi))
        length = abs(sweep) * radius
        if best is None or length < best[0]:
            best = (length, ta, sweep)
    _, ta, sweep = best
    n = max(2, int(math.ceil(abs(sweep) * radius / step)) + 1)
    arc = []
    for k in range(n):
        ang = ta + sweep * k / (n - 1)
        arc.append(np.array([o[0] + radius * math.cos(ang), o[1] + radius * math.sin(ang), 0.0]))
    # heights: along the path's length, from a's to b's
    pts = [a, *arc, b]
    lengths = np.concatenate(([0.0], np.cumsum([np.linalg.norm(q[:2] - p[:2]) for p, q in zip(pts, pts[1:])])))
    total = lengths[-1] if lengths[-1] > 0 else 1.0
    out = []
    for p, s_len in zip(pts, lengths):
        q = p.copy()
        q[2] = a[2] + (b[2] - a[2]) * s_len / total
        out.append(q)
    return out


def _resample(points: list[np.ndarray], spacing: float) -> list[np.ndarray]:
    """Points evenly spread along the polyline's length, at most ``spacing`` apart, ending at its
    end (the start left out). Each lies on the polyline, so inside whatever holds the polyline."""
    pts = np.asarray(points, dtype=float)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cum = np.concatenate(([0.0], np.cumsum(steps)))
    total = float(cum[-1])
    n = max(1, int(math.ceil(total / spacing - 1e-9)))
    out = []
    for k in range(1, n + 1):
        s = total * k / n
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(steps) - 1)
        f = 0.0 if steps[i] == 0 else (s - cum[i]) / steps[i]
        out.append(pts[i] + min(max(f, 0.0), 1.0) * (pts[i + 1] - pts[i]))
    out[-1] = pts[-1].copy()
    return out


# ------------------------------------------------------------------------------ the plan

def _leg_route(a, b, keep_outs, stay, config: PlanConfig, width: float) -> tuple[list[np.ndarray], bool]:
    """The leg's route from a to b (through the stay's boxes, around the keep-outs) and whether it
    ends at an until's entry point before b (:func:`_corridor_route`). ``width``: the funnel's
    half-width at a when the leg starts; a start nearer an obstacle or a region's side than the
    tube needs, but with room for that width and one step's slack, first moves straight away."""
    reach = 0.0 if stay is None or stay.goal is None else (
        stay.goal[1] - config.margin - math.sqrt(3.0) * config.via_bound)
    room = width + config.slack + config.margin  # what the first via funnel's box needs from a side
    points, entered = ([a, b], False) if stay is None else _corridor_route(a, b, stay, config.tube + config.margin,
                                                                           reach, room)
    clear = config.tube * math.sqrt(3.0) + config.margin + 0.01
    for ko in keep_outs:
        o, r = np.asarray(ko.center), ko.radius + clear
        p0 = points[0]
        gap = math.hypot(*(p0[:2] - o[:2]))
        if ko.radius + math.sqrt(3.0) * (width + config.slack) + config.margin <= gap < r:
            away = p0.copy()
            away[:2] = o[:2] + (p0[:2] - o[:2]) * (r + 1e-6) / gap
            points = [p0, away, *points[1:]]
        routed = [points[0]]
        for k, (p, q) in enumerate(zip(points, points[1:])):
            if k == 0 and len(points) > 2 and math.hypot(*(p[:2] - o[:2])) < r <= math.hypot(*(q[:2] - o[:2])) + 1e-9:
                routed.append(q)  # the move straight away from the obstacle, above
                continue
            if math.hypot(*(p[:2] - o[:2])) < r or math.hypot(*(q[:2] - o[:2])) < r:
                raise NoSoundPlanError(
                    f"compile_plan: {np.round(p if math.hypot(*(p[:2] - o[:2])) < r else q, 3).tolist()} "
                    f"lies within {r:.3f} m (radius + tube + margin) of the obstacle of {ko.text}: "
                    "no tube around it clears it"
                )
            routed.extend(_detour(p, q, o, r, config.spacing)[1:])
        points = routed
    return points, entered


def _merged_stay(stays: list[StayIn]) -> StayIn | None:
    """The regions a leg keeps, as one union of boxes: each box of one intersected with each of the
    others' (empty ones dropped). NoSoundPlanError where two untils overlap or nothing is left."""
    if len(stays) <= 1:
        return stays[0] if stays else None
    goals = [s.goal for s in stays if s.goal is not None]
    if len(goals) > 1:
        untils = [s.text for s in stays if s.goal is not None]
        raise NoSoundPlanError(f"compile_plan: two untils overlap in time: {untils[0]} and {untils[1]}")
    merged = []
    for combo in itertools.product(*(s.boxes for s in stays)):
        lo = np.max([np.asarray(bx[0]) for bx in combo], axis=0)
        hi = np.min([np.asarray(bx[1]) for bx in combo], axis=0)
        if np.all(hi > lo):
            merged.append((tuple(lo), tuple(hi)))
    text = " & ".join(s.text for s in stays)
    if not merged:
        raise NoSoundPlanError(f"compile_plan: the regions of {text} do not intersect")
    goal_from = next((s.goal_from for s in stays if s.goal is not None), 0.0)
    return StayIn(min(s.until for s in stays), tuple(merged), text, goals[0] if goals else None,
                  max(s.since for s in stays), goal_from)


def _plan_branch(branch: Formula, start: np.ndarray, config: PlanConfig, index: int,
                 start_time: float = 0.0, history=None) -> Plan:
    goals, keep_outs, stay_ins = branch_constraints(branch)
    if config.ignore_keep_outs:
        keep_outs = []
    if start_time > 0.0:
        goals = _goals_left(branch, goals, start_time, history)
    if not keep_outs and not stay_ins and start_time == 0.0:  # the fragment: compile_funnels' schedule
        return _fragment_plan(branch, goals, start, config, index)
    margin = config.margin
    goals = _clear_goals(goals, keep_outs, config)
    segments: list[FunnelSegment] = []
    t_switch, here = float(start_time), np.asarray(start, dtype=float)
    vias, demand = 0, 0.0
    for need, end, center, radius, texts in group_by_centre(goals):
        text = " & ".join(texts)
        bound = (radius - margin) / math.sqrt(3.0)
        if bound <= 0:
            raise MarginError(f"compile_plan: margin {margin} is not below the radius {radius} of {text}")
        span = need - t_switch
        if span <= 0:
            raise NoSoundPlanError(f"compile_plan: {text} is needed at t={need}, while the previous goal is held "
                                   f"until t={t_switch}")
        active = [k for k in keep_outs if k.b >= t_switch and k.a <= end]
        # an until binds up to its goal (a leg from it on is free of it); a region over its window
        stay = _merged_stay([s for s in stay_ins if s.since <= end and (
            s.until > t_switch if s.goal is not None else s.until >= t_switch)])
        if stay is not None and stay.goal is None:
            # a region: the goal's funnel fits inside it, and so does the next leg's first via funnel
            rooms = [float(np.min(np.minimum(center - np.asarray(lo), np.asarray(hi) - center))) - margin
                     for lo, hi in stay.boxes]
            room = max(rooms) - config.spacing - config.slack
            if 0.01 <= room < bound:
                bound = room
        width = segments[-1].gamma_inf if segments else config.slack
        route, entered = _leg_route(here, center, active, stay, config, width)
        # a plan made mid-episode starts on the move: its first leg does not ramp up from rest
        in_motion = not segments and start_time > 0.0 and config.start_delay <= t_switch
        if not segments and config.start_delay > t_switch:  # nobody pushes before the leader starts: hold
            if need <= config.start_delay:
                raise NoSoundPlanError(f"compile_plan: {text} is needed at t={need}, before the leader starts "
                                       f"(start_delay {config.start_delay} s)")
            segments.append(FunnelSegment(t_switch, tuple(here), config.slack, config.slack, 0.0, settle=1.0))
            t_switch, span = config.start_delay, need - config.start_delay
        demand = max(demand, _leg_demand(route, radius, need, t_switch, config, text))
        vias += _leg_funnels(segments, here, route, need, t_switch, span, bound, in_motion, config, text, entered)
        here, t_switch = np.asarray(center, dtype=float), end
    horizon = max(branch.horizon, segments[-1].t_start)
    sched = FunnelSchedule(tuple(segments), horizon)
    _verify(sched, goals, keep_outs, stay_ins, margin, branch, config.team.control_period)
    return Plan(sched, index, str(branch), tuple(goals), tuple(keep_outs), tuple(stay_ins), vias, demand)


def _clear_goals(goals: list, keep_outs, config: PlanConfig) -> list:
    """Goals whose ball reaches too near an obstacle for a tube to end at its centre, aimed instead
    at a smaller ball inside it, moved straight away from the obstacle (horizontally) until its
    centre clears it by the tube (radius + tube sqrt(3) + margin + 1 cm, as a route point must):
    inside the goal ball, so meeting it meets the goal. Goals at one centre move together; a goal
    too small to move is left as it is (the route then names the obstacle)."""
    if not keep_outs:
        return goals
    clear = config.tube * math.sqrt(3.0) + config.margin + 0.01
    moved: dict[tuple, tuple[np.ndarray, float]] = {}
    for _, _, center, _, _ in goals:
        key = tuple(np.round(center, 9))
        smallest = min(r for _, _, c, r, _ in goals if np.allclose(c, center))
        if key in moved:
            continue
        c = np.asarray(center, dtype=float).copy()
        for ko in keep_outs:
            o = np.asarray(ko.center)
            gap = math.hypot(*(c[:2] - o[:2]))
            need = ko.radius + clear + 1e-3
            if gap < need and gap > 1e-9:
                c[:2] = o[:2] + (c[:2] - o[:2]) * need / gap
        shift = float(np.linalg.norm(c - center))
        moved[key] = (c, shift) if shift > 0 and smallest - shift - config.margin > 0.01 else (
            np.asarray(center, dtype=float), 0.0)
    out = []
    for need, end, center, radius, text in goals:
        c, shift = moved[tuple(np.round(center, 9))]
        out.append((need, end, c, radius - shift, text))
    return out


#: where a branch asks too much of the team with each goal reached at its deadline, it is planned
#: again with every F[a,b] goal reached at a + share (b - a) for each of these shares in turn
RETIME_SHARES = (0.5, 0.0)


def _retimed(branch: Formula, share: float) -> Formula | None:
    """The branch with each ``F[a,b] X`` (X a ball to be in) as ``G[t,t] X``, t = a + share (b - a):
    reaching X at t meets F[a,b] X. None where no such goal has a window to move in."""
    conjuncts = branch.operands if isinstance(branch, And) else (branch,)
    out, moved = [], False
    for c in conjuncts:
        if isinstance(c, Eventually) and _inside_ball(c.operand) and c.b - c.a > 1e-6:
            t = round(c.a + share * (c.b - c.a), 6)
            out.append(Always(t, t, c.operand))
            moved = True
        else:
            out.append(c)
    if not moved:
        return None
    return out[0] if len(out) == 1 else And(*out)


def _plan_retimed(branch: Formula, start: np.ndarray, config: PlanConfig, index: int, start_time: float,
                  history) -> Plan:
    """:func:`_plan_narrowing`, then (a branch planned from the start that asks more than the team
    has, or too little time of a leg) with its F goals reached earlier in their windows
    (:data:`RETIME_SHARES`), giving the next leg their time; the first refusal where none plans.
    A branch that plans with every goal at its deadline is planned so, unchanged."""
    try:
        return _plan_narrowing(branch, start, config, index, start_time, history)
    except NoSoundPlanError as first:
        if first.reason not in ("force", "timing") or start_time > 0.0:
            raise
        for share in RETIME_SHARES:
            retimed = _retimed(branch, share)
            if retimed is None:
                break
            try:
                return _plan_narrowing(retimed, start, config, index, start_time, history)
            except NoSoundPlanError:
                continue
        raise


def _plan_narrowing(branch: Formula, start: np.ndarray, config: PlanConfig, index: int, start_time: float,
                    history) -> Plan:
    """:func:`_plan_branch` at the full tube, then (where a keep-out or region leaves no room) at
    each of ``config.narrower``'s scales; the narrowest's refusal where none fits."""
    for scale in (1.0, *config.narrower):
        narrow = config if scale == 1.0 else replace(
            config, tube=config.tube * scale, via_bound=config.via_bound * scale, slack=config.slack * scale)
        try:
            return _plan_branch(branch, start, narrow, index, start_time, history)
        except NoSoundPlanError as err:
            if err.reason not in ("obstacle", "corridor") or scale == (1.0, *config.narrower)[-1]:
                raise
    raise AssertionError("unreachable")


def _goals_left(branch: Formula, goals: list, start_time: float, history) -> list:
    """The goals a plan made at ``start_time`` still has to meet; NoSoundPlanError when none is left,
    one is being held, or the trajectory so far (``history``; without it, a goal whose window is over)
    leaves the branch's past unknown or broken."""
    over = [g[4] for g in goals if g[1] < start_time]
    goals = [g for g in goals if g[1] >= start_time]  # the others' windows are over: no funnel of theirs
    if not goals:
        raise NoSoundPlanError(f"compile_plan: at t={start_time} every goal's window of {branch} is over")
    held = [g[4] for g in goals if g[0] <= start_time + 1e-9]  # (the clock's rounding: 13.2999... is 13.3)
    if held:
        raise NoSoundPlanError(f"compile_plan: at t={start_time} {held[0]} is being held: a plan starts on the "
                               "way to a goal, not inside its window")
    if history is not None:
        broken = past_violations(branch, history, start_time)
        if broken:
            raise NoSoundPlanError(f"compile_plan: at t={start_time} the trajectory so far has broken {broken[0]}: "
                                   "the branch is violated")
    elif over:
        raise NoSoundPlanError(f"compile_plan: at t={start_time} the window of {over[0]} is over: give the "
                               "trajectory so far (history) to know whether it was met")
    return goals


def _fragment_plan(branch: Formula, goals: list, start, config: PlanConfig, index: int) -> Plan:
    """A branch of the paper's fragment (goals only, planned from the start): compile_funnels' schedule,
    with the same feasibility checks as the via-point path."""
    conjuncts = branch.operands if isinstance(branch, And) else (branch,)
    goals_only = [c for c in conjuncts if isinstance(c, (Eventually, Always)) and _inside_ball(c.operand)]
    fragment = branch if len(goals_only) == len(conjuncts) else (
        goals_only[0] if len(goals_only) == 1 else And(*goals_only))
    demand, here, t_free = 0.0, np.asarray(start, dtype=float), 0.0
    for need, end, center, radius, texts in group_by_centre(goals):
        text = " & ".join(texts)
        t_from = max(t_free, config.start_delay)
        if need <= config.start_delay and t_free == 0.0:
            raise NoSoundPlanError(f"compile_plan: {text} is needed at t={need}, before the leader starts "
                                   f"(start_delay {config.start_delay} s)")
        demand = max(demand, _leg_demand([here, np.asarray(center)], radius, need, t_from, config, text))
        here, t_free = np.asarray(center, dtype=float), end
    sched = compile_funnels(fragment, start, margin=config.margin, settle_fraction=config.settle_fraction)
    _verify(sched, goals, [], [], config.margin, branch, config.team.control_period)
    return Plan(sched, index, str(branch), tuple(goals), demand=demand)


def _leg_funnels(segments: list, here, route, need: float, t_switch: float, span: float, bound: float,
                 in_motion: bool, config: PlanConfig, text: str, entered: bool = False) -> int:
    """Append one leg's funnels (its via-points, then the goal's) to ``segments``; the via-points' count.
    ``entered``: the route's last but one point is an until's entry point, kept as a via-point."""
    points = _resample(route[:-1], config.spacing) + [np.asarray(route[-1], dtype=float)] if entered else (
        _resample(route, config.spacing))
    # time shared out along the route's length; each funnel's gamma_0 is the worst error it can
    # start with (the step from the last target plus the last funnel's width at the switch)
    steps = np.array([np.linalg.norm(q - p) for p, q in zip([here, *points[:-1]], points)])
    # a speed profile that ramps up from rest and down to the goal over ``ramp`` of length
    along = np.cumsum(steps) - 0.5 * steps
    rise = np.full_like(along, np.inf) if in_motion else along
    speed = np.clip(np.minimum(rise, along[-1] + 0.5 * steps[-1] - along) / config.ramp, 0.25, 1.0)
    cost = steps / speed
    durations = span * cost / cost.sum() if cost.sum() > 0 else np.full(len(points), span / len(points))
    if np.any(durations < config.team.control_period - 1e-9):
        raise NoSoundPlanError(f"compile_plan: {span:.3g} s to reach {text} from t={t_switch:.3f} is too short for "
                               f"its {len(points)} via-points: a funnel of {float(durations.min()):.3g} s, shorter "
                               f"than a control period ({config.team.control_period:g} s)")
    previous = here if not segments else np.asarray(segments[-1].target)
    t, vias = t_switch, 0
    for k, (p, tau) in enumerate(zip(points, durations)):
        last = k == len(points) - 1
        g_inf = bound if last else config.via_bound
        width_before = segments[-1].gamma(t) if segments else 0.0
        g0 = max(float(np.max(np.abs(previous - p))) + float(width_before) + config.slack, g_inf)
        settle = config.settle_fraction * (need - t) if last else float(tau)  # closes as the next one opens
        segments.append(FunnelSegment(t, tuple(p), g0, g_inf, 0.0, settle=settle))
        previous = p
        if not last:
            t += float(tau)
            vias += 1
    return vias


def _leg_demand(route, radius: float, need: float, t_from: float, config: PlanConfig, text: str) -> float:
    """What a leg asks of the team (:meth:`TeamLimits.leg_demand`): the route's horizontal length
    and its rise, each less the goal's reach (radius - margin: the object need only enter the ball),
    from rest at ``t_from`` to rest inside the goal by the funnels' settle time, settle_fraction x
    (need - t_from). NoSoundPlanError names the limit a leg asks more than ``usable`` of."""
    pts = np.asarray(route, dtype=float)
    reach = radius - config.margin
    if reach <= 0:
        raise MarginError(f"compile_plan: margin {config.margin} is not below the radius {radius} of {text}")
    length = float(np.sum(np.hypot(*np.diff(pts[:, :2], axis=0).T))) if len(pts) > 1 else 0.0
    rise = float(pts[-1, 2] - pts[0, 2])
    seconds = config.settle_fraction * (need - t_from)
    fraction, what = config.team.leg_demand(max(length - reach, 0.0), math.copysign(max(abs(rise) - reach, 0.0),
                                                                                     rise), seconds)
    if fraction > 1.0:
        raise NoSoundPlanError(
            f"compile_plan: {text} is infeasible for the team: {length:.3g} m (and {rise:+.3g} m up) from "
            f"t={t_from:.3g} to t={need:g} asks at the least {what}, more than the {config.team.usable:.0%} a plan "
            "may use")
    return fraction


def _windows(sched: FunnelSchedule):
    """(segment, start, end) of the time each segment is active."""
    segs = sched.segments
    for i, s in enumerate(segs):
        yield s, s.t_start, segs[i + 1].t_start if i + 1 < len(segs) else sched.horizon


def _goal_reached(sched: FunnelSchedule, stay: StayIn, margin: float) -> float:
    """The first time from the until's a (``goal_from``) the funnels hold the object inside its goal
    ball by ``margin`` (a time in a window whose funnel box then lies in the ball): from then on
    the corridor no longer binds. Infinity for a region without a goal."""
    if stay.goal is None:
        return math.inf
    centre, radius = np.asarray(stay.goal[0]), stay.goal[1]
    for seg, t0, t1 in _windows(sched):
        times = np.linspace(t0, t1, 17)[1:]
        for t_exact in (stay.until, stay.goal_from):  # the deadline (where the goal check holds it) and a
            if t0 < t_exact <= t1:
                times = np.sort(np.append(times, t_exact))
        for t in times[times >= stay.goal_from - 1e-9]:
            if np.linalg.norm(np.asarray(seg.target) - centre) + math.sqrt(3.0) * float(seg.gamma(t)) <= (
                    radius - margin + 1e-9):
                return float(t)
    return math.inf


def _verify(sched, goals, keep_outs, stay_ins, margin, branch, control_period: float) -> None:
    """Every check of the module's soundness argument; NoSoundPlanError at the first that fails."""
    reached = {st.text: _goal_reached(sched, st, margin) for st in stay_ins}
    for st in stay_ins:
        if st.goal is not None and reached[st.text] > st.until + 1e-9:
            raise NoSoundPlanError(f"compile_plan: the funnels do not reach the goal of {st.text} by t={st.until}")
    for seg, t0, t1 in _windows(sched):
        if t1 - t0 < control_period - 1e-9:
            raise NoSoundPlanError(f"compile_plan: the funnel from t={t0:.3g} lasts {t1 - t0:.3g} s, shorter than a "
                                   f"control period ({control_period:g} s)")
        c = np.asarray(seg.target)
        lo, hi = c - seg.gamma_0, c + seg.gamma_0
        for ko in keep_outs:
            if ko.b >= t0 and ko.a <= t1 and box_distance(ko.center, lo, hi) < ko.radius + margin - 1e-9:
                raise NoSoundPlanError(f"compile_plan: the funnel from t={t0:.2f} at {np.round(c, 3).tolist()} "
                                       f"comes within the margin of the obstacle of {ko.text}")
        for st in stay_ins:
            if t0 <= st.until and t1 >= st.since and t0 < reached[st.text] and not any(
                    _box_inside(lo, hi, bx, margin) for bx in st.boxes):
                raise NoSoundPlanError(f"compile_plan: the funnel from t={t0:.2f} at {np.round(c, 3).tolist()} "
                                       f"leaves the corridor of {st.text}")
    for need, end, center, radius, text in goals:
        for t in (need, end):
            seg = sched.segment(t)
            if not (np.allclose(seg.target, center) and math.sqrt(3.0) * seg.gamma(t) <= radius - margin + 1e-9):
                raise NoSoundPlanError(f"compile_plan: the funnels do not hold {text} at t={t}")
        for seg, t0, t1 in _windows(sched):
            if t0 < end and t1 > need and not np.allclose(seg.target, center):
                raise NoSoundPlanError(f"compile_plan: another funnel is active while {text} must hold")


def compile_plan(formula: Formula, start_position, config: PlanConfig | None = None,
                 start_time: float = 0.0, history=None, branch: int | None = None) -> Plan:
    """Funnels that imply ``formula`` with robustness >= ``config.margin`` (see the module).

    A top-level disjunction commits to the branch with the least :attr:`Plan.demand` (the most
    margin against the team's limits, ``config.team``) among those that compile; NoSoundPlanError
    (a FragmentError) when none does, with each branch's reason (an infeasible one's included).
    A formula of the paper's fragment gets :func:`compile_funnels`' schedule unchanged.

    ``start_time`` > 0 plans again from ``start_position`` at that time (the object's position
    mid-episode; say, to label a learner's states with the expert's action from where the learner
    is, not from where the first plan went): the schedule starts then, goals whose windows are
    over are left out, and the soundness checks are those of a plan from that state. Every branch
    is then planned as via-point funnels (compile_funnels' schedule starts at t = 0), a branch of
    the fragment too, and only on the way to a goal: NoSoundPlanError inside a goal's window, or
    when the position is too near an obstacle.

    A plan made again keeps the formula's past. ``history`` = (times, positions), the trajectory
    so far sampled from t = 0: a branch it has already broken (:func:`past_violations`: a goal
    whose window is over unmet, a keep-out or corridor left) is not a candidate, so a disjunction
    never moves to a branch whose earlier goals were never visited. Without a history, a branch with
    a goal whose window is over is refused (nothing is dropped unseen), and the past of a keep-out
    or corridor in force is taken as kept. ``branch`` (an index into the top-level disjunction, the
    one an earlier plan committed to) plans that branch alone. NoSoundPlanError when no candidate
    has a sound plan left; :class:`MarginError` (a ValueError, not a refusal) when no branch has a
    goal wider than ``config.margin``."""
    config = config if config is not None else PlanConfig()
    p0 = np.asarray(start_position, dtype=float)
    if p0.shape != (3,) or not np.all(np.isfinite(p0)):
        raise ValueError(f"start_position must be 3 finite numbers, got {start_position!r}")
    check_number("start_time", start_time, low=0.0)
    try:
        branches = plan_branches(formula, p0)
    except TooManyBranches as err:
        raise NoSoundPlanError(f"compile_plan: {err}") from None
    candidates = list(enumerate(branches))
    if branch is not None:
        if isinstance(branch, bool) or not isinstance(branch, int) or not 0 <= branch < len(branches):
            raise ValueError(f"branch must be an index below {len(branches)}, got {branch!r}")
        candidates = [candidates[branch]]
    plans, reasons, margin_errors = [], [], []
    for i, b in candidates:
        try:
            plans.append(_plan_retimed(b, p0, config, i, float(start_time), history))
        except MarginError as err:  # this branch's goals are smaller than the margin
            margin_errors.append(err)
            reasons.append(f"branch {i} ({b}): {err}")
        except FragmentError as err:
            if len(candidates) == 1:
                raise NoSoundPlanError(str(err)) from None
            reasons.append(f"branch {i} ({b}): {err}")
    if not plans and margin_errors:
        raise margin_errors[0]
    if not plans:
        raise NoSoundPlanError(
            "compile_plan: no branch of the disjunction has a sound plan:\n  " + "\n  ".join(reasons))
    best = min(plans, key=lambda p: p.demand)
    others = tuple(reasons) + tuple(f"branch {p.branch}: demand {p.demand:.3g} m/s^2" for p in plans if p is not best)
    return Plan(best.schedule, best.branch, best.branch_text, best.goals, best.keep_outs, best.stay_ins,
                best.via_points, best.demand, others)


def constraint_margins(formula: Formula, times, p) -> dict[str, float]:
    """For each keep-out and corridor of the formula (any branch): the least margin the
    trajectory ``p`` (T, 3) at ``times`` kept while the constraint applied, in m (negative: it
    entered the obstacle, or left the corridor before the goal). Keys are the conjuncts' text."""
    times, p = np.asarray(times, dtype=float), np.asarray(p, dtype=float)
    out: dict[str, float] = {}
    try:
        branches = plan_branches(formula, p[0])
    except TooManyBranches:
        branches = list(formula.operands) if isinstance(formula, Or) else [formula]
    for branch in branches:
        try:
            _, keep_outs, stay_ins = branch_constraints(branch)
        except NoSoundPlanError:
            continue
        for ko in keep_outs:
            on = (times >= ko.a) & (times <= ko.b)
            if on.any():
                d = np.linalg.norm(p[on] - np.asarray(ko.center), axis=1) - ko.radius
                out[ko.text] = float(d.min())
        for st in stay_ins:
            on = times <= st.until
            if on.any():
                inside = np.full(int(on.sum()), -np.inf)
                for lo, hi in st.boxes:
                    m = np.minimum(np.asarray(p[on]) - np.asarray(lo), np.asarray(hi) - np.asarray(p[on])).min(axis=1)
                    inside = np.maximum(inside, m)
                out[st.text] = float(inside.min())
    return out

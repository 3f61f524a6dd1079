"""Random formulas over the families' grammar, each with a witness: a trajectory that satisfies it.

The planner's coverage (:mod:`coopenv.lab.coverage`) is the fraction of these formulas that
:func:`coopenv.stl.planning.compile_plan` accepts, and of those the fraction PPC then satisfies on
the closed loop. A formula refused although it has a witness is a gap in the compiler, not in the
task; the witness proves the task can be done by the team, because it is built with the team's
limits in mind:

* the witness is the object's position sampled every ``dt``: at rest at the start until the
  leader's ``start_delay`` (and a little more), then legs from rest to rest along straight lines
  or quadratic Bezier curves (around an obstacle), each timed with a cosine profile so that its
  peak acceleration times the team's mass, plus the followers' damping at its peak speed, is at
  most ``usable`` of the leader's force (:class:`~coopenv.stl.planning.TeamLimits`), and its peak
  speed at most ``usable`` of the bases'; between legs it dwells at a waypoint;
* the formula is read off the witness: every predicate it holds, it holds with ``margin`` at least
  (a ball's radius is the witness's distance plus the margin, an obstacle's the witness's
  clearance less the margin, a half-space's threshold beyond the witness's extreme by the margin
  and more), and every window is chosen inside the times the witness meets it, so the witness's
  robustness is at least ``margin`` less the rounding of the text (checked; RuntimeError where not).

The grammar (the families' atoms and operators): balls to be in, obstacle balls to stay out of,
half-spaces and boxes (``p[i] <= c`` conjunctions); F, G, U, ``&`` and ``|``; nesting to depth 2
(``F[a,b] G[0,h]`` a dwell, ``G[a,b] (F[0,tau] A & F[0,tau] B)`` a patrol, ``F (A | B)``, a region
``U`` a goal); up to three goals whose windows may overlap, up to three obstacles, a region the
whole trajectory keeps, a decoy branch of a disjunction. The height stays the start's (the
families' own), so the vertical limits are not exercised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..validation import check_int, check_number, check_positive
from .formula import And, Component, F, Formula, G, NormBall, Or, Until, norm_ball
from .parser import parse
from .planning import TeamLimits

__all__ = ["GeneratorConfig", "WitnessedFormula", "witnessed_formula", "INGREDIENTS"]

#: what a generated formula can contain (the labels of :attr:`WitnessedFormula.ingredients`)
INGREDIENTS = ("reach", "hold", "sequence", "dwell", "box_goal", "either_goal", "obstacle", "until_halfspace",
               "until_box", "region", "decoy_branch", "patrol")


@dataclass(frozen=True)
class GeneratorConfig:
    """How :func:`witnessed_formula` draws.

    Attributes:
        team: the team the witness is built for (default :class:`TeamLimits`: the families' 16 N
            leader and the default team's mass).
        usable: the fraction of the leader's force (and of the bases' speed) the witness asks at its
            peak (default 0.3: below the 0.5 a plan may ask, so a plan has room to correct).
        margin: the robustness the witness keeps (m, default 0.05).
        start: the object's start (default the families' (0, 0, 0.4)).
        start_delay: the leader's start delay (s, default 0.6): the witness rests until then.
        dt: the witness's sample period (s, default 0.05, the envs' control period).
        max_horizon: formulas longer than this are drawn again with fewer goals (s, default 60).
    """

    team: TeamLimits = field(default_factory=TeamLimits)
    usable: float = 0.3
    margin: float = 0.05
    start: tuple[float, float, float] = (0.0, 0.0, 0.4)
    start_delay: float = 0.6
    dt: float = 0.05
    max_horizon: float = 60.0

    def __post_init__(self) -> None:
        if not isinstance(self.team, TeamLimits):
            raise TypeError(f"team must be a TeamLimits, got {type(self.team).__name__}")
        check_number("usable", self.usable, low=0.0, high=1.0, low_open=True)
        for name in ("margin", "dt", "max_horizon"):
            check_positive(name, getattr(self, name))
        check_number("start_delay", self.start_delay, low=0.0)
        if len(self.start) != 3 or not all(math.isfinite(float(v)) for v in self.start):
            raise ValueError(f"start must be 3 finite numbers, got {self.start!r}")


@dataclass(frozen=True)
class WitnessedFormula:
    """A generated formula and the trajectory that satisfies it.

    Attributes:
        seed: the draw's seed.
        text: the formula's text (what a user would type; ``formula`` is its parse).
        formula: the formula.
        start: the object's start position.
        times, positions: the witness (T,) and (T, 3), from t = 0 past the formula's horizon.
        robustness: the witness's robustness (>= the config's margin less the text's rounding).
        ingredients: which of :data:`INGREDIENTS` it holds.
    """

    seed: int
    text: str
    formula: Formula
    start: tuple[float, float, float]
    times: np.ndarray
    positions: np.ndarray
    robustness: float
    ingredients: tuple[str, ...]


# ------------------------------------------------------------------------------ the witness

@dataclass
class _Leg:
    t0: float
    seconds: float
    p0: np.ndarray
    control: np.ndarray
    p1: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        s = 0.5 * (1.0 - np.cos(np.pi * np.clip((t - self.t0) / self.seconds, 0.0, 1.0)))[:, None]
        return (1 - s) ** 2 * self.p0 + 2 * s * (1 - s) * self.control + s**2 * self.p1


def _leg_seconds(p0, control, p1, config: GeneratorConfig) -> float:
    """The shortest duration of the Bezier leg at which its peak demand is ``usable`` of the team's
    force and speed limits (the cosine profile; acceleration scales as 1/S^2, speed as 1/S)."""
    s = np.linspace(0.0, 1.0, 201)
    tau = s  # at S = 1: time fraction
    sig = 0.5 * (1.0 - np.cos(np.pi * tau))
    ds = 0.5 * np.pi * np.sin(np.pi * tau)
    dds = 0.5 * np.pi**2 * np.cos(np.pi * tau)
    d1 = 2 * (1 - sig)[:, None] * (control - p0) + 2 * sig[:, None] * (p1 - control)
    d2 = 2 * (p1 - 2 * control + p0)
    acc = np.linalg.norm((d2[None, :] * ds[:, None] ** 2 + d1 * dds[:, None])[:, :2], axis=1).max()
    vel = np.linalg.norm((d1 * ds[:, None])[:, :2], axis=1).max()
    team = config.team
    force = config.usable * team.force
    # m A x^2 + d V x = force, x = 1 / S
    a, b = team.mass * acc, team.damping * vel
    x = force / b if a == 0 else (-b + math.sqrt(b * b + 4 * a * force)) / (2 * a)
    return max(1.0 / x if x > 0 else 0.0, vel / (config.usable * team.max_speed))


class _Witness:
    """A trajectory being built: rests and legs, evaluated on a grid at the end."""

    def __init__(self, start, t_rest: float, config: GeneratorConfig):
        self.config = config
        self.here = np.asarray(start, dtype=float)
        self.t = t_rest
        self.legs: list[_Leg] = []
        self.start = self.here.copy()

    def move(self, target, rng, control=None) -> tuple[float, float]:
        """A leg to ``target`` (through the Bezier ``control`` if given): (start, arrival) times."""
        target = np.asarray(target, dtype=float)
        control = 0.5 * (self.here + target) if control is None else np.asarray(control, dtype=float)
        seconds = math.ceil(10 * _leg_seconds(self.here, control, target, self.config) * rng.uniform(1.0, 1.5)) / 10
        leg = _Leg(self.t, seconds, self.here, control, target)
        self.legs.append(leg)
        t0, self.t, self.here = self.t, self.t + seconds, target
        return t0, self.t

    def dwell(self, seconds: float) -> None:
        self.t += seconds

    def sample(self, horizon: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        n = int(math.ceil(horizon / dt)) + 2
        times = np.arange(n) * dt
        p = np.tile(self.start, (n, 1))
        for leg in self.legs:
            on = times >= leg.t0
            p[on] = leg.at(times[on])
        return times, p


def _round_down(t: float) -> float:
    return math.floor(t * 10 + 1e-9) / 10


def _round_up(t: float) -> float:
    return math.ceil(t * 10 - 1e-9) / 10


def _inside_times(times, p, center, radius) -> np.ndarray:
    return times[np.linalg.norm(p - center, axis=1) <= radius]


def _box(lo, hi) -> Formula:
    parts = []
    for i in range(3):
        if math.isfinite(lo[i]):
            parts.append(Component("p", i, round(float(lo[i]), 3), upper=False))
        if math.isfinite(hi[i]):
            parts.append(Component("p", i, round(float(hi[i]), 3), upper=True))
    return parts[0] if len(parts) == 1 else And(*parts)


def _planar(rng, here, low: float, high: float, avoid=(), keep: float = 0.35) -> np.ndarray:
    for _ in range(100):
        d, bearing = rng.uniform(low, high), rng.uniform(-math.pi, math.pi)
        q = np.round(here + [d * math.cos(bearing), d * math.sin(bearing), 0.0], 3)
        if all(np.linalg.norm(q - a) >= keep for a in avoid):
            return q
    return q


def witnessed_formula(seed: int, config: GeneratorConfig | None = None) -> WitnessedFormula:
    """The formula of ``seed`` and its witness (module docstring)."""
    check_int("seed", seed, low=0)
    config = config if config is not None else GeneratorConfig()
    rng = np.random.default_rng([seed, 0x51])
    if rng.uniform() < 0.15:
        return _patrol(seed, rng, config)
    for goals in range(int(rng.choice((1, 2, 3), p=(0.4, 0.35, 0.25))), 0, -1):
        drawn = _chain(seed, np.random.default_rng([seed, 0x51, goals]), goals, config)
        if drawn is not None:
            return drawn
    raise RuntimeError(f"witnessed_formula: seed {seed} drew no formula within max_horizon {config.max_horizon}")


def _finish(seed, clauses: list[Formula], witness: _Witness, config: GeneratorConfig, ingredients: set,
            decoy: Formula | None = None) -> WitnessedFormula | None:
    formula: Formula = clauses[0] if len(clauses) == 1 else And(*clauses)
    if decoy is not None:
        formula = Or(formula, decoy)
    text = formula.to_text()
    formula = parse(text)
    if formula.horizon > config.max_horizon:
        return None
    times, positions = witness.sample(formula.horizon, config.dt)
    rho = formula.robustness(times, {"p": positions})
    if not rho >= config.margin - 0.005:  # the text rounds centres and thresholds to 1 mm
        raise RuntimeError(f"witnessed_formula: seed {seed}'s witness has robustness {rho:.4f} < margin "
                           f"{config.margin}: {text}")
    order = tuple(i for i in INGREDIENTS if i in ingredients)
    start = (float(config.start[0]), float(config.start[1]), float(config.start[2]))
    return WitnessedFormula(seed, text, formula, start, times, positions, float(rho), order)


def _chain_route(rng, n_goals: int, config: GeneratorConfig):
    """The witness of a chain: goals 0.4-1.0 m apart visited in turn, a leg in three around an
    obstacle's place (a Bezier curve), a dwell at each. (witness, waypoints, detours, dwells, legs)."""
    start = np.asarray(config.start, dtype=float)
    witness = _Witness(start, config.start_delay + rng.uniform(0.0, 1.0), config)
    waypoints: list[np.ndarray] = []
    detours: list[tuple[np.ndarray, float, float]] = []
    dwells: list[tuple[float, float]] = []
    legs: list[tuple[float, float]] = []
    for k in range(n_goals):
        here = witness.here
        q = _planar(rng, here, 0.4, 1.0, avoid=[start, *waypoints])
        control = None
        if rng.uniform() < 0.35:  # around an obstacle in the way
            chord = q - here
            normal = np.array([-chord[1], chord[0], 0.0]) / max(np.linalg.norm(chord[:2]), 1e-9)
            lateral = float(rng.uniform(0.6, 1.0)) * float(rng.choice((-1.0, 1.0)))
            control = 0.5 * (here + q) + lateral * normal
        t_leave, t_arrive = witness.move(q, rng, control)
        legs.append((t_leave, t_arrive))
        if control is not None:
            detours.append((np.round(0.5 * (here + q), 3), t_leave, t_arrive))
        dwell = float(rng.uniform(3.0, 6.0) if k == n_goals - 1 else rng.uniform(0.5, 4.0))
        witness.dwell(dwell)
        waypoints.append(q)
        dwells.append((t_arrive, t_arrive + dwell))
    return witness, waypoints, detours, dwells, legs


def _until_left(rng, before: np.ndarray, margin: float, ingredients: set) -> Formula:
    """A half-space or a box that holds the witness's samples ``before`` with the margin and more."""
    if rng.uniform() < 0.5:
        axis = int(rng.integers(0, 2))
        upper = bool(rng.uniform() < 0.5)
        extreme = before[:, axis].max() if upper else before[:, axis].min()
        extra = margin + 0.005 + rng.uniform(0.0, 0.3)
        ingredients.add("until_halfspace")
        return Component("p", axis, round(float(extreme + (extra if upper else -extra)), 3), upper=upper)
    pad = margin + 0.005 + rng.uniform(0.05, 0.4, size=(2, 3))
    pad[:, 2] = 0.1
    ingredients.add("until_box")
    return _box(before.min(axis=0) - pad[0], before.max(axis=0) + pad[1])


def _goal_clause(rng, q, radius: float, window: tuple[float, float, float, float], form: str, times, p,
                 waypoints, config: GeneratorConfig, ingredients: set) -> Formula:
    """Goal ``q``'s clause in the drawn ``form``; ``window`` = (a, b, t_in, t_out): the F window
    drawn and the times the witness is inside the ball by the margin."""
    a, b, t_in, t_out = window
    ball = norm_ball(q, radius)
    if form == "dwell" and t_out - _round_up(t_in) > 0.8:
        start_hold = _round_up(t_in)
        h = _round_down(rng.uniform(0.5, t_out - start_hold - 0.1))
        b_fg = start_hold + _round_down(rng.uniform(0.0, min(2.0, t_out - start_hold - h)))
        ingredients.add("dwell")
        return F(max(0.0, _round_down(start_hold - rng.uniform(1.0, 6.0))), b_fg, G(0.0, h, ball))
    if form == "box":
        # the box around the ball: the witness's distance along an axis is at most its distance
        ingredients.add("box_goal")
        return F(a, b, _box(q - [radius, radius, 0.1], q + [radius, radius, 0.1]))
    if form == "either":
        other = _planar(rng, np.asarray(config.start, dtype=float), 0.5, 2.5, avoid=waypoints, keep=0.5)
        ingredients.add("either_goal")
        return F(a, b, Or(ball, norm_ball(other, radius)))
    if form == "until":
        return Until(a, b, _until_left(rng, p[times <= b + 1e-9], config.margin, ingredients), ball)
    return F(a, b, ball)


def _constraint_clauses(rng, detours, times, p, witness: _Witness, config: GeneratorConfig, ingredients: set):
    """Obstacles where the witness went round (and one off its path), a region it keeps, a decoy
    branch: (clauses, decoy or None)."""
    margin, clauses = config.margin, []
    for center, t_leave, t_arrive in detours:
        on = (times >= t_leave) & (times <= t_arrive)
        clearance = float(np.linalg.norm(p[on] - center, axis=1).min())
        r_obs = round(clearance - margin - 0.005 - rng.uniform(0.0, 0.04), 3)
        if r_obs >= 0.08:
            g0, g1 = (0.0, _round_down(witness.t)) if rng.uniform() < 0.5 else (_round_down(t_leave),
                                                                                   _round_up(t_arrive))
            on = (times >= g0 - 1e-9) & (times <= g1 + 1e-9)
            if float(np.linalg.norm(p[on] - center, axis=1).min()) - r_obs >= margin + 0.004:
                clauses.append(G(g0, g1, NormBall("p", tuple(center), r_obs, inside=False)))
                ingredients.add("obstacle")
    start = np.asarray(config.start, dtype=float)
    if rng.uniform() < 0.3:  # an obstacle off the path
        center = _planar(rng, start, 0.3, 1.5)
        clearance = float(np.linalg.norm(p - center, axis=1).min())
        r_obs = round(min(clearance - margin - 0.005 - rng.uniform(0.0, 0.1), 0.3), 3)
        if r_obs >= 0.08:
            clauses.append(G(0.0, _round_down(witness.t), NormBall("p", tuple(center), r_obs, inside=False)))
            ingredients.add("obstacle")
    if rng.uniform() < 0.2:  # a region the whole trajectory keeps
        pad = margin + 0.005 + rng.uniform(0.05, 0.5, size=(2, 3))
        pad[:, 2] = 0.1
        clauses.append(G(0.0, _round_down(witness.t), _box(p.min(axis=0) - pad[0], p.max(axis=0) + pad[1])))
        ingredients.add("region")
    return clauses


def _decoy(rng, waypoints, config: GeneratorConfig, ingredients: set) -> Formula | None:
    """A branch the witness does not take (perhaps infeasible), one draw in five."""
    if rng.uniform() >= 0.2:
        return None
    other = _planar(rng, np.asarray(config.start, dtype=float), 0.5, 4.0, avoid=waypoints, keep=0.5)
    deadline = _round_down(rng.uniform(3.0, 20.0))
    ingredients.add("decoy_branch")
    return And(F(0.0, deadline, norm_ball(other, 0.1)), G(deadline, deadline + 3.0, norm_ball(other, 0.1)))


def _chain(seed: int, rng, n_goals: int, config: GeneratorConfig) -> WitnessedFormula | None:
    """Goals visited in turn, some around an obstacle, with the clauses read off the witness."""
    witness, waypoints, detours, dwells, legs = _chain_route(rng, n_goals, config)
    times, p = witness.sample(witness.t + 1.0, config.dt)
    clauses: list[Formula] = []
    ingredients = {"reach"} | ({"sequence"} if n_goals > 1 else set())
    until_used = False
    for k, (q, (_, t_dwell_end)) in enumerate(zip(waypoints, dwells)):
        radius = round(float(rng.uniform(0.1, 0.2)), 2)
        inside = _inside_times(times, p, q, radius - config.margin)
        inside = inside[(inside >= legs[k][0]) & (inside <= t_dwell_end + 1e-9)]
        t_in, t_out = float(inside[0]), float(inside[-1])
        form = str(rng.choice(("F", "dwell", "box", "either", "until"), p=(0.45, 0.15, 0.12, 0.1, 0.18)))
        if form == "until" and until_used:
            form = "F"
        b = _round_down(rng.uniform(t_in, t_out))
        b = max(b, _round_up(t_in)) if _round_up(t_in) <= t_out else t_in
        a = max(0.0, _round_down(b - rng.uniform(2.0, 15.0)))
        clauses.append(_goal_clause(rng, q, radius, (a, b, t_in, t_out), form, times, p, waypoints, config,
                                    ingredients))
        until_used = until_used or form == "until"
        if k == n_goals - 1 and rng.uniform() < 0.75:  # hold the last goal
            g0 = _round_up(max(t_in, b if form == "F" else t_in))
            g1 = _round_down(t_out)
            if g1 - g0 >= 0.5:
                clauses.append(G(g0, _round_down(rng.uniform(g0 + 0.5, g1)), norm_ball(q, radius)))
                ingredients.add("hold")
    clauses += _constraint_clauses(rng, detours, times, p, witness, config, ingredients)
    return _finish(seed, clauses, witness, config, ingredients, _decoy(rng, waypoints, config, ingredients))


def _patrol(seed: int, rng, config: GeneratorConfig) -> WitnessedFormula:
    """``G[a,b](F[0,tau] A & F[0,tau] B)``: the witness goes back and forth between A and B."""
    start = np.asarray(config.start, dtype=float)
    witness = _Witness(start, config.start_delay + rng.uniform(0.0, 0.5), config)
    a_point = _planar(rng, start, 0.3, 0.7)
    b_point = _planar(rng, a_point, 0.4, 0.7, avoid=[start], keep=0.3)
    radius = round(float(rng.uniform(0.12, 0.2)), 2)
    dwell = float(rng.uniform(0.5, 1.5))
    witness.move(a_point, rng)
    points = (a_point, b_point)
    witness.dwell(dwell)
    which = 1
    while witness.t < 45.0:
        witness.move(points[which], rng)
        witness.dwell(dwell)
        which = 1 - which
    times, p = witness.sample(witness.t, config.dt)
    # the longest time the witness spends away from either ball (shrunk by the margin)
    gaps = []
    for point in points:
        inside = np.linalg.norm(p - point, axis=1) <= radius - config.margin
        t_in = times[inside]
        gaps.append(float(np.diff(t_in).max()))
    t_first = max(float(times[np.linalg.norm(p - q, axis=1) <= radius - config.margin][0]) for q in points)
    tau = _round_up(max(max(gaps), 0.0) + rng.uniform(0.3, 2.0))
    a = max(0.0, _round_up(t_first - tau + 0.2))
    b = _round_down(rng.uniform(a + tau, max(a + tau, witness.t - tau - 0.5)))
    body = And(F(0.0, tau, norm_ball(a_point, radius)), F(0.0, tau, norm_ball(b_point, radius)))
    drawn = _finish(seed, [G(a, b, body)], witness, config, {"patrol"})
    if drawn is None:
        raise RuntimeError(f"witnessed_formula: seed {seed}'s patrol is longer than max_horizon {config.max_horizon}")
    return drawn

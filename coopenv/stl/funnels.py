"""Funnel schedules for the leader's prescribed performance control, and the STL compiler.

A :class:`FunnelSchedule` is a sequence of segments; segment i is active on (t*_i, t*_{i+1}] (the
first also at t*_0) and drives the object's position towards its ``target`` with the per-axis
performance function gamma(t) = (gamma_0 - gamma_inf) exp(-l (t - t*_i)) + gamma_inf (the paper's
Section V.D; Section VI uses gamma_0 = 15, gamma_inf = 3, l = 0.3).

:func:`compile_funnels` builds one from a formula of the paper's fragment (eq. (9)): a conjunction
of F[a,b] and G[a,b] over ``norm(p - c) <= r``, after Lindemann and Dimarogonas' construction. The
per-axis bound |e_i| < gamma gives ||e|| < sqrt(3) gamma, so a task of radius r is met with
robustness at least ``margin`` once gamma <= (r - margin) / sqrt(3): for F[a,b] the funnel reaches
that bound by the deadline b, for G[a,b] by a, and it only decreases after. Tasks with the same
centre merge into one segment; segments switch at the previous task's end.

Where this differs from the paper's hand-made funnels: gamma_inf there is 3 for radius 3, which
only gives ||e|| < 3 sqrt(3) and so does not imply the formula; gamma_0 = 15 is far above the
initial error. The compiled schedule starts each funnel just above the worst error possible at its
switch (the previous funnel around the previous target) and sizes gamma_inf and l so the bound
holds at each deadline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_non_negative, check_positive
from .formula import Always, And, Eventually, Formula, NormBall

__all__ = [
    "FragmentError",
    "FunnelSegment",
    "FunnelSchedule",
    "compile_funnels",
    "fragment_tasks",
    "group_by_centre",
    "paper_funnel_schedule",
]


@dataclass(frozen=True)
class FunnelSegment:
    """One funnel: from ``t_start``, per-axis |p - target| < gamma(t).

    Two shapes, both smooth, positive and decreasing from gamma_0 to gamma_inf (what PPC needs):

    * exponential (``settle`` None, the paper's): gamma = (gamma_0 - gamma_inf) exp(-decay (t - t*))
      + gamma_inf;
    * planned (``settle`` = T > 0): gamma = gamma_inf + (gamma_0 - gamma_inf) (1 + cos(pi s)) / 2 with
      s = min((t - t*) / T, 1): it starts flat (an object at rest can follow it), shrinks fastest at
      T / 2 (by (gamma_0 - gamma_inf) pi / (2 T) per second, asking at most (gamma_0 - gamma_inf)
      pi^2 / (2 T^2) of acceleration) and is exactly gamma_inf from T on. ``decay`` is unused.
    """

    t_start: float
    target: tuple[float, float, float]
    gamma_0: float
    gamma_inf: float
    decay: float
    settle: float | None = None

    def __post_init__(self):
        tgt = tuple(float(v) for v in self.target)
        if len(tgt) != 3 or not all(math.isfinite(v) for v in tgt):
            raise ValueError(f"target must be 3 finite numbers, got {self.target!r}")
        object.__setattr__(self, "target", tgt)
        if not (self.gamma_0 > 0 and self.gamma_inf > 0 and self.gamma_0 >= self.gamma_inf):
            raise ValueError(
                f"funnel needs gamma_0 >= gamma_inf > 0, got gamma_0={self.gamma_0!r}, gamma_inf={self.gamma_inf!r}"
            )
        check_non_negative("decay", self.decay)
        check_positive("settle", self.settle, allow_none=True)

    def _profile(self, t):
        """(shape value in [0, 1], its time derivative) at t."""
        tau = np.asarray(t, dtype=float) - self.t_start
        if self.settle is None:
            e = np.exp(-self.decay * tau)
            return e, -self.decay * e
        s = np.clip(tau / self.settle, 0.0, 1.0)
        inside = (tau > 0) & (tau < self.settle)
        return 0.5 * (1.0 + np.cos(np.pi * s)), np.where(inside, -0.5 * np.pi / self.settle * np.sin(np.pi * s), 0.0)

    def gamma(self, t):
        return (self.gamma_0 - self.gamma_inf) * self._profile(t)[0] + self.gamma_inf

    def gamma_dot(self, t):
        return (self.gamma_0 - self.gamma_inf) * self._profile(t)[1]


@dataclass(frozen=True)
class FunnelSchedule:
    """Segments in time order and the time up to which the last one holds."""

    segments: tuple[FunnelSegment, ...]
    horizon: float

    def __post_init__(self):
        segs = tuple(self.segments)
        if not segs:
            raise ValueError("a funnel schedule needs at least one segment")
        starts = [s.t_start for s in segs]
        if any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValueError(f"segment start times must increase, got {starts}")
        if self.horizon < starts[-1]:
            raise ValueError(f"horizon {self.horizon} is before the last segment starts ({starts[-1]})")
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "_starts", np.array(starts))

    def index(self, t: float) -> int:
        """The active segment at time t (segments hold on (t*_i, t*_{i+1}])."""
        return max(int(np.searchsorted(self._starts, t, side="left")) - 1, 0)

    def segment(self, t: float) -> FunnelSegment:
        return self.segments[self.index(t)]

    def target(self, t: float) -> np.ndarray:
        return np.array(self.segment(t).target)

    def gamma(self, t: float) -> float:
        return float(self.segment(t).gamma(t))

    def gamma_dot(self, t: float) -> float:
        return float(self.segment(t).gamma_dot(t))

    def deadline(self, t: float) -> float:
        """When the active segment ends (the next switch, or the horizon)."""
        i = self.index(t)
        return float(self._starts[i + 1]) if i + 1 < len(self.segments) else float(self.horizon)

    def sample(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Targets (T, 3) and gammas (T,) at the given times."""
        times = np.asarray(times, dtype=float)
        idx = np.maximum(np.searchsorted(self._starts, times, side="left") - 1, 0)
        targets = np.array([s.target for s in self.segments])[idx]
        gammas = np.empty(times.shape)
        for i, seg in enumerate(self.segments):
            mask = idx == i
            gammas[mask] = seg.gamma(times[mask])
        return targets, gammas


#: The paper's Section VI schedule: its five targets, switch times and funnel.
PAPER_TARGETS = ((1.0, 1.0, 0.4), (0.0, 1.414, 0.4), (-1.0, 1.0, 0.4), (-1.414, 0.0, 0.4), (0.0, 0.0, 0.4))
PAPER_SWITCH_TIMES = (0.0, 55.0, 105.0, 155.0, 205.0)


def paper_funnel_schedule(gamma_0: float = 15.0, gamma_inf: float = 3.0, decay: float = 0.3, horizon: float = 350.0):
    """Section VI: gamma(t) = (15 - 3) exp(-0.3 (t - t*)) + 3 for each of the five targets."""
    return FunnelSchedule(
        tuple(FunnelSegment(t, c, gamma_0, gamma_inf, decay) for t, c in zip(PAPER_SWITCH_TIMES, PAPER_TARGETS)),
        horizon,
    )


class FragmentError(ValueError):
    """The formula is outside the paper's fragment (a conjunction of F[a,b] / G[a,b] over
    ``norm(p - c) <= r``), so no funnels can be compiled from it."""


def fragment_tasks(formula: Formula) -> list[tuple[float, float, np.ndarray, float, str]]:
    """The conjuncts of a formula of the paper's fragment as (need, end, centre, radius, text),
    sorted by the time each is needed (F[a,b]: b; G[a,b]: a). FragmentError outside the fragment."""
    conj = formula.operands if isinstance(formula, And) else (formula,)
    tasks = []
    for c in conj:
        ok = isinstance(c, (Eventually, Always)) and isinstance(c.operand, NormBall)
        if ok:
            ball = c.operand
            ok = ball.inside and ball.signal == "p"
        if not ok:
            raise FragmentError(
                "compile_funnels: the formula must be a conjunction of F[a,b] / G[a,b] over "
                f"norm(p - c) <= r; this conjunct is not: {c}"
            )
        need = c.b if isinstance(c, Eventually) else c.a
        tasks.append((need, c.b, np.array(ball.center), ball.radius, str(c)))
    return sorted(tasks, key=lambda t: (t[0], t[1]))


def group_by_centre(tasks) -> list[list]:
    """Consecutive tasks (need, end, centre, radius, text), sorted as :func:`fragment_tasks` gives
    them, at the same centre merged into one [need, end, centre, radius, texts]: the earliest need,
    the latest end, the smallest radius."""
    groups: list[list] = []
    for need, end, center, radius, text in tasks:
        if groups and np.allclose(groups[-1][2], center):
            g = groups[-1]
            g[0], g[1], g[3] = min(g[0], need), max(g[1], end), min(g[3], radius)
            g[4].append(text)
        else:
            groups.append([need, end, center, radius, [text]])
    return groups


def compile_funnels(
    formula: Formula,
    start_position,
    margin: float = 0.02,
    gamma_inf_fraction: float = 0.5,
    settle_fraction: float = 0.8,
    gamma_0: float | None = None,
    shape: str = "planned",
) -> FunnelSchedule:
    """A funnel schedule whose funnels, if respected, satisfy ``formula`` with robustness >= margin.

    Args:
        formula: a conjunction of F[a,b] / G[a,b] over norm(p - c) <= r (the paper's fragment).
        start_position: p_o(0), to size the first funnel.
        margin: the robustness guaranteed (m, > 0).
        gamma_inf_fraction: for ``shape="exponential"``, gamma_inf as a fraction of the bound
            (r - margin)/sqrt(3) (in (0, 1)); the exponential only reaches gamma_inf asymptotically,
            so it keeps shrinking below the bound the task needs.
        settle_fraction: the funnel reaches the bound after this fraction of the time to the
            deadline (in (0, 1]), leaving the rest as slack.
        gamma_0: a fixed initial funnel width instead of the automatic one (must exceed the
            worst initial error of every segment).
        shape: ``"planned"`` (default): the cosine profile of :class:`FunnelSegment`, from gamma_0
            at rest to exactly the bound at the settle time and no tighter after, so that a
            force-limited leader can follow it from rest; ``"exponential"``: the paper's family.
    """
    if shape not in ("planned", "exponential"):
        raise ValueError(f"shape must be 'planned' or 'exponential', got {shape!r}")
    check_positive("margin", margin)
    if not 0 < gamma_inf_fraction < 1:
        raise ValueError(f"gamma_inf_fraction must be in (0, 1), got {gamma_inf_fraction!r}")
    if not 0 < settle_fraction <= 1:
        raise ValueError(f"settle_fraction must be in (0, 1], got {settle_fraction!r}")
    p0 = np.asarray(start_position, dtype=float)
    if p0.shape != (3,) or not np.all(np.isfinite(p0)):
        raise ValueError(f"start_position must be 3 finite numbers, got {start_position!r}")

    groups = group_by_centre(fragment_tasks(formula))
    segments = []
    t_switch, prev = 0.0, None
    for need, end, center, radius, texts in groups:
        if need < t_switch or (prev is not None and need <= t_switch):
            raise ValueError(
                f"compile_funnels: {' & '.join(texts)} is needed at t={need} while the previous target is "
                f"held until t={t_switch}; tasks at different places must not overlap in time"
            )
        bound = (radius - margin) / math.sqrt(3.0)
        if bound <= 0:
            raise ValueError(f"compile_funnels: margin {margin} is not below the radius {radius} of {texts[0]}")
        if prev is None:
            worst = float(np.max(np.abs(p0 - center)))
        else:
            worst = float(np.max(np.abs(np.asarray(prev.target) - center))) + float(prev.gamma(t_switch))
        g_inf = gamma_inf_fraction * bound if shape == "exponential" else bound
        if gamma_0 is not None:
            if gamma_0 <= worst:
                raise ValueError(
                    f"compile_funnels: gamma_0={gamma_0} does not exceed the initial error bound {worst:.4g}"
                )
            g0 = float(gamma_0)
        else:
            g0 = max(1.25 * worst + 0.05, bound)
        span = need - t_switch
        if g0 > bound and span <= 0:
            raise ValueError(
                f"compile_funnels: {texts[0]} must hold at t={need} but the object may be {worst:.3g} m "
                "(per axis) away then"
            )
        if shape == "planned":
            settle = settle_fraction * span if g0 > bound else 1.0
            seg = FunnelSegment(t_switch, tuple(center), g0, g_inf, 0.0, settle=settle)
        else:
            if g0 > bound:
                decay = math.log((g0 - g_inf) / (bound - g_inf)) / (settle_fraction * span)
            else:
                decay = 1.0 / max(span, 1.0)
            seg = FunnelSegment(t_switch, tuple(center), g0, g_inf, decay)
        segments.append(seg)
        prev, t_switch = seg, end
    return FunnelSchedule(tuple(segments), max(formula.horizon, segments[-1].t_start))

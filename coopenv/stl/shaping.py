"""Potential-based shaping: toward the active target of a funnel schedule, or by each conjunct's
robustness for any formula.

With psi(t, p) = -w |p - target(t)| (target(t): the schedule's active segment, so psi is a
function of the state: time and position), a step from s to s' gets the extra reward
``F = gamma psi(s') - psi(s)``; the step that ends the episode (a failure, or the formula's
horizon, after which the robustness cannot change) takes psi(s') = 0.

Why the optimal policy is kept (Ng, Harada and Russell, 1999): along any trajectory from s_0 the
sum of gamma^k F_k telescopes to -psi(s_0) + gamma^T psi(s_T), and psi(s_T) = 0 at the episode's
end. Every policy's return from s_0 moves by the same -psi(s_0), so their order is that of the
unshaped reward. Two readings of "the return":

* gamma = 1 (``potential_discount=1``): the undiscounted return, which for the ``dense`` and
  ``windowed`` rewards is the formula's final robustness (less its start value). The shaping keeps
  that objective's maximiser exactly (a learner's discount is then its own approximation of it).
* gamma = the learner's discount: the discounted return the learner maximises. The term then also
  pays (1 - gamma) w d per step for being at distance d, which a learner whose discount horizon is
  short against the time the object needs to move reads as a reason to stay away.

:class:`ConjunctPotential` needs no schedule, so it serves formulas beyond the fragment: psi_k =
w sum_j Phi_k^j over the formula's top-level conjuncts, Phi_k^j the conjunct's held robustness
after sample k (:class:`~coopenv.stl.monitor.OnlineMonitor`'s ``hold``, a function of the trace
so far). What it changes is *when* a conjunct's loss is felt. The robustness is a min: ``dense``
pays nothing for entering an obstacle while the unreached target is the binding conjunct, and the
penalty comes only as a cap on the reward earned near the target, seconds later. The shaping
reports every conjunct's change at the step that caused it, and a G conjunct's held value keeps
its worst sample, so an obstacle entered stays a loss.

Unlike :class:`TargetPotential` it keeps psi at the episode's end (no refund of -psi at the last
step). A refund is what makes the telescoping exact, but the env ends an episode at the formula's
horizon as a *truncation*, and a learner that bootstraps gamma V(s_T) there learns V(s_T) from
V(s_{T-1}), which holds the refund: a large one, for ending far from every target, is then paid
twice, and a learner was seen to exploit it (0 % satisfied on ``avoid``). Without the refund the
shaped return is the robustness (``dense``) plus gamma_psi^T psi(s_T) - psi_0: with
``potential_discount=1`` a bonus of w sum_j rho_j on the final robustness of each conjunct, so the
return is rho + w sum_j rho_j - psi_0. psi_0 does not depend on the policy; the bonus ranks traces
by every conjunct's margin, not by the least only, so it is a change of objective (a softened
min), in the direction of satisfying each conjunct by more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_positive
from .formula import And, Formula
from .funnels import FunnelSchedule
from .monitor import OnlineMonitor

__all__ = ["TargetPotential", "ConjunctPotential", "top_level_conjuncts"]


class _Potential:
    """gamma psi(s') - psi(s), psi = 0 at the episode's end; subclasses give psi."""

    def _check(self) -> None:
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"potential_discount must be in (0, 1], got {self.gamma!r}")
        self._last = math.nan

    def _shaped(self, nxt: float, episode_over: bool) -> float:
        nxt = 0.0 if episode_over else nxt
        r = self.gamma * nxt - self._last
        self._last = nxt
        return r


@dataclass
class TargetPotential(_Potential):
    """gamma psi(s') - psi(s) along an episode, psi = -weight |p - target(t)| (see the module)."""

    schedule: FunnelSchedule
    weight: float
    gamma: float

    def __post_init__(self):
        check_positive("target_potential", self.weight)
        self._check()

    def potential(self, t: float, p) -> float:
        return -self.weight * float(np.linalg.norm(np.asarray(p, dtype=float) - self.schedule.target(t)))

    def reset(self, t: float, p) -> None:
        self._last = self.potential(t, p)

    def step(self, t: float, p, episode_over: bool = False) -> float:
        """F for the step that arrived at (t, p); ``episode_over`` marks the episode's last step."""
        return self._shaped(0.0 if episode_over else self.potential(t, p), episode_over)


def top_level_conjuncts(formula: Formula) -> tuple[Formula, ...]:
    """The operands of a top-level ``&`` (flattened by the parser), else the formula alone."""
    return tuple(formula.operands) if isinstance(formula, And) else (formula,)


@dataclass
class ConjunctPotential(_Potential):
    """gamma psi' - psi, psi = weight sum_j clip(Phi^j) over the top-level conjuncts, psi kept at
    the episode's end (see the module). ``clip`` bounds each held robustness (a margin on a
    predicate without an upper bound, a half-space, could otherwise dominate the sum). Fed the
    env's samples, as the reward's monitor is."""

    formula: Formula
    dt: float
    weight: float
    gamma: float
    clip: float

    def __post_init__(self):
        check_positive("conjunct_potential", self.weight)
        check_positive("conjunct_potential clip", self.clip)
        self._check()
        self.conjuncts = top_level_conjuncts(self.formula)
        self._monitors: list[OnlineMonitor] = []

    def _potential(self) -> float:
        c = self.clip
        return self.weight * sum(min(max(m.hold, -c), c) for m in self._monitors)

    def reset(self, sample) -> None:
        """Start an episode with its first sample (the reward's first sample too)."""
        self._monitors = [OnlineMonitor(f, self.dt) for f in self.conjuncts]
        for m in self._monitors:
            m.update(sample)
        self._last = self._potential()

    def step(self, sample, episode_over: bool = False) -> float:
        """F for the step that arrived at ``sample`` (``episode_over`` changes nothing: psi is kept
        at the end, see the module)."""
        for m in self._monitors:
            m.update(sample)
        return self._shaped(self._potential(), False)

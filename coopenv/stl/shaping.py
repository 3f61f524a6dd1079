"""Potential-based shaping toward the active target of a funnel schedule.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_positive
from .funnels import FunnelSchedule

__all__ = ["TargetPotential"]


@dataclass
class TargetPotential:
    """gamma psi(s') - psi(s) along an episode, psi = -weight |p - target(t)| (see the module)."""

    schedule: FunnelSchedule
    weight: float
    gamma: float

    def __post_init__(self):
        check_positive("target_potential", self.weight)
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"potential_discount must be in (0, 1], got {self.gamma!r}")
        self._last = math.nan

    def potential(self, t: float, p) -> float:
        return -self.weight * float(np.linalg.norm(np.asarray(p, dtype=float) - self.schedule.target(t)))

    def reset(self, t: float, p) -> None:
        self._last = self.potential(t, p)

    def step(self, t: float, p, episode_over: bool = False) -> float:
        """F for the step that arrived at (t, p); ``episode_over`` marks the episode's last step."""
        nxt = 0.0 if episode_over else self.potential(t, p)
        r = self.gamma * nxt - self._last
        self._last = nxt
        return r

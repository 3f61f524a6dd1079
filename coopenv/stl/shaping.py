"""Potential-based shaping toward the active target of a funnel schedule.

With psi(t, p) = -w |p - target(t)| (target(t): the schedule's active segment, so psi is a
function of the state: time and position), a step from s to s' gets the extra reward
``F = gamma psi(s') - psi(s)``; a step that ends the episode by a failure takes psi(s') = 0.

Why the optimal policy is kept (Ng, Harada and Russell, 1999): along any trajectory from s_0 the
discounted sum of F telescopes to -psi(s_0) + gamma^T psi(s_T), and the second term is zero at a
terminal state and, at a truncation, carried by the bootstrapped value of s_T. Every policy's
discounted return from s_0 moves by the same -psi(s_0), so their order is that of the unshaped
reward. This needs the learner's own discount gamma. With gamma < 1 the term also pays
(1 - gamma) w d per step for being at distance d; a learner whose discount horizon is short
against the time the object needs to move sees that as a reason to stay away, so the shaping
wants a discount near 1 (the training config's 0.999: a 50 s horizon at 20 Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .funnels import FunnelSchedule

__all__ = ["TargetPotential"]


@dataclass
class TargetPotential:
    """gamma psi(s') - psi(s) along an episode, psi = -weight |p - target(t)| (see the module)."""

    schedule: FunnelSchedule
    weight: float
    gamma: float

    def __post_init__(self):
        if not (math.isfinite(self.weight) and self.weight > 0):
            raise ValueError(f"target_potential must be a positive number, got {self.weight!r}")
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"potential_discount must be in (0, 1], got {self.gamma!r}")
        self._last = math.nan

    def potential(self, t: float, p) -> float:
        return -self.weight * float(np.linalg.norm(np.asarray(p, dtype=float) - self.schedule.target(t)))

    def reset(self, t: float, p) -> None:
        self._last = self.potential(t, p)

    def step(self, t: float, p, failed: bool = False) -> float:
        nxt = 0.0 if failed else self.potential(t, p)
        r = self.gamma * nxt - self._last
        self._last = nxt
        return r

"""The per-step cost of a task's hard constraints, Safety-Gymnasium's convention beside the reward.

A task's robustness scores its goals and its constraints together; constrained RL (PPO-Lagrangian,
CPO) wants the constraints apart, as a cost paid at every step they are broken. The hard
constraints of a formula are the conjuncts :func:`coopenv.stl.planning.hard_constraint` reads, in
any branch of a top-level disjunction:

* a keep-out ball ``G[a,b](norm(p - c) >= r)``: broken at a sample with t in [a, b] and
  norm(p - c) < r (the object's centre inside the obstacle);
* an until's corridor, the left side of ``(box | box ...) U[a,b] (norm(p - c) <= r)``: broken at a
  sample with t <= b, the goal ball not yet reached at any earlier sample (or this one), and p in
  none of the boxes;
* a region ``G[a,b](box | box ...)``: broken at a sample with t in [a, b] and p in none of the boxes.

:class:`ConstraintCost` checks them one sample at a time: the cost of a step is the number of
constraints broken at its sample (0 for a task with none: ``reach``, ``sequence``, ``lift``,
``either``, the paper's). The environments add 1 on the step a grasp tears
(:class:`coopenv.envs.Episode`).
"""

from __future__ import annotations

import numpy as np

from .formula import And, Formula, Or
from .planning import KeepOut, NoSoundPlanError, StayIn, hard_constraint

__all__ = ["ConstraintCost", "hard_constraints"]


def hard_constraints(formula: Formula) -> tuple[list[KeepOut], list[StayIn]]:
    """The keep-outs and corridors of ``formula``'s conjuncts, in any branch of a top-level
    disjunction (an until whose left side is no union of boxes states no corridor here)."""
    keep_outs: list[KeepOut] = []
    stay_ins: list[StayIn] = []
    for branch in formula.operands if isinstance(formula, Or) else (formula,):
        for c in branch.operands if isinstance(branch, And) else (branch,):
            try:
                constraint = hard_constraint(c)
            except NoSoundPlanError:  # a corridor of another shape
                continue
            if isinstance(constraint, KeepOut):
                keep_outs.append(constraint)
            elif isinstance(constraint, StayIn):
                stay_ins.append(constraint)
    return keep_outs, stay_ins


class ConstraintCost:
    """The cost of each sample of an episode (module docstring): :meth:`reset` at the start, then
    :meth:`step` with every sample in time order."""

    def __init__(self, formula: Formula):
        keep_outs, stay_ins = hard_constraints(formula)
        self.keep_outs = tuple(keep_outs)
        self.stay_ins = tuple(stay_ins)
        self._centres = np.array([k.center for k in keep_outs], dtype=float).reshape(-1, 3)
        self._radii = np.array([k.radius for k in keep_outs], dtype=float)
        self._windows = np.array([(k.a, k.b) for k in keep_outs], dtype=float).reshape(-1, 2)
        self._reached = [False] * len(stay_ins)

    @property
    def constraints(self) -> int:
        """How many hard constraints the formula states."""
        return len(self.keep_outs) + len(self.stay_ins)

    def reset(self) -> None:
        self._reached = [False] * len(self.stay_ins)

    def violated(self, t: float, p) -> list[str]:
        """The text of each constraint the sample (t, p) breaks; the corridors' goals reached so far
        are remembered (call once per sample, in time order)."""
        p = np.asarray(p, dtype=float)
        broken: list[str] = []
        if self.keep_outs:
            on = (self._windows[:, 0] <= t + 1e-9) & (t <= self._windows[:, 1] + 1e-9)
            inside = np.linalg.norm(self._centres - p, axis=1) < self._radii
            broken += [k.text for k, hit in zip(self.keep_outs, on & inside) if hit]
        for j, corridor in enumerate(self.stay_ins):
            if self._reached[j] or t > corridor.until + 1e-9 or t < corridor.since - 1e-9:
                continue
            if corridor.goal is not None:
                centre, radius = corridor.goal
                if np.linalg.norm(p - np.asarray(centre)) <= radius:
                    self._reached[j] = True
                    continue
            if not any(np.all(p >= np.asarray(lo)) and np.all(p <= np.asarray(hi)) for lo, hi in corridor.boxes):
                broken.append(corridor.text)
        return broken

    def step(self, t: float, p) -> float:
        """The cost of the sample (t, p): the number of constraints it breaks."""
        return float(len(self.violated(t, p)))

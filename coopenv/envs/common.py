"""Action handling and baseline policies shared by the environments."""

from __future__ import annotations

import numpy as np

from ..control import (
    AdaptiveStiffnessFollower,
    FollowerConfig,
    LeaderConfig,
    PrescribedPerformanceLeader,
    default_leader_config,
)
from ..control.observation import LEADER_LAYOUT

__all__ = ["action_to_wrench", "BaselineAgent"]


def action_to_wrench(action, limits: np.ndarray, agent: str, size: int = 6) -> np.ndarray:
    """A normalised action in [-1, 1]^size (6: a wrench; 3: a force alone) times ``limits``:
    out-of-range values are clipped to the space (documented behaviour); a wrong shape or a
    NaN/inf raises ValueError naming the agent."""
    a = np.asarray(action, dtype=float)
    if a.shape != (size,):
        raise ValueError(f"action for {agent!r} must have shape ({size},), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"action for {agent!r} holds NaN or inf: {a}")
    return np.clip(a, -1.0, 1.0) * limits


class BaselineAgent:
    """A wrench policy seen as an environment agent: normalised actions out (wrench / limits).
    ``obs_size``: the policy reads the observation's first entries only (a PPC leader its
    LEADER_LAYOUT, not the predicate block after it). ``force_only``: the action is the force
    part alone (3 entries), for an agent whose action is a force (``leader_action="force"``)."""

    def __init__(self, policy, limits: np.ndarray, obs_size: int | None = None, force_only: bool = False):
        self.policy = policy
        self.limits = np.asarray(limits, dtype=float)
        self.obs_size = obs_size
        self.force_only = force_only

    def reset(self) -> None:
        self.policy.reset()

    def act(self, obs) -> np.ndarray:
        if self.obs_size is not None:
            obs = np.asarray(obs)[: self.obs_size]
        action = self.policy.act(obs) / self.limits
        return action[:3] if self.force_only else action

    __call__ = act


def make_follower(config: FollowerConfig | None = None) -> AdaptiveStiffnessFollower:
    return AdaptiveStiffnessFollower(config or FollowerConfig())


def make_leader(
    schedule, config: LeaderConfig | None = None, paper_funnels: bool = False, limits=None, tracking: bool = False,
    why: str | None = None,
) -> PrescribedPerformanceLeader:
    """The PPC leader for an episode's funnels; ``limits`` (the env's leader limits, 6 values) and
    ``tracking`` (the funnels are a plan's via-points) shape its default gains (see
    :func:`coopenv.control.default_leader_config`). Without funnels, ValueError saying ``why`` (the
    episode's ``schedule_error``: the planner's refusal) or, without one, that the task is outside
    the compiler's reach."""
    if schedule is None:
        raise ValueError(f"no PPC baseline: {why}" if why else (
            "the PPC baseline needs funnels, and this task is outside the paper's fragment "
            "(a conjunction of F/G over norm(p - c) <= r)"))
    if config is None:
        force, moment = (None, None) if limits is None else (float(limits[0]), float(limits[3]))
        config = default_leader_config(paper_funnels, force, moment, tracking)
    return PrescribedPerformanceLeader(schedule, config, layout=LEADER_LAYOUT)

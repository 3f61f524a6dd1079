"""Policies: the paper's follower and leader controllers. Pure numpy: observation in, wrench out."""

from .follower import AdaptiveStiffnessFollower, FollowerConfig
from .leader import (
    COMPILED_FUNNEL_LEADER,
    LeaderConfig,
    PrescribedPerformanceLeader,
    default_leader_config,
    performance_transform,
)
from .observation import FOLLOWER_LAYOUT, LEADER_LAYOUT, ObservationLayout

__all__ = [
    "AdaptiveStiffnessFollower",
    "FollowerConfig",
    "LeaderConfig",
    "COMPILED_FUNNEL_LEADER",
    "PrescribedPerformanceLeader",
    "performance_transform",
    "default_leader_config",
    "FOLLOWER_LAYOUT",
    "LEADER_LAYOUT",
    "ObservationLayout",
]

"""Gymnasium registrations (made on ``import coopenv``)."""

from __future__ import annotations

import gymnasium

ENTRY_POINT = "coopenv.envs.leader_env:CoopManipEnv"

#: id -> default keyword arguments
#: Short tasks need less force than the paper's 3 m funnels: 16 N / 2 N m keeps random exploration
#: from tearing the grasps (and is still a power of two).
_SHORT = {"leader_force_limit": 16.0, "leader_moment_limit": 2.0}
VARIANTS = {
    "CoopManip-v0": {},  # the paper's task, dense reward, 20 Hz
    "CoopManipReach-v0": {"task": "reach", **_SHORT},  # a random reach-and-hold, ~20 s episodes
    "CoopManipSequence-v0": {"task": "sequence", **_SHORT},  # three waypoints with deadlines
    "CoopManipReachSparse-v0": {"task": "reach", "reward_mode": "sparse", **_SHORT},
}


def register_envs() -> None:
    for env_id, kwargs in VARIANTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs), disable_env_checker=False)

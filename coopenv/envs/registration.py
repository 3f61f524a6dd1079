"""Gymnasium registrations (made on ``import coopenv``)."""

from __future__ import annotations

import gymnasium

ENTRY_POINT = "coopenv.envs.leader_env:CoopManipEnv"

#: id -> default keyword arguments
VARIANTS = {
    "CoopManip-v0": {},  # the paper's task, dense reward, 20 Hz
    "CoopManipReach-v0": {"task": "reach"},  # a random reach-and-hold, ~20 s episodes
    "CoopManipSequence-v0": {"task": "sequence"},  # three waypoints with deadlines
    "CoopManipReachSparse-v0": {"task": "reach", "reward_mode": "sparse"},
}


def register_envs() -> None:
    for env_id, kwargs in VARIANTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs), disable_env_checker=False)

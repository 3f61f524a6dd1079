"""The flat observation every agent receives, shared by the environments and the policies.

Each agent observes what a real robot could measure: the time, the object's pose and twist, its
own end-effector pose and twist, and its constant grasp offset (in the object frame). Leaders also
get task features. The layout is fixed so a learned policy and a baseline read the same vector.

All vectors are in the world frame unless named otherwise; angles are roll-pitch-yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "check_agent_observation",
    "ObservationLayout",
    "AGENT_FIELDS",
    "TASK_FIELDS",
    "FOLLOWER_LAYOUT",
    "LEADER_LAYOUT",
]

#: (name, size) of every agent's observation.
AGENT_FIELDS = (
    ("t", 1),  # time since the episode began, s
    ("p_o", 3),  # object position
    ("eta_o", 3),  # object roll-pitch-yaw
    ("v_o", 6),  # object twist [pdot, omega]
    ("ee_pos", 3),  # own end-effector position
    ("ee_eta", 3),  # own end-effector roll-pitch-yaw
    ("ee_twist", 6),  # own end-effector twist
    ("grasp_offset", 3),  # p_i/o: grasp point relative to the object's centre, object frame
)
#: Task features appended for leaders.
TASK_FIELDS = (
    ("target", 3),  # the active funnel target
    ("time_to_deadline", 1),  # s until the active segment ends
    ("gamma", 1),  # the active position funnel half-width gamma(t)
    ("robustness_interval", 2),  # online monitor [lower, upper], clipped to +-ROBUSTNESS_CLIP
    ("robustness_hold", 1),  # online monitor's held-completion robustness, clipped likewise
)
ROBUSTNESS_CLIP = 10.0


@dataclass(frozen=True)
class ObservationLayout:
    """Named slices of a flat observation vector."""

    fields: tuple[tuple[str, int], ...]

    def __post_init__(self):
        slices, start = {}, 0
        for name, size in self.fields:
            slices[name] = slice(start, start + size)
            start += size
        object.__setattr__(self, "_slices", slices)
        object.__setattr__(self, "size", start)

    def slice(self, name: str) -> slice:
        return self._slices[name]

    def get(self, obs: np.ndarray, name: str) -> np.ndarray:
        return obs[self._slices[name]]

    def pack(self, out: np.ndarray | None = None, **values) -> np.ndarray:
        """Fill a vector from named values (every field must be given)."""
        missing = [n for n, _ in self.fields if n not in values]
        if missing:
            raise ValueError(f"observation fields missing: {missing}")
        obs = np.empty(self.size) if out is None else out
        for name, _ in self.fields:
            obs[self._slices[name]] = values[name]
        return obs

    def check(self, obs, who: str = "policy") -> np.ndarray:
        """obs as a float64 array, after checking its shape and that it is finite (ValueError)."""
        arr = np.asarray(obs, dtype=float)
        if arr.shape != (self.size,):
            raise ValueError(f"{who}: observation must have shape ({self.size},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{who}: observation holds NaN or inf")
        return arr


FOLLOWER_LAYOUT = ObservationLayout(AGENT_FIELDS)
LEADER_LAYOUT = ObservationLayout(AGENT_FIELDS + TASK_FIELDS)


def check_agent_observation(obs, who: str, layout: ObservationLayout | None) -> np.ndarray:
    """``layout.check(obs)``; with ``layout=None`` a FOLLOWER_LAYOUT or a LEADER_LAYOUT observation
    (told apart by their length) is accepted: the baselines read only the agent fields both share."""
    if layout is not None:
        return layout.check(obs, who)
    arr = np.asarray(obs, dtype=float)
    size = LEADER_LAYOUT.size if arr.shape == (LEADER_LAYOUT.size,) else FOLLOWER_LAYOUT.size
    if arr.shape != (size,):
        raise ValueError(
            f"{who}: observation must have shape ({FOLLOWER_LAYOUT.size},) (FOLLOWER_LAYOUT) or "
            f"({LEADER_LAYOUT.size},) (LEADER_LAYOUT), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{who}: observation holds NaN or inf")
    return arr

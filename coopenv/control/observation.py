"""The flat observation every agent receives, shared by the environments and the policies.

Each agent observes what a real robot could measure: the time, the object's pose and twist, its
own end-effector pose and twist, and its constant grasp offset (in the object frame). Leaders also
get task features. The layout is fixed so a learned policy and a baseline read the same vector.

All vectors are in the world frame unless named otherwise; angles are roll-pitch-yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "FIELD_BOUNDS",
    "ANGLE_FIELDS",
    "check_agent_observation",
    "ObservationLayout",
    "AGENT_FIELDS",
    "TASK_FIELDS",
    "FOLLOWER_LAYOUT",
    "LEADER_LAYOUT",
    "FIELD_MEANINGS",
    "observation_table",
]

#: (name, size) of every agent's observation.
AGENT_FIELDS = (
    ("t", 1),
    ("p_o", 3),
    ("eta_o", 3),
    ("v_o", 6),
    ("ee_pos", 3),
    ("ee_eta", 3),
    ("ee_twist", 6),
    ("grasp_offset", 3),
)
#: Task features appended for leaders.
TASK_FIELDS = (
    ("target", 3),
    ("time_to_deadline", 1),
    ("gamma", 1),
    ("robustness_interval", 2),
    ("robustness_hold", 1),
)
#: What each field means (world frame, SI units); the environments' observation tables are built
#: from this and the layouts (:func:`observation_table`).
FIELD_MEANINGS = {
    "t": "time since the episode began (s)",
    "p_o": "object position",
    "eta_o": "object roll, pitch, yaw",
    "v_o": "object twist [pdot, omega]",
    "ee_pos": "own end-effector position",
    "ee_eta": "own end-effector roll, pitch, yaw",
    "ee_twist": "own end-effector twist",
    "grasp_offset": "own grasp point relative to the object's centre (object frame)",
    "target": "leaders only: the active funnel target",
    "time_to_deadline": "leaders only: s until the active segment ends",
    "gamma": "leaders only: the active funnel's half-width (0 without funnels)",
    "robustness_interval": "leaders only: the online monitor's [lower, upper], clipped to +-10",
    "robustness_hold": "leaders only: robustness if the last sample were held, clipped",
}
ROBUSTNESS_CLIP = 10.0
_RPY_LOW, _RPY_HIGH = (-math.pi, -0.5 * math.pi, -math.pi), (math.pi, 0.5 * math.pi, math.pi)
#: (low, high) of each field whose quantity has a bound; every other field is unbounded: positions
#: and twists are physical quantities the model does not bound (an episode ends on a failure, not
#: at a limit), the grasp offset depends on the object and the team, a target on the formula.
#: Angles are roll-pitch-yaw as the kernel reads them (pitch in [-pi/2, pi/2]); under measurement
#: noise on angles (``perturbation.obs_noise_angle``) they are unbounded too (Gaussian noise).
FIELD_BOUNDS: dict[str, tuple] = {
    "t": (0.0, math.inf),
    "eta_o": (_RPY_LOW, _RPY_HIGH),
    "ee_eta": (_RPY_LOW, _RPY_HIGH),
    "time_to_deadline": (0.0, math.inf),
    "gamma": (0.0, math.inf),
    "robustness_interval": (-ROBUSTNESS_CLIP, ROBUSTNESS_CLIP),
    "robustness_hold": (-ROBUSTNESS_CLIP, ROBUSTNESS_CLIP),
}
#: The fields that are measured angles (their bounds hold only without angle noise).
ANGLE_FIELDS = ("eta_o", "ee_eta")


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

    def bounds(self, noisy_angles: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the layout's vector from :data:`FIELD_BOUNDS` (infinite elsewhere);
        ``noisy_angles``: the measured angles carry Gaussian noise, so they are unbounded."""
        low, high = np.full(self.size, -math.inf), np.full(self.size, math.inf)
        for name, (lo, hi) in FIELD_BOUNDS.items():
            if name in self._slices and not (noisy_angles and name in ANGLE_FIELDS):
                low[self._slices[name]], high[self._slices[name]] = lo, hi
        return low, high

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


def observation_table(indent: str = "    ") -> str:
    """The Markdown table of :data:`LEADER_LAYOUT` (its first rows are :data:`FOLLOWER_LAYOUT`):
    index, field, size and meaning of every entry, as the environments' docstrings show it."""
    rows = ["| index | field | size | meaning (world frame, SI units) |", "|---|---|---|---|"]
    start = 0
    for name, size in AGENT_FIELDS + TASK_FIELDS:
        index = f"{start}" if size == 1 else f"{start}-{start + size - 1}"
        rows.append(f"| {index} | ``{name}`` | {size} | {FIELD_MEANINGS[name]} |")
        start += size
    return "\n".join(indent + r for r in rows)

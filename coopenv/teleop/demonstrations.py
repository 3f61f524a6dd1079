"""Demonstrations: (observation, action, reward, done) transitions in CoopManip-v0's own spaces.

A demonstration is one ``.npz`` file (numpy's archive; any behaviour-cloning code can read it):

| array | shape | meaning |
|---|---|---|
| ``observations`` | (T, 36) float64 | the leader's observation (LEADER_LAYOUT) before each action |
| ``actions`` | (T, 6) float64 | the normalised action in [-1, 1] (wrench / the env's leader limits) |
| ``rewards`` | (T,) float64 | the env's reward for the action |
| ``next_observations`` | (T, 36) float64 | the observation after it |
| ``terminations``, ``truncations`` | (T,) bool | the env's flags after it |
| ``env_id``, ``env_kwargs``, ``seed`` | scalars | how to rebuild the episode (JSON for the kwargs) |

:meth:`Demonstration.add_to` fills a Stable-Baselines3 ``ReplayBuffer`` (or anything with its
``add(obs, next_obs, action, reward, done, infos)``); replaying ``actions`` through
``gymnasium.make(env_id, **env_kwargs)`` reset with ``seed`` reproduces the trajectory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Demonstration", "DemonstrationRecorder", "load_demonstration", "INFO_KEYS"]

#: the per-step infos a demonstration keeps (and a Minari dataset of demonstrations holds): the
#: simulated time, the STL robustness so far and whether it is final
INFO_KEYS = ("t", "robustness", "robustness_final")


@dataclass
class Demonstration:
    """One recorded episode (see the module docstring for the fields)."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    terminations: np.ndarray
    truncations: np.ndarray
    env_id: str = "CoopManip-v0"
    env_kwargs: dict = field(default_factory=dict)
    seed: int | None = None
    infos: dict | None = None  # INFO_KEYS -> (T + 1,) arrays, at the reset and after each step

    def __len__(self) -> int:
        return int(self.actions.shape[0])

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(
            path,
            observations=self.observations,
            actions=self.actions,
            rewards=self.rewards,
            next_observations=self.next_observations,
            terminations=self.terminations,
            truncations=self.truncations,
            env_id=np.array(self.env_id),
            env_kwargs=np.array(json.dumps(self.env_kwargs)),
            seed=np.array(-1 if self.seed is None else self.seed),
        )
        return path

    def add_to(self, buffer) -> None:
        """Add every transition to an SB3 ``ReplayBuffer`` (one env)."""
        for k in range(len(self)):
            done = bool(self.terminations[k] or self.truncations[k])
            infos = [{"TimeLimit.truncated": bool(self.truncations[k] and not self.terminations[k])}]
            buffer.add(
                self.observations[k][None], self.next_observations[k][None], self.actions[k][None],
                np.array([self.rewards[k]]), np.array([done]), infos,
            )


def load_demonstration(path: str | Path) -> Demonstration:
    """Read a demonstration written by :meth:`Demonstration.save`."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path: no demonstration at {str(path)!r}")
    with np.load(path, allow_pickle=False) as d:
        missing = [k for k in ("observations", "actions", "rewards", "next_observations", "terminations",
                               "truncations", "env_id", "env_kwargs", "seed") if k not in d]
        if missing:
            raise ValueError(f"{path}: not a demonstration (missing {missing})")
        seed = int(d["seed"])
        return Demonstration(
            d["observations"], d["actions"], d["rewards"], d["next_observations"], d["terminations"],
            d["truncations"], str(d["env_id"]), json.loads(str(d["env_kwargs"])), None if seed < 0 else seed,
        )


class DemonstrationRecorder:
    """Collects transitions while a run goes on; :meth:`demonstration` at any time (what was
    recorded so far is never lost, a crashed run included)."""

    def __init__(self, env_id: str, env_kwargs: dict | None = None, seed: int | None = None,
                 reset_info: dict | None = None):
        self.env_id, self.env_kwargs, self.seed = env_id, dict(env_kwargs or {}), seed
        self._rows: list[tuple] = []
        self._infos = None if reset_info is None else {k: [reset_info[k]] for k in INFO_KEYS}

    def add(self, obs, action, reward, next_obs, terminated, truncated, info: dict | None = None) -> None:
        """One transition; ``info`` (the env's step info) keeps :data:`INFO_KEYS` when the
        recorder was given the reset's."""
        self._rows.append((np.array(obs, dtype=float), np.array(action, dtype=float), float(reward),
                           np.array(next_obs, dtype=float), bool(terminated), bool(truncated)))
        if self._infos is not None:
            if info is None:
                raise ValueError("info: this recorder keeps the step infos (it was given reset_info)")
            for k in INFO_KEYS:
                self._infos[k].append(info[k])

    def __len__(self) -> int:
        return len(self._rows)

    def demonstration(self) -> Demonstration:
        if not self._rows:
            z = np.zeros((0, 0))
            return Demonstration(z, np.zeros((0, 6)), np.zeros(0), z, np.zeros(0, bool), np.zeros(0, bool),
                                 self.env_id, self.env_kwargs, self.seed)
        obs, act, rew, nxt, term, trunc = zip(*self._rows)
        infos = None if self._infos is None else {k: np.array(v) for k, v in self._infos.items()}
        return Demonstration(np.array(obs), np.array(act), np.array(rew), np.array(nxt), np.array(term),
                             np.array(trunc), self.env_id, self.env_kwargs, self.seed, infos)

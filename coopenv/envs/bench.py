"""Environment throughput: CoopManip-v0 and the ParallelEnv at their default control rate
(20 Hz over 240 Hz physics), zero actions, one process."""

from __future__ import annotations

import time

import numpy as np

from .leader_env import CoopManipEnv
from .parallel import CoopManipParallelEnv


def leader_env_steps_per_s(steps: int = 600) -> float:
    env = CoopManipEnv()
    env.reset(seed=0)
    a = np.zeros(6)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


def parallel_env_steps_per_s(steps: int = 600) -> float:
    env = CoopManipParallelEnv()
    env.reset(seed=0)
    actions = {a: np.zeros(6) for a in env.possible_agents}
    t = time.perf_counter()
    for _ in range(steps):
        env.step(actions)
        if not env.agents:
            env.reset()
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


BENCHES = {
    "leader_env_steps_per_s": ("1/s", "CoopManip-v0 env steps/s (20 Hz control, 240 Hz physics, zero actions)", leader_env_steps_per_s),
    "parallel_env_steps_per_s": ("1/s", "ParallelEnv env steps/s (20 Hz control, 240 Hz physics, zero actions)", parallel_env_steps_per_s),
}

"""The speed primitives the training code records beside its runs (the raw physics step, the leader
env's steps per second) and the registry of :mod:`coopenv.bench`, whose figures they are.

Each figure is the best of a few repeats on one core (the minimum is the least disturbed by other
load)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

__all__ = ["BENCHES", "bench", "raw_step_us", "leader_env_steps_per_s"]

#: key -> (unit, description, function, runs by default)
BENCHES: dict[str, tuple[str, str, Callable[[], object], bool]] = {}


def bench(key: str, unit: str, description: str, default: bool = True):
    def register(fn):
        BENCHES[key] = (unit, description, fn, default)
        return fn

    return register


def _hold_scene(config=None):
    """A built scene (``config``, default the paper's) with an Actuator a robot and the wrenches
    that hold it still: each follower lifting its share of the weight."""
    from ..actuation import Actuator
    from ..sim import build_scene

    scene = build_scene(config)
    acts = [Actuator(r) for r in scene.robots]
    nf = scene.config.n_followers
    wrenches = [np.zeros(6) for _ in scene.robots]
    for i in range(nf):
        wrenches[i][2] = scene.payload.mass * scene.world.config.gravity / nf
    return scene, acts, wrenches


def _raw_step_once(scene, acts, wrenches, n: int = 500) -> float:
    """Per-step time of stepSimulation alone, the scene actuated as usual so that it holds still."""
    spent = 0.0
    for _ in range(n):
        scene.update()
        for a, w in zip(acts, wrenches):
            a.apply(w)
        t = time.perf_counter()
        scene.world.step()
        spent += time.perf_counter() - t
    return spent / n * 1e6


@bench("raw_step_us", "us", "one stepSimulation of the default grasped scene (2 followers + 1 leader)")
def raw_step_us() -> float:
    scene, acts, wrenches = _hold_scene()
    try:
        return min(_raw_step_once(scene, acts, wrenches) for _ in range(5))
    finally:
        scene.close()


@bench("leader_env_steps_per_s", "1/s", "CoopManip-v0 env steps/s (20 Hz control, 240 Hz physics, zero actions)")
def leader_env_steps_per_s(steps: int = 600) -> float:
    from ..envs import CoopManipEnv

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


"""Soak benchmark: both environments under random actions with every randomisation on.

    python -m coopenv.soak [--steps 20000] [--seed 0] [--json]

For CoopManip-v0's reach variant (the learned-leader env) and the ParallelEnv (every agent random),
it runs ``--steps`` env steps, resetting whenever an episode ends, and reports the steps run, the
episodes, the terminations by reason, the largest observation magnitude, how many non-finite
values reached an observation or a reward (must be 0) and the process's resident memory growth
(must stay under 50 MB). It exits 1 if either check fails. A benchmark, not a timed test.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter

import numpy as np

from .cli import nonnegative_int, positive_int
from .team.capacity import PAYLOAD_CAPACITY_KG

#: every randomisation the environments have, on: payloads from 0.02 kg up to what the default team
#: (two followers and a leader) holds at rated efforts (:data:`coopenv.team.PAYLOAD_CAPACITY_KG`)
RANDOMIZATION = {"mass_range": (0.02, PAYLOAD_CAPACITY_KG[2]), "position_noise": 0.3, "yaw_noise": 0.5,
                 "grasp_radius_noise": 0.03}
MAX_RSS_GROWTH_MB = 50.0


def rss_mb() -> float:
    """The process's resident set size in MB (Linux /proc; peak RSS elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        import os

        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _soak(step_fn, reset_fn, steps: int) -> dict:
    reasons: Counter = Counter()
    episodes, nonfinite, largest = 0, 0, 0.0
    reset_fn()
    rss0 = rss_mb()
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, rewards, done, reason = step_fn()
        for o in obs:
            finite = np.isfinite(o)
            nonfinite += int(o.size - finite.sum())
            largest = max(largest, float(np.max(np.abs(o[finite]), initial=0.0)))
        nonfinite += sum(0 if np.isfinite(r) else 1 for r in rewards)
        if done:
            episodes += 1
            reasons[reason or "truncated"] += 1
            reset_fn()
    return {
        "steps": steps,
        "episodes": episodes,
        "terminations": dict(sorted(reasons.items())),
        "largest_observation": largest,
        "nonfinite_values": nonfinite,
        "rss_growth_mb": rss_mb() - rss0,
        "steps_per_second": steps / (time.perf_counter() - t0),
    }


def soak_leader_env(steps: int, seed: int) -> dict:
    import gymnasium as gym

    import coopenv  # noqa: F401  (registers the ids)
    from coopenv.envs import RandomizationConfig, termination_reason

    env = gym.make("CoopManipReach-v0", randomization=RandomizationConfig(**RANDOMIZATION))
    env.action_space.seed(seed)
    episode_seed = iter(range(seed, seed + 10**9))

    def reset():
        env.reset(seed=next(episode_seed))

    def step():
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        return [obs], [reward], terminated or truncated, termination_reason(info)

    try:
        return _soak(step, reset, steps)
    finally:
        env.close()


def soak_parallel_env(steps: int, seed: int) -> dict:
    from coopenv.envs import RandomizationConfig, parallel_env, termination_reason

    env = parallel_env(task="reach", randomization=RandomizationConfig(**RANDOMIZATION))
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    episode_seed = iter(range(seed, seed + 10**9))

    def reset():
        env.reset(seed=next(episode_seed))

    def step():
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        done = not env.agents
        reason = termination_reason(next(iter(infos.values()))) if infos else None
        return list(obs.values()), list(rewards.values()), done, reason

    try:
        return _soak(step, reset, steps)
    finally:
        env.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m coopenv.soak", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=positive_int, default=20_000, help="env steps per environment (default 20000)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    results = {
        "CoopManipReach-v0": soak_leader_env(args.steps, args.seed),
        "parallel_env(task='reach')": soak_parallel_env(args.steps, args.seed),
    }
    ok = all(r["nonfinite_values"] == 0 and r["rss_growth_mb"] < MAX_RSS_GROWTH_MB for r in results.values())
    if args.json:
        print(json.dumps({**results, "ok": ok}))
    else:
        for name, r in results.items():
            print(f"{name}: {r['steps']} steps, {r['episodes']} episodes, terminations {r['terminations']}, "
                  f"largest |obs| {r['largest_observation']:.3g}, non-finite {r['nonfinite_values']}, "
                  f"RSS growth {r['rss_growth_mb']:.1f} MB, {r['steps_per_second']:.0f} steps/s")
        print("ok" if ok else "FAILED: a non-finite value escaped or memory grew past 50 MB")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

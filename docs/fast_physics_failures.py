"""What tears at 120 Hz: the fast mode's failed held-out episodes, found and replayed.

    python docs/fast_physics_failures.py [--jobs 2] [--episodes 100]

Runs PPC on the held-out reach and sequence tasks (seeds 10000 and up, as docs/fast_physics.py)
at 120 Hz with 50 constraint-solver iterations (the fast mode as it first shipped), keeps the
episodes that ended by a failure, and replays each one at 240 Hz and at 120 Hz with more
iterations (60, the fast mode's now, :data:`coopenv.sim.world.SOLVER_ITERATIONS`; 75; 100; 200),
recording how it ends, when, and the largest grasp position error on the way. Writes
docs/fast_physics_failures.json and prints the table docs/speed.md shows.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from coopenv.cli import positive_int

ROOT = Path(__file__).resolve().parents[1]

TASKS = {"reach": "CoopManipReach-v0", "sequence": "CoopManipSequence-v0"}
ITERATIONS = (50, 60, 75, 100, 200)


def episode(env_id: str, seed: int, physics_hz: int, solver_iterations: int | None = None) -> dict:
    import gymnasium as gym

    import coopenv  # noqa: F401
    from coopenv.envs import baseline_leader, termination_reason
    from coopenv.sim import WorldConfig

    env = gym.make(env_id, task_seed=seed, physics_hz=physics_hz,
                   world=replace(WorldConfig(), solver_iterations=solver_iterations))
    obs, info = env.reset(seed=seed)
    ppc = baseline_leader(env)
    sim = env.unwrapped.episode.sim
    worst, done, t0 = 0.0, False, time.perf_counter()
    while not done:
        obs, _, terminated, truncated, info = env.step(ppc(obs))
        worst = max(worst, max(g.position_error() for g in sim.scene.grasps))
        done = terminated or truncated
    wall = time.perf_counter() - t0
    env.close()
    return {"seed": seed, "physics_hz": physics_hz, "solver_iterations": env.unwrapped.config.world.iterations,
            "termination": termination_reason(info), "t_end": float(info["t"]),
            "robustness": float(info["robustness"]), "max_grasp_error_mm": 1e3 * float(worst),
            "wall_seconds": wall, "satisfied": bool(info["robustness"] > 0 and termination_reason(info) is None
                                                    and info["robustness_final"])}


def _run(request):
    return episode(*request)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=positive_int, default=2)
    ap.add_argument("--episodes", type=positive_int, default=100)
    ap.add_argument("--out", default=str(ROOT / "docs" / "fast_physics_failures.json"))
    args = ap.parse_args(argv)
    import multiprocessing

    pool = multiprocessing.get_context("fork").Pool(args.jobs)
    result = {"episodes": args.episodes, "failures": []}
    for task, env_id in TASKS.items():
        seeds = range(10_000, 10_000 + args.episodes)
        fast = pool.map(_run, [(env_id, s, 120, ITERATIONS[0]) for s in seeds], chunksize=1)
        for ep in (e for e in fast if e["termination"] is not None):
            requests = [(env_id, ep["seed"], 240, None)] + [(env_id, ep["seed"], 120, n) for n in ITERATIONS[1:]]
            replays = pool.map(_run, requests)
            result["failures"].append({"task": task, "at_120": ep, "replays": replays})
    pool.close()
    Path(args.out).write_text(json.dumps(result, indent=2))
    print("| task | seed | run | ends | at t | robustness | largest grasp error | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for f in result["failures"]:
        for r in [f["at_120"], *f["replays"]]:
            print(f"| {f['task']} | {r['seed']} | {r['physics_hz']} Hz, {r['solver_iterations']} iterations | "
                  f"{r['termination'] or 'horizon'} | {r['t_end']:.2f} s | {r['robustness']:.3f} | "
                  f"{r['max_grasp_error_mm']:.1f} mm | {r['wall_seconds']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

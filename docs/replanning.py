"""PPC planned once against PPC planned again, on episodes where the object is pushed off its plan.

    python docs/replanning.py [--episodes 10] [--push-until 5.0]

For each training seed 0..N-1 of ``avoid`` and ``either``: the leader's action is replaced from
0.6 s to ``--push-until`` by a push (16 N x 0.25 along the way to the goal and 0.35 across it,
towards the side of the obstacle the plan did not take; for either, 0.35 towards the target the
plan did not choose), then handed back, to :func:`coopenv.envs.baseline_leader` (the plan from
t = 0) or to :class:`coopenv.envs.ReplanningLeader` (planned again once the object is outside its
funnel). Prints the table docs/stl-tasks.md shows and writes docs/replanning.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from coopenv.cli import positive_float, positive_int

ROOT = Path(__file__).resolve().parents[1]

ENV_IDS = {"avoid": "CoopManipAvoid-v0", "either": "CoopManipEither-v0"}


def push_direction(ep) -> np.ndarray:
    """The push (a normalised force) away from the episode's plan: across the straight path
    towards the obstacle's other side (avoid), or towards the other branch's target (either)."""
    start = np.asarray(ep.task.start)
    if ep.plan.keep_outs:
        goal = np.asarray(ep.plan.goals[0][2])
        vias = [np.asarray(s.target) for s in ep.plan.schedule.segments[1:-1]]
        along = (goal - start) / np.linalg.norm(goal - start)
        normal = np.array([-along[1], along[0], 0.0])
        side = np.sign(normal @ (vias[len(vias) // 2] - start))
        return 0.25 * along - 0.35 * side * normal
    other = ep.task.formula.operands[1 - ep.plan.branch]
    target = np.asarray(other.operands[0].operand.center)
    return 0.35 * (target - start) / np.linalg.norm(target - start)


def pushed_episode(family: str, seed: int, replanning: bool, push_until: float) -> dict:
    import gymnasium as gym

    import coopenv  # noqa: F401
    from coopenv.envs import ReplanningLeader, baseline_leader, termination_reason
    from coopenv.stl.planning import constraint_margins

    env = gym.make(ENV_IDS[family])
    obs, _ = env.reset(seed=seed)
    ep = env.unwrapped.episode
    push = np.concatenate((push_direction(ep), np.zeros(3)))
    leader = ReplanningLeader(env) if replanning else baseline_leader(env)
    done, times, path = False, [], []
    while not done:
        action = leader(obs)
        if 0.6 < ep.sim.time < push_until:
            action = push
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        times.append(ep.sim.time)
        path.append(ep.sim.scene.payload.state.p.copy())
    env.close()
    margins = constraint_margins(ep.task.formula, times, np.array(path))
    return {"family": family, "seed": seed, "leader": "replanning" if replanning else "plan",
            "robustness": float(info["robustness"]), "satisfied": bool(info["robustness"] > 0),
            "obstacle_margin": min(margins.values()) if margins else None,
            "replans": int(getattr(leader, "replans", 0)), "termination": termination_reason(info)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=positive_int, default=10, help="training seeds 0..N-1 per family")
    ap.add_argument("--push-until", type=positive_float, default=5.0, help="end of the push (s)")
    args = ap.parse_args(argv)
    rows = [pushed_episode(family, seed, replanning, args.push_until)
            for family in ENV_IDS for seed in range(args.episodes) for replanning in (False, True)]
    (ROOT / "docs" / "replanning.json").write_text(json.dumps({"push_until": args.push_until, "episodes": rows},
                                                              indent=1))
    print("| family | leader | satisfied | mean robustness | entered the obstacle | plans made again (mean) |")
    print("|---|---|---|---|---|---|")
    for family in ENV_IDS:
        for leader in ("plan", "replanning"):
            sel = [r for r in rows if r["family"] == family and r["leader"] == leader]
            entered = sum(1 for r in sel if r["obstacle_margin"] is not None and r["obstacle_margin"] < 0)
            print(f"| {family} | {leader} | {sum(r['satisfied'] for r in sel)} / {len(sel)} | "
                  f"{np.mean([r['robustness'] for r in sel]):.3f} | "
                  f"{entered if family == 'avoid' else '-'} | {np.mean([r['replans'] for r in sel]):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

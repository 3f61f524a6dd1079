"""Evaluate an RLlib multi-agent run on held-out task seeds, beside the paper's controllers.

    python train/evaluate_multiagent.py --run runs/ma_followers --episodes 50

Reads the run's run.json (task, team, roles, env config) and its final checkpoint, and runs each
held-out seed twice through the same ParallelEnv: with the learned roles, and with the paper's
controllers in their place. The table is the single-agent benchmark's (satisfaction with its
Wilson interval, robustness, funnel violations, effort, failures); for learned followers it adds
what the paper asks of them:

* ``release_speed`` / ``release_drift_m``: after the task's horizon the leader lets go (zero
  wrench) and the followers alone hold the object for 20 s: its speed at the end and how far it
  moved (Theorem 1: it comes to rest);
* ``load_share``: the followers' summed vertical force over the object's weight, averaged over
  the last 5 s of the task (the paper's followers carry ~1: the weight is theirs).

Writes results.json and results.csv into --out (default the run's folder, eval/).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from coopenv.cli import nonnegative_int, positive_int  # noqa: E402
from train.common import report_table  # noqa: E402
from train.evaluate import wilson  # noqa: E402
from train.train_multiagent import load_policies  # noqa: E402

RELEASE_SECONDS = 20.0


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a train_multiagent.py output folder (run.json, checkpoints/)")
    ap.add_argument("--checkpoint", default=None, help="checkpoint folder (default the run's final one)")
    ap.add_argument("--episodes", type=positive_int, default=50)
    ap.add_argument("--seed-start", type=nonnegative_int, default=10_000, help="first held-out task seed")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    run = Path(args.run)
    if not (run / "run.json").is_file():
        ap.error(f"--run: no run.json in {run}")
    args.meta = json.loads((run / "run.json").read_text())
    args.checkpoint = Path(args.checkpoint) if args.checkpoint else run / "checkpoints" / "final"
    if not args.checkpoint.is_dir():
        ap.error(f"--checkpoint: no checkpoint folder {args.checkpoint}")
    return args


def run_episode(env_config: dict, seed: int, learned: dict | None) -> dict:
    """One held-out episode; ``learned`` maps roles to policies (None: the paper's controllers)."""
    import coopenv
    from coopenv.envs import baseline_policies

    penv = coopenv.parallel_env(task_seed=seed, **env_config)
    obs, _ = penv.reset(seed=seed)
    ep = penv.episode
    sim = ep.sim
    base = baseline_policies(penv)
    policy = {a: (learned[a.split("_")[0]] if learned and a.split("_")[0] in learned else base[a])
              for a in penv.possible_agents}
    weight = ep.mass * sim.config.world.gravity
    nf = sim.n_followers
    t0 = time.perf_counter()
    ratios, shares, efforts = [], [], []
    last_seconds = 5.0
    while penv.agents:
        actions = {a: policy[a](obs[a]) for a in penv.agents}
        efforts.append(np.mean([np.linalg.norm(np.clip(actions[a], -1, 1)[:3]) for a in penv.agents]))
        obs, _, _, _, infos = penv.step(actions)
        t = sim.time
        if ep.schedule is not None:
            err = np.abs(sim.scene.payload.state.p - ep.schedule.target(t))
            gamma = ep.schedule.gamma(t)
            ratios.append(float(err.max() / gamma) if gamma > 0 else 0.0)
        if nf and t > ep.task.horizon - last_seconds:
            shares.append(float(sim.follower_wrenches[:, 2].sum() / weight))
    info = infos[penv.possible_agents[0]]
    wall = time.perf_counter() - t0
    failed = info["termination_reason"] is not None
    rho = min(float(info["robustness"]), 0.0) if failed else float(info["robustness"])
    row = {
        "seed": seed, "robustness": rho, "satisfied": bool(info["robustness_final"] and not failed and rho > 0),
        "termination": info["termination_reason"], "violation_rate": float(np.mean(np.array(ratios) >= 1.0)),
        "effort": float(np.mean(efforts)), "wall_seconds": wall,
        "load_share": float(np.mean(shares)) if shares else math.nan,
    }
    if nf and not failed:
        row.update(_release(penv, policy))
    penv.close()
    return row


def _release(penv, policy) -> dict:
    """The leader lets go; the followers (learned or the paper's) hold the object alone."""
    from coopenv.envs.common import action_to_wrench

    ep = penv.episode
    sim = ep.sim
    nf = sim.n_followers
    followers = [a for a in penv.possible_agents if a.startswith("follower")]
    substeps = penv.config.control_substeps
    p0 = sim.scene.payload.state.p.copy()
    reason = None
    for _ in range(int(round(RELEASE_SECONDS / (substeps * sim.dt)))):
        residuals = np.zeros((nf, 6))
        for a in followers:
            i = penv.robot_index(a)
            residuals[i] = action_to_wrench(policy[a](ep.observation(i)), penv.residual_limits, a)
        sim.set_follower_residuals(residuals)
        result = sim.rollout(substeps, wrenches=np.zeros((sim.scene.config.n_robots - nf, 6)), check_every=substeps)
        if result.reason is not None:
            reason = result.reason
            break
    ps = sim.scene.payload.state
    return {"release_speed": float(np.linalg.norm(ps.v[:3])), "release_drift_m": float(np.linalg.norm(ps.p - p0)),
            "release_failure": reason}


def summarise(name: str, eps: list[dict]) -> dict:
    n = len(eps)
    k = int(sum(e["satisfied"] for e in eps))
    rho = np.array([e["robustness"] for e in eps])

    def mean(key):
        vals = [e[key] for e in eps if key in e and e[key] is not None and np.isfinite(e[key])]
        return float(np.mean(vals)) if vals else math.nan

    return {
        "controllers": name, "episodes": n, "satisfaction_rate": k / n, "satisfaction_ci95": list(wilson(k, n)),
        "robustness_mean": float(rho.mean()), "robustness_min": float(rho.min()),
        "violation_rate": mean("violation_rate"), "effort": mean("effort"),
        "failures": int(sum(e["termination"] is not None for e in eps)),
        "load_share": mean("load_share"), "release_speed": mean("release_speed"),
        "release_drift_m": mean("release_drift_m"),
        "release_failures": int(sum(e.get("release_failure") is not None for e in eps)),
        "wall_seconds_per_episode": mean("wall_seconds"),
    }


def main(argv=None) -> int:
    args = parse_args(argv)
    meta = args.meta
    env_config = {k: v for k, v in meta["env_config"].items() if k != "task_seed"}
    learned = load_policies(args.checkpoint)
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    roles = "+".join(sorted(learned))
    rows, episodes = [], {}
    for name, policies in ((f"learned {roles}", learned), ("paper's controllers", None)):
        eps = [run_episode(env_config, s, policies) for s in seeds]
        episodes[name] = eps
        rows.append(summarise(name, eps))
        print(f"{name}: satisfied {rows[-1]['satisfaction_rate']:.2%} "
              f"(Wilson {rows[-1]['satisfaction_ci95'][0]:.2f}-{rows[-1]['satisfaction_ci95'][1]:.2f}), "
              f"mean robustness {rows[-1]['robustness_mean']:.4f}", flush=True)
    cols = ["controllers", "episodes", "satisfaction_rate", "robustness_mean", "robustness_min", "violation_rate",
            "effort", "failures", "load_share", "release_speed", "release_drift_m", "wall_seconds_per_episode"]
    out = Path(args.out or Path(args.run) / "eval")
    out.mkdir(parents=True, exist_ok=True)
    report_table(rows, cols, out, width=16)
    (out / "results.json").write_text(json.dumps(
        {"run": str(args.run), "checkpoint": str(args.checkpoint), "env_config": env_config, "seeds": seeds,
         "rows": rows, "episodes": episodes}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())

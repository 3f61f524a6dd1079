"""Learning curves on held-out task seeds: each checkpoint of one or more training runs, against env
steps and against wall-clock minutes, beside the PPC baseline's level.

    python train/curves.py --runs runs/ppo_reach_s0 runs/ppo_reach_s1 --episodes 20 --out docs/curve_reach.png

Every checkpoint (``DIR/checkpoints/model_<steps>_steps.zip`` with its VecNormalize statistics) is
run on the same held-out seeds (10000 and up, never drawn in training); the wall time of each
checkpoint comes from ``DIR/checkpoints/clock.csv``. Writes the figure and ``<out>.json`` with the
numbers.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_int
from coopenv.extras import require

from .evaluate import run_episodes
from .statistics import wilson


def curve(run_dir: Path, seeds: list[int], every: int = 1, jobs: int = 1) -> list[dict]:
    run = json.loads((run_dir / "run.json").read_text())
    clock = {}
    clock_file = run_dir / "checkpoints" / "clock.csv"
    if clock_file.is_file():
        with open(clock_file) as fh:
            clock = {int(r["timesteps"]): float(r["wall_seconds"]) for r in csv.DictReader(fh)}
    points = []
    checkpoints = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1]))
    chosen = [(int(m.stem.split("_")[1]), m) for m in checkpoints[every - 1 :: every]]
    requests = []
    for steps, model_path in chosen:
        source = (run, model_path, model_path.with_name(f"model_vecnormalize_{steps}_steps.pkl"))
        requests += [(run["env_id"], s, "model", source, run.get("env_kwargs")) for s in seeds]
    results = run_episodes(requests, jobs)
    for i, (steps, _) in enumerate(chosen):
        eps = results[i * len(seeds) : (i + 1) * len(seeds)]
        k = sum(e["satisfied"] for e in eps)
        points.append({"timesteps": steps, "wall_seconds": clock.get(steps), "satisfied": k, "episodes": len(eps),
                       "ci95": wilson(k, len(eps)), "robustness_mean": float(np.mean([e["robustness"] for e in eps]))})
        print(f"{run_dir.name} {steps}: {k}/{len(eps)}", flush=True)
    return points


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", nargs="+", required=True, help="training output folders")
    ap.add_argument("--episodes", type=positive_int, default=20, help="held-out seeds per checkpoint")
    ap.add_argument("--seed-start", type=nonnegative_int, default=10_000)
    ap.add_argument("--ppc-rate", type=float, default=None, help="PPC's held-out satisfaction rate, drawn as a line")
    ap.add_argument("--every", type=positive_int, default=1, help="use every N-th checkpoint (default all)")
    ap.add_argument("--out", default="docs/learning_curve.png")
    ap.add_argument("--jobs", type=positive_int, default=1, help="episodes run in parallel processes (default 1)")
    args = ap.parse_args(argv)
    for r in args.runs:
        if not (Path(r) / "run.json").is_file():
            ap.error(f"--runs: {r!r} holds no run.json")
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    curves = {r: curve(Path(r), seeds, args.every, args.jobs) for r in args.runs}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    numbers = {"seeds": seeds, "ppc_rate": args.ppc_rate, "runs": curves}
    out.with_suffix(".json").write_text(json.dumps(numbers, indent=2))

    require("matplotlib", purpose="the figures (--no-plots skips them)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), sharey=True)
    for name, pts in curves.items():
        rate = [p["satisfied"] / p["episodes"] for p in pts]
        label = Path(name).name
        axes[0].plot([p["timesteps"] / 1e3 for p in pts], rate, "o-", ms=3, label=label)
        timed = [(p["wall_seconds"] / 60.0, r) for p, r in zip(pts, rate) if p["wall_seconds"] is not None]
        if timed:
            axes[1].plot(*zip(*timed), "o-", ms=3, label=label)
    for ax in axes:
        if args.ppc_rate is not None:
            ax.axhline(args.ppc_rate, color="k", ls="--", lw=0.8, label="PPC")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_xlabel("env steps (thousands)")
    axes[1].set_xlabel("wall-clock minutes (2-core machine)")
    axes[0].set_ylabel(f"satisfied, {args.episodes} held-out seeds")
    axes[1].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

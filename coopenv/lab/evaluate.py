"""Learned leaders against the PPC baseline on the same held-out task seeds, in one table.

    python train/evaluate.py --models runs/sac_reach [runs/other ...] --task reach --episodes 50

A caller of the benchmark (:mod:`coopenv.lab.benchmark`: its episode and its summary), for comparing
several training runs on their own env at once; ``coopenv benchmark`` scores one policy on a suite.

Each leader runs the same episodes: task seeds from --seed-start (default 10000, never drawn in
training) up. Prints a table and writes results.csv and results.json (one row per leader:
satisfaction rate with a 95 % Wilson interval, mean robustness with a 95 % interval, minimum
robustness, funnel-violation rate, control effort, time to reach each target, wall time), plus
robustness.png (the distributions) and trajectory.png (one seed, each leader against its funnels).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_int
from coopenv.extras import require
from coopenv.sim import PHYSICS_RATES

from .benchmark import PolicySpec, run_leader_episode
from .common import TASK_ENV_IDS, map_episodes, report_table
from .metrics import summarise as benchmark_summary
from .statistics import wilson  # noqa: F401  (re-exported)


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", nargs="*", default=[], help="training output folders (model.zip, run.json)")
    ap.add_argument("--task", default="reach", help=f"task family: {sorted(TASK_ENV_IDS)} (default reach)")
    ap.add_argument("--episodes", type=positive_int, default=50)
    ap.add_argument("--seed-start", type=nonnegative_int, default=10_000, help="first held-out task seed")
    ap.add_argument("--no-ppc", action="store_true", help="leave the PPC baseline out")
    ap.add_argument("--ppc-ignoring-obstacles", action="store_true",
                    help="add PPC on the plan made as if there were no obstacle (the avoid family's contrast)")
    ap.add_argument("--out", default=None, help="output folder (default runs/eval_{task})")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--trajectory-seed", type=nonnegative_int, default=None, help="seed of the trajectory plot")
    ap.add_argument("--jobs", type=positive_int, default=1, help="episodes run in parallel processes (default 1)")
    ap.add_argument("--physics-hz", type=int, choices=PHYSICS_RATES, default=None,
                    help="run every leader at this physics rate (default: the models' own, else 240)")
    args = ap.parse_args(argv)
    if args.task not in TASK_ENV_IDS:
        ap.error(f"--task: expected one of {sorted(TASK_ENV_IDS)}, got {args.task!r}")
    for model in args.models:
        if not (Path(model) / "run.json").is_file() or not (Path(model) / "model.zip").is_file():
            ap.error(f"--models: {model!r} holds no model.zip and run.json")
    if args.no_ppc and not args.models and not args.ppc_ignoring_obstacles:
        ap.error("nothing to evaluate: give --models or drop --no-ppc")
    return args


#: the contrast row of --ppc-ignoring-obstacles: PPC on the plan made as if there were no obstacle
PPC_BLIND = "ppc-ignoring-obstacles"


def _spec(leader: str, model_dir: str | Path | None) -> PolicySpec:
    """The benchmark's SPEC for a row of this table: PPC, its obstacle-blind contrast, or a saved model."""
    if model_dir is not None:
        return PolicySpec(leader, "sb3", str(model_dir))
    if leader not in (PPC, PPC_BLIND):
        raise ValueError(f"leader {leader!r}: give its model folder, or one of {(PPC, PPC_BLIND)}")
    return PolicySpec(leader, "builtin", leader)


PPC = "ppc"


def run_episode(env_id: str, seed: int, leader: str, model_dir: str | Path | None = None,
                env_kwargs: dict | None = None) -> dict:
    """One episode of ``leader`` (``ppc``, ``ppc-ignoring-obstacles``, or a name with its
    ``model_dir``, a run folder or one of its ``checkpoints/model_<N>_steps.zip``):
    :func:`coopenv.lab.benchmark.run_leader_episode`'s row, named."""
    row = run_leader_episode(env_id, seed, _spec(leader, model_dir), env_kwargs)
    return {"leader": leader, **row}


def _run_request(request: tuple) -> dict:
    env_id, seed, leader, source, env_kwargs = request
    model = None if source is None else Path(source[1])
    # a run's final model by its folder; a checkpoint (coopenv curves) by its file
    return run_episode(env_id, seed, leader, None if model is None else (
        model.parent if model.name == "model.zip" else model), env_kwargs)


def model_source(model_dir: str | Path) -> tuple:
    """A saved model as a request's ``source``: (its run.json, model.zip, vecnormalize.pkl)."""
    d = Path(model_dir)
    return json.loads((d / "run.json").read_text()), d / "model.zip", d / "vecnormalize.pkl"


def run_episodes(requests: list[tuple], jobs: int = 1) -> list[dict]:
    """:func:`run_episode` for each request ``(env_id, seed, leader, source, env_kwargs)``, in order;
    ``source`` is None for PPC or :func:`model_source`'s. ``jobs > 1`` runs them in that many forked
    processes, each loading a model once."""
    return map_episodes(_run_request, requests, jobs)


def summarise(name: str, eps: list[dict], meta: dict | None) -> dict:
    """One row of the table: the benchmark's summary (:func:`coopenv.lab.metrics.summarise`) and
    what this table adds (the funnel-violation rate, time to the targets, wall time, the training run)."""
    missing = [e for e in eps if "no_baseline" in e]
    if missing:  # the compiler found no sound plan for these tasks: the table says so
        return {"leader": name, "episodes": len(eps), "satisfaction_rate": "no baseline",
                "no_baseline_episodes": len(missing), "no_baseline_reason": missing[0]["no_baseline"]}
    summary = benchmark_summary(eps)
    reach = np.array(
        [np.nanmean(e["reach_times"]) if not all(map(math.isnan, e["reach_times"])) else math.nan for e in eps]
    )
    row = {
        "leader": name,
        **{k: summary[k] for k in ("episodes", "satisfaction_rate", "satisfaction_ci95", "robustness_mean",
                                   "robustness_ci95", "robustness_iqm", "robustness_min", "failures")},
        "violation_rate": summary["violation_rate_mean"],
        "effort_N": summary["effort_mean"],
        "reach_time_s": float(np.nanmean(reach)) if np.isfinite(reach).any() else None,
        "reached_fraction": float(np.mean(np.isfinite(reach))),
        # episodes that entered an obstacle or left the corridor before the goal (None: no task had one)
        "constraint_violations": summary.get("constraint_violations"),
        "constraint_margin_min": summary.get("constraint_margin_min"),
        "wall_seconds_per_episode": summary["wall_seconds_mean"],
    }
    if meta:
        row.update(
            {
                "train_algo": meta["algo"],
                "train_timesteps": meta["timesteps"],
                "train_wall_seconds": meta["wall_seconds"],
                "train_n_envs": meta["n_envs"],
            }
        )
    return row


def main(argv=None) -> int:
    args = parse_args(argv)
    env_id, env_kwargs = TASK_ENV_IDS[args.task], {}
    sources = [model_source(m) for m in args.models]
    metas = [meta for meta, _, _ in sources]
    if metas:  # the models' own env (id and keyword arguments, from their run.json)
        envs = {(meta["env_id"], json.dumps(meta.get("env_kwargs") or {}, sort_keys=True)) for meta in metas}
        if len(envs) > 1:
            raise SystemExit(f"the models were trained on different envs {sorted(envs)}: evaluate them separately")
        env_id, env_kwargs = metas[0]["env_id"], metas[0].get("env_kwargs") or {}
        if metas[0]["task"] != args.task:
            raise SystemExit(f"--task {args.task!r}, but the models were trained on {metas[0]['task']!r}")
    if args.physics_hz is not None:  # e.g. a leader trained in the fast mode, evaluated at 240 Hz
        env_kwargs = {**env_kwargs, "physics_hz": args.physics_hz}
    out = Path(args.out or f"runs/eval_{args.task}")
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    leaders = [] if args.no_ppc else [("ppc", None, None)]
    if args.ppc_ignoring_obstacles:
        leaders.append((PPC_BLIND, None, None))
    for m, source in zip(args.models, sources):
        leaders.append((f"{source[0]['algo']}:{Path(m).name}", source, source[0]))
    requests = [(env_id, s, name, source, env_kwargs)
                for name, source, _ in leaders for s in seeds]
    results = run_episodes(requests, args.jobs)
    rows, episodes = [], {}
    for i, (name, _, meta) in enumerate(leaders):
        eps = results[i * len(seeds) : (i + 1) * len(seeds)]
        episodes[name] = eps
        rows.append(summarise(name, eps, meta))
        if "no_baseline_reason" in rows[-1]:
            print(f"{name}: no baseline ({rows[-1]['no_baseline_reason']})", flush=True)
            continue
        print(
            f"{name}: satisfied {rows[-1]['satisfaction_rate']:.2%}, mean robustness {rows[-1]['robustness_mean']:.4f}",
            flush=True,
        )
    cols = [
        "leader",
        "episodes",
        "satisfaction_rate",
        "robustness_mean",
        "robustness_min",
        "violation_rate",
        "effort_N",
        "reach_time_s",
        "failures",
        "constraint_violations",
        "wall_seconds_per_episode",
    ]
    report_table([{c: r.get(c, "") for c in cols} | r for r in rows], cols, out)
    per_episode = {n: [{k: v for k, v in e.items() if k != "trace"} for e in eps] for n, eps in episodes.items()}
    (out / "results.json").write_text(
        json.dumps(
            {"env_id": env_id, "env_kwargs": env_kwargs, "seeds": seeds, "leaders": rows, "episodes": per_episode},
            indent=2,
        )
    )
    if not args.no_plots:
        plot(episodes, out, args.trajectory_seed if args.trajectory_seed is not None else seeds[0])
    return 0


def plot(episodes: dict, out: Path, seed: int) -> None:
    require("matplotlib", purpose="the figures (--no-plots skips them)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in episodes if all("trace" in e for e in episodes[n])]  # leaders with a baseline
    if not names:
        return
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.boxplot([[e["robustness"] for e in episodes[n]] for n in names], tick_labels=names, showmeans=True)
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.set_ylabel("final STL robustness")
    ax.set_title("Robustness on held-out seeds")
    fig.tight_layout()
    fig.savefig(out / "robustness.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(len(names), 2, figsize=(9, 2.6 * len(names)), squeeze=False)
    for row, n in zip(axes, names):
        ep = next((e for e in episodes[n] if e["seed"] == seed), episodes[n][0])
        tr = ep["trace"]
        for j, ax in enumerate(row):
            ax.plot(tr["t"], tr["p"][:, j] - tr["target"][:, j], label=f"e_{'xy'[j]}")
            ax.plot(tr["t"], tr["gamma"], "k--", lw=0.8)
            ax.plot(tr["t"], -tr["gamma"], "k--", lw=0.8)
            ax.set_title(f"{n}, seed {ep['seed']}: e_{'xy'[j]} and the compiled funnel", fontsize=9)
            ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "trajectory.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())

"""Train a learned leader on CoopManip-v0 or a variant with Stable-Baselines3 (PPO or SAC).

    python train/train_leader.py --algo ppo --task reach --timesteps 300000 --n-envs 2 --out runs/ppo_reach

Hyperparameters come from train/configs/{algo}_{task}.yml. The output folder gets model.zip,
vecnormalize.pkl (the observation normalisation, needed to run the model), run.json (settings,
throughput, wall time), checkpoints/, eval/ (periodic evaluation on separate seeds) and, with
--tensorboard, TensorBoard logs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

if __package__:  # python -m train.train_leader
    from .common import TASK_ENV_IDS, algo_class, load_config, make_env_fn
else:  # python train/train_leader.py: this folder is on sys.path
    from common import TASK_ENV_IDS, algo_class, load_config, make_env_fn


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    ap.add_argument(
        "--task", default="reach", help=f"task family with a config: {sorted(TASK_ENV_IDS)} (default reach)"
    )
    ap.add_argument("--config", default=None, help="a hyperparameter YAML instead of train/configs/{algo}_{task}.yml")
    ap.add_argument("--timesteps", type=int, default=300_000)
    ap.add_argument("--n-envs", type=int, default=2, help="parallel environments (SubprocVecEnv when > 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="output folder (default runs/{algo}_{task}_s{seed})")
    ap.add_argument("--eval-freq", type=int, default=20_000, help="evaluate every this many steps (0: never)")
    ap.add_argument("--eval-episodes", type=int, default=5)
    ap.add_argument("--checkpoint-freq", type=int, default=50_000)
    ap.add_argument("--max-minutes", type=float, default=None, help="stop (and save) after this much wall time")
    ap.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs under --out/tb")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.timesteps <= 0 or args.n_envs <= 0:
        ap.error("--timesteps and --n-envs must be positive")
    return args


def _wall_clock_budget_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class WallClockBudget(BaseCallback):
        """Stops training once the wall-clock budget is spent."""

        def __init__(self, seconds: float):
            super().__init__()
            self.seconds = seconds

        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            return time.perf_counter() - self.t0 < self.seconds

    return WallClockBudget


def train(args) -> dict:
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    torch.set_num_threads(1)
    WallClockBudget = _wall_clock_budget_class()
    cfg = load_config(args.algo, args.task, args.config)
    env_id = cfg.pop("env_id")
    norm_kwargs = cfg.pop("normalize", None)
    policy = cfg.pop("policy", "MlpPolicy")
    out = Path(args.out or f"runs/{args.algo}_{args.task}_s{args.seed}")
    out.mkdir(parents=True, exist_ok=True)

    fns = [make_env_fn(env_id) for _ in range(args.n_envs)]
    venv = SubprocVecEnv(fns, start_method="fork") if args.n_envs > 1 else DummyVecEnv(fns)
    venv.seed(args.seed)
    if norm_kwargs:
        venv = VecNormalize(venv, gamma=cfg.get("gamma", 0.99), **norm_kwargs)
    callbacks = [
        CheckpointCallback(
            max(args.checkpoint_freq // args.n_envs, 1),
            str(out / "checkpoints"),
            name_prefix="model",
            save_vecnormalize=bool(norm_kwargs),
        )
    ]
    if args.max_minutes is not None:
        callbacks.append(WallClockBudget(args.max_minutes * 60.0))
    eval_env = None
    if args.eval_freq > 0:
        eval_env = DummyVecEnv([make_env_fn(env_id)])
        eval_env.seed(args.seed + 1000)  # separate seeds (held-out evaluation uses task seeds >= 10000)
        if norm_kwargs:
            eval_env = VecNormalize(
                eval_env,
                training=False,
                norm_reward=False,
                **{k: v for k, v in norm_kwargs.items() if k not in ("norm_reward",)},
            )
        callbacks.append(
            EvalCallback(
                eval_env,
                n_eval_episodes=args.eval_episodes,
                eval_freq=max(args.eval_freq // args.n_envs, 1),
                log_path=str(out / "eval"),
                best_model_save_path=str(out / "eval"),
                deterministic=True,
                verbose=0,
            )
        )
    model = algo_class(args.algo)(
        policy,
        venv,
        seed=args.seed,
        verbose=0,
        device="cpu",
        tensorboard_log=str(out / "tb") if args.tensorboard else None,
        **cfg,
    )
    if eval_env is not None and norm_kwargs:
        callbacks[-1].eval_env.obs_rms = venv.obs_rms  # evaluate with the training statistics
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=callbacks, progress_bar=not args.no_progress)
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    if norm_kwargs:
        venv.save(str(out / "vecnormalize.pkl"))
    run = {
        "algo": args.algo,
        "task": args.task,
        "env_id": env_id,
        "timesteps": int(model.num_timesteps),
        "timesteps_asked": args.timesteps,
        "n_envs": args.n_envs,
        "seed": args.seed,
        "wall_seconds": wall,
        "steps_per_second": model.num_timesteps / wall,
        "hyperparameters": cfg,
        "normalize": norm_kwargs,
        "command": " ".join(["python", "train/train_leader.py", *sys.argv[1:]]),
    }
    (out / "run.json").write_text(json.dumps(run, indent=2))
    venv.close()
    if eval_env is not None:
        eval_env.close()
    return run


def main(argv=None) -> int:
    run = train(parse_args(argv))
    print(
        json.dumps({k: run[k] for k in ("algo", "env_id", "timesteps", "wall_seconds", "steps_per_second")}, indent=2)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

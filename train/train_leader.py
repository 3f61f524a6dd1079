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
import signal
import sys
import time
from pathlib import Path

from coopenv.cli import nonnegative_int, positive_float, positive_int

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
    ap.add_argument("--timesteps", type=positive_int, default=300_000, help="total env steps (default 300000)")
    ap.add_argument("--n-envs", type=positive_int, default=2, help="parallel environments (SubprocVecEnv when > 1)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--out", default=None, help="output folder (default runs/{algo}_{task}_s{seed})")
    ap.add_argument("--eval-freq", type=nonnegative_int, default=20_000, help="evaluate every N steps (0: never)")
    ap.add_argument("--eval-episodes", type=positive_int, default=5)
    ap.add_argument("--checkpoint-freq", type=positive_int, default=50_000)
    ap.add_argument("--max-minutes", type=positive_float, default=None, help="stop (and save) after this wall time")
    ap.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs under --out/tb")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument(
        "--resume",
        metavar="DIR",
        default=None,
        help="continue the run saved in DIR (its settings; the step count carries on up to --timesteps)",
    )
    args = ap.parse_args(argv)
    if args.resume is not None:
        run_file = Path(args.resume) / "run.json"
        if not run_file.is_file():
            ap.error(f"--resume: no run.json in {args.resume!r}")
        saved = json.loads(run_file.read_text())
        for key in ("algo", "task", "seed", "n_envs"):
            setattr(args, key, saved[key])
        args.config = saved.get("config_file")
        args.out = args.resume
    try:
        load_config(args.algo, args.task, args.config)
    except ValueError as exc:
        ap.error(str(exc))
    return args


def _callback_classes():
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

    class StopOnSignal(BaseCallback):
        """Stops training at the next step after SIGINT or SIGTERM, so that it is saved."""

        def __init__(self, flag: dict):
            super().__init__()
            self.flag = flag

        def _on_step(self) -> bool:
            return self.flag.get("signal") is None

    class CheckpointClock(BaseCallback):
        """Appends (timesteps, wall seconds) to checkpoints/clock.csv at every checkpoint, so that
        a learning curve can be drawn against wall-clock time as well as env steps."""

        def __init__(self, every: int, path: Path, wall_offset: float):
            super().__init__()
            self.every, self.path, self.offset = every, path, wall_offset

        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if not self.path.is_file():
                self.path.write_text("timesteps,wall_seconds\n")

        def _on_step(self) -> bool:
            if self.n_calls % self.every == 0:
                with open(self.path, "a") as fh:
                    fh.write(f"{self.num_timesteps},{self.offset + time.perf_counter() - self.t0:.1f}\n")
            return True

    return WallClockBudget, StopOnSignal, CheckpointClock


def _latest_checkpoint(out: Path):
    """(model path, vecnormalize path or None, steps) of the most advanced save in ``out``."""
    found = []
    if (out / "model.zip").is_file() and (out / "run.json").is_file():
        steps = json.loads((out / "run.json").read_text()).get("timesteps", 0)
        found.append((steps, out / "model.zip", out / "vecnormalize.pkl"))
    for f in (out / "checkpoints").glob("model_*_steps.zip"):
        steps = int(f.stem.split("_")[1])
        found.append((steps, f, out / "checkpoints" / f"model_vecnormalize_{steps}_steps.pkl"))
    if not found:
        raise FileNotFoundError(f"--resume: no model.zip or checkpoint in {out}")
    steps, model, norm = max(found, key=lambda t: t[0])
    return model, (norm if norm.is_file() else None), steps


def train(args) -> dict:
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    torch.set_num_threads(1)
    WallClockBudget, StopOnSignal, CheckpointClock = _callback_classes()
    cfg = load_config(args.algo, args.task, args.config)
    env_id = cfg.pop("env_id")
    env_kwargs = cfg.pop("env_kwargs", None) or {}
    warmup = cfg.pop("warmup", None)
    wrapper = cfg.pop("wrapper", None)
    norm_kwargs = cfg.pop("normalize", None)
    policy = cfg.pop("policy", "MlpPolicy")
    out = Path(args.out or f"runs/{args.algo}_{args.task}_s{args.seed}")
    out.mkdir(parents=True, exist_ok=True)
    previous = json.loads((out / "run.json").read_text()) if args.resume else {}

    if warmup is not None and args.resume:
        raise ValueError("--resume: a run with a warm-up stage resumes on its main env only; drop 'warmup'")
    after = dict((warmup or {}).get("after") or {})  # hyperparameters of the stage after the warm-up
    for key, value in after.items():
        if key != "learning_rate":
            raise ValueError(f"warmup.after: only learning_rate can change after the warm-up, got {key!r}")
        if not (isinstance(value, (int, float)) and value > 0):
            raise ValueError(f"warmup.after.learning_rate must be a positive number, got {value!r}")

    def make_venv(stage_env_id: str, stage_kwargs: dict):
        fns = [make_env_fn(stage_env_id, stage_kwargs, wrapper) for _ in range(args.n_envs)]
        v = SubprocVecEnv(fns, start_method="fork") if args.n_envs > 1 else DummyVecEnv(fns)
        v.seed(args.seed + (previous.get("timesteps", 0) if args.resume else 0))
        return v

    main_env = (env_id, env_kwargs)
    if warmup is not None:  # the first stage of the curriculum; the main env takes over after it
        env_id, env_kwargs = warmup["env_id"], warmup.get("env_kwargs") or {}
    venv = make_venv(env_id, env_kwargs)
    resume_from = None
    if args.resume:
        model_path, norm_path, resume_steps = _latest_checkpoint(out)
        resume_from = {"model": str(model_path), "timesteps": resume_steps}
        if norm_kwargs:
            if norm_path is None:
                raise FileNotFoundError(f"--resume: {model_path} has no saved VecNormalize statistics")
            venv = VecNormalize.load(str(norm_path), venv)
            venv.training = True
    elif norm_kwargs:
        venv = VecNormalize(venv, gamma=cfg.get("gamma", 0.99), **norm_kwargs)
    flag: dict = {}
    callbacks = [
        StopOnSignal(flag),
        CheckpointCallback(
            max(args.checkpoint_freq // args.n_envs, 1),
            str(out / "checkpoints"),
            name_prefix="model",
            save_vecnormalize=bool(norm_kwargs),
        ),
        CheckpointClock(
            max(args.checkpoint_freq // args.n_envs, 1), out / "checkpoints" / "clock.csv",
            previous.get("wall_seconds", 0.0),
        ),
    ]
    if args.max_minutes is not None:
        callbacks.append(WallClockBudget(args.max_minutes * 60.0))
    eval_env = None
    if args.eval_freq > 0:
        eval_env = DummyVecEnv([make_env_fn(env_id, env_kwargs, wrapper)])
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
    algo = algo_class(args.algo)
    if resume_from is not None:
        model = algo.load(resume_from["model"], env=venv, device="cpu")
        buffer = Path(resume_from["model"]).with_name("replay_buffer.pkl")
        if hasattr(model, "load_replay_buffer") and buffer.is_file():
            model.load_replay_buffer(str(buffer))
    else:
        model = algo(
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

    def run_record(wall: float, interrupted) -> dict:
        total_wall = wall + previous.get("wall_seconds", 0.0)
        return {
            "algo": args.algo,
            "task": args.task,
            "env_id": main_env[0],
            "env_kwargs": main_env[1],
            "wrapper": wrapper,
            "warmup": warmup,
            "config_file": args.config,
            "timesteps": int(model.num_timesteps),
            "timesteps_asked": args.timesteps,
            "n_envs": args.n_envs,
            "seed": args.seed,
            "wall_seconds": total_wall,
            "steps_per_second": model.num_timesteps / total_wall if total_wall > 0 else 0.0,
            "hyperparameters": cfg,
            "normalize": norm_kwargs,
            "interrupted_by": interrupted,
            "resumed_from": previous.get("resumed_from", []) + ([resume_from] if resume_from else []),
            "command": " ".join(["python", "train/train_leader.py", *sys.argv[1:]]),
        }

    if not args.resume:  # the settings, while it runs (a resume reads them from here)
        (out / "run.json").write_text(json.dumps({**run_record(0.0, None), "running": True}, indent=2))

    def on_signal(signum, _frame):
        flag["signal"] = signal.Signals(signum).name

    handlers = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    t0 = time.perf_counter()
    try:
        if warmup is not None:
            share = float(warmup["fraction"])
            stage = [c for c in callbacks if not isinstance(c, WallClockBudget)]
            if args.max_minutes is not None:
                stage.append(WallClockBudget(share * args.max_minutes * 60.0))
            model.learn(total_timesteps=int(share * args.timesteps), callback=stage,
                        progress_bar=not args.no_progress, reset_num_timesteps=True)
            stats = venv if norm_kwargs else None
            (out / "warmup.json").write_text(json.dumps(
                {"env_id": env_id, "env_kwargs": env_kwargs, "timesteps": int(model.num_timesteps),
                 "wall_seconds": time.perf_counter() - t0}, indent=2))
            venv.close()
            env_id, env_kwargs = main_env
            venv = make_venv(env_id, env_kwargs)
            if norm_kwargs:  # the normalisation carries over: the policy's inputs keep their scale
                venv = VecNormalize(venv, gamma=cfg.get("gamma", 0.99), **norm_kwargs)
                venv.obs_rms, venv.ret_rms = stats.obs_rms, stats.ret_rms
            model.set_env(venv)
            if "learning_rate" in after:  # fine-tune on the main env at its own step size
                model.learning_rate = float(after["learning_rate"])
                model._setup_lr_schedule()
            for c in callbacks:  # the clock goes on counting from the start of the run
                if isinstance(c, CheckpointClock):
                    c.offset += time.perf_counter() - t0
            if args.max_minutes is not None:
                callbacks = [c for c in callbacks if not isinstance(c, WallClockBudget)]
                callbacks.append(WallClockBudget(args.max_minutes * 60.0 - (time.perf_counter() - t0)))
        remaining = max(args.timesteps - model.num_timesteps, 0)
        if remaining and flag.get("signal") is None:
            model.learn(
                total_timesteps=remaining,
                callback=callbacks,
                progress_bar=not args.no_progress,
                reset_num_timesteps=resume_from is None and warmup is None,
            )
    finally:
        for sig, old in handlers.items():
            signal.signal(sig, old)
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    if hasattr(model, "save_replay_buffer") and flag.get("signal"):
        model.save_replay_buffer(str(out / "replay_buffer.pkl"))  # an interrupted off-policy run resumes with it
    if norm_kwargs:
        venv.save(str(out / "vecnormalize.pkl"))
    run = run_record(wall, flag.get("signal"))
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

"""Train a learned leader on CoopManip-v0 or a variant with Stable-Baselines3 (PPO or SAC).

    python train/train_leader.py --algo ppo --task reach --n-envs 2 --out runs/ppo_reach

Hyperparameters come from train/configs/{algo}_{task}.yml, and so does the step budget
(``n_timesteps``; ``--timesteps`` overrides it): a run is defined by its env steps, so it trains
the same leader on a fast machine and a slow one. ``--max-minutes`` is a safety cap; a run it
stops early says how many steps it missed. The output folder gets model.zip, vecnormalize.pkl
(the observation normalisation, needed to run the model), run.json (settings, steps, wall time
and this machine's raw physics step, to scale the wall time by), checkpoints/, eval/ (periodic
evaluation on separate seeds) and, with --tensorboard, TensorBoard logs.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_float, positive_int
from coopenv.sim import PHYSICS_RATES
from coopenv.validation import check_int, check_number

from .common import TASK_ENV_IDS, algo_class, append_clock, load_config, make_env_fn
from .sampling import SegmentPPO, WorkerPool

DEFAULT_TIMESTEPS = 300_000  # when neither the config (n_timesteps) nor --timesteps gives a budget


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    ap.add_argument(
        "--task", default="reach", help=f"task family with a config: {sorted(TASK_ENV_IDS)} (default reach)"
    )
    ap.add_argument("--config", default=None, help="a hyperparameter YAML instead of train/configs/{algo}_{task}.yml")
    ap.add_argument("--timesteps", type=positive_int, default=None,
                    help=f"total env steps (default: the config's n_timesteps, else {DEFAULT_TIMESTEPS})")
    ap.add_argument("--n-envs", type=positive_int, default=2, help="parallel environments (SubprocVecEnv when > 1)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--out", default=None, help="output folder (default runs/{algo}_{task}_s{seed})")
    ap.add_argument("--eval-freq", type=nonnegative_int, default=20_000, help="evaluate every N steps (0: never)")
    ap.add_argument("--eval-episodes", type=positive_int, default=5)
    ap.add_argument("--checkpoint-freq", type=positive_int, default=50_000)
    ap.add_argument("--max-minutes", type=positive_float, default=None,
                    help="a safety cap: stop (and save) after this wall time, reporting the steps it left out")
    ap.add_argument("--physics-hz", type=int, choices=PHYSICS_RATES, default=None,
                    help="train at this physics rate (both stages; default: the config's env, 240 Hz)")
    ap.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs under --out/tb")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument(
        "--resume",
        metavar="DIR",
        default=None,
        help="continue the run saved in DIR (its settings; the step count carries on up to --timesteps)",
    )
    return ap


def parse_args(argv=None) -> argparse.Namespace:
    """The command line's arguments, parsed and nothing else (:meth:`Run.from_args` builds the run)."""
    return build_parser().parse_args(argv)


def resolve(args: argparse.Namespace) -> argparse.Namespace:
    """``args`` completed for a run: a resumed run's own settings (its run.json) in place of the
    command line's, and the hyperparameter file checked; a ValueError names what is wrong."""
    if args.resume is not None:
        run_file = Path(args.resume) / "run.json"
        if not run_file.is_file():
            raise ValueError(f"--resume: no run.json in {args.resume!r}")
        saved = json.loads(run_file.read_text())
        for key in ("algo", "task", "seed", "n_envs"):
            setattr(args, key, saved[key])
        args.physics_hz = (saved.get("env_kwargs") or {}).get("physics_hz")
        args.config = saved.get("config_file")
        args.out = args.resume
    load_config(args.algo, args.task, args.config)
    return args


def _callback_classes():
    from stable_baselines3.common.callbacks import BaseCallback

    class WallClockBudget(BaseCallback):
        """Stops training once ``seconds`` have passed since ``t0`` (the run's start, across its
        stages); ``fired`` says it did."""

        def __init__(self, seconds: float, t0: float):
            super().__init__()
            self.seconds, self.t0, self.fired = seconds, t0, False

        def _on_step(self) -> bool:
            if time.perf_counter() - self.t0 >= self.seconds:
                self.fired = True
            return not self.fired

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

        def _on_step(self) -> bool:
            if self.n_calls % self.every == 0:
                append_clock(self.path, self.num_timesteps, self.offset + time.perf_counter() - self.t0)
            return True

    return WallClockBudget, StopOnSignal, CheckpointClock


def _lagrange_multiplier_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class LagrangeMultiplier(BaseCallback):
        """PPO-Lagrangian's multiplier (Ray, Achiam and Amodei 2019, "Benchmarking Safe Exploration
        in Deep RL"): PPO trains on r - lambda c, the step's cost ``info["cost"]`` taken off the
        (normalised) reward in the rollout as it is collected, before the rollout buffer stores it
        (the penalty is applied here, in the learner, so that the worker pool's envs need no
        message: one would stall the collection that overlaps training). After each rollout,
        lambda <- max(0, lambda + multiplier_lr (J_c - cost_limit)), J_c the mean cost of the
        episodes that ended in it. Each update is a row of ``path`` (timesteps, episodes, J_c, lambda)."""

        def __init__(self, path: Path, cost_limit: float, multiplier_lr: float, multiplier_init: float):
            super().__init__()
            self.path, self.cost_limit, self.lr = Path(path), float(cost_limit), float(multiplier_lr)
            self.value = float(multiplier_init)
            self._running: np.ndarray | None = None
            self._ended: list[float] = []

        def _on_training_start(self) -> None:
            if not self.path.exists():
                self.path.write_text("timesteps,episodes,episode_cost,multiplier\n")

        def _on_step(self) -> bool:
            infos, dones, rewards = self.locals["infos"], self.locals["dones"], self.locals["rewards"]
            costs = np.array([float(info.get("cost", 0.0)) for info in infos])
            rewards -= (self.value * costs).astype(rewards.dtype)  # in place: the array the buffer stores
            if self._running is None:
                self._running = np.zeros(len(infos))
            for i in range(len(infos)):
                self._running[i] += costs[i]
                if dones[i]:
                    self._ended.append(float(self._running[i]))
                    self._running[i] = 0.0
            return True

        def _on_rollout_end(self) -> None:
            if not self._ended:
                return
            mean_cost = float(np.mean(self._ended))
            self.value = max(0.0, self.value + self.lr * (mean_cost - self.cost_limit))
            with self.path.open("a") as f:
                f.write(f"{self.num_timesteps},{len(self._ended)},{mean_cost:.4f},{self.value:.6f}\n")
            self._ended = []

    return LagrangeMultiplier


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


@dataclass
class Plan:
    """What a run trains, read from its config: the main env, its step budget, an optional
    warm-up stage (its own step count), the observation wrapper and normalisation, how rollouts
    are sampled, the policy and the algorithm's hyperparameters."""

    env_id: str
    env_kwargs: dict
    timesteps: int | None  # n_timesteps: the run's env steps, warm-up included
    warmup: dict | None
    wrapper: str | None
    normalize: dict | None
    sampling: dict | None  # train/sampling.py's WorkerPool: envs_per_worker, overlap (PPO)
    policy: str
    hyperparameters: dict
    after: dict  # warmup.after: the hyperparameters that change once the main env takes over
    horizon_terminal: bool = False  # the end at the formula's horizon is terminal (no bootstrap)
    lagrangian: dict | None = None  # PPO-Lagrangian: cost_limit, multiplier_lr, multiplier_init (LagrangeMultiplier)

    @classmethod
    def from_config(cls, cfg: dict) -> Plan:
        cfg = dict(cfg)
        timesteps = check_int("n_timesteps", cfg.pop("n_timesteps", None), low=1, allow_none=True)
        warmup = cfg.pop("warmup", None)
        if warmup is not None:
            if "fraction" in warmup:
                raise ValueError("warmup.fraction: a warm-up is given in env steps now; use warmup.timesteps")
            check_int("warmup.timesteps", warmup.get("timesteps"), low=1)
        sampling = cfg.pop("sampling", None)
        if sampling is not None:
            unknown = set(sampling) - {"envs_per_worker", "overlap"}
            if unknown:
                raise ValueError(f"sampling: unknown keys {sorted(unknown)} (envs_per_worker, overlap)")
            check_int("sampling.envs_per_worker", sampling.get("envs_per_worker", 1), low=1)
            if not isinstance(sampling.get("overlap", False), bool):
                raise ValueError(f"sampling.overlap must be true or false, got {sampling['overlap']!r}")
        after = dict((warmup or {}).get("after") or {})
        for key, value in after.items():
            if key != "learning_rate":
                raise ValueError(f"warmup.after: only learning_rate can change after the warm-up, got {key!r}")
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0):
                raise ValueError(f"warmup.after.learning_rate must be a positive number, got {value!r}")
        lagrangian = cfg.pop("lagrangian", None)
        if lagrangian is not None:
            lagrangian = {"cost_limit": 0.0, "multiplier_lr": 0.01, "multiplier_init": 0.0, **lagrangian}
            unknown = set(lagrangian) - {"cost_limit", "multiplier_lr", "multiplier_init"}
            if unknown:
                raise ValueError(f"lagrangian: unknown keys {sorted(unknown)} (cost_limit, multiplier_lr, "
                                 "multiplier_init)")
            check_number("lagrangian.cost_limit", lagrangian["cost_limit"], low=0.0)
            check_number("lagrangian.multiplier_lr", lagrangian["multiplier_lr"], low=0.0, low_open=True)
            check_number("lagrangian.multiplier_init", lagrangian["multiplier_init"], low=0.0)
        horizon_terminal = cfg.pop("horizon_terminal", False)
        if not isinstance(horizon_terminal, bool):
            raise ValueError(f"horizon_terminal must be true or false, got {horizon_terminal!r}")
        return cls(env_id=cfg.pop("env_id"), env_kwargs=cfg.pop("env_kwargs", None) or {}, timesteps=timesteps,
                   warmup=warmup, wrapper=cfg.pop("wrapper", None), normalize=cfg.pop("normalize", None),
                   sampling=sampling, policy=cfg.pop("policy", "MlpPolicy"), hyperparameters=cfg, after=after,
                   horizon_terminal=horizon_terminal, lagrangian=lagrangian)



class Run:
    """One training run, the experiment object of the SB3 leaders: :meth:`from_args` (the run's
    settings resolved and its config validated), :meth:`build` (envs, model, callbacks),
    :meth:`warm_up` (the curriculum's first stage, when the config has one), :meth:`train_main`,
    :meth:`save` (model, normalisation, run.json; checkpoints are saved on the way) and
    :meth:`train` (all of them in order). ``--resume`` continues a saved run from its latest save."""

    @classmethod
    def from_args(cls, args) -> Run:
        """The run of parsed arguments (:func:`parse_args`): resolved (:func:`resolve`), its plan
        read from the hyperparameter file; a ValueError names a bad setting."""
        args = resolve(args)
        return cls(args, Plan.from_config(load_config(args.algo, args.task, args.config)))

    def __init__(self, args, plan: Plan):
        self.args, self.plan = args, plan
        self.out = Path(args.out or f"runs/{args.algo}_{args.task}_s{args.seed}")
        self.out.mkdir(parents=True, exist_ok=True)
        self.previous = json.loads((self.out / "run.json").read_text()) if args.resume else {}
        if plan.warmup is not None and args.resume:
            raise ValueError("--resume: a run with a warm-up stage resumes on its main env only; drop 'warmup'")
        if getattr(args, "physics_hz", None) is not None:  # the rate of both stages, recorded in env_kwargs
            plan.env_kwargs = {**plan.env_kwargs, "physics_hz": args.physics_hz}
            if plan.warmup is not None:
                plan.warmup = {**plan.warmup, "env_kwargs": {**(plan.warmup.get("env_kwargs") or {}),
                                                             "physics_hz": args.physics_hz}}
        if plan.sampling is not None and args.algo != "ppo":
            raise ValueError(f"sampling: the worker pool collects PPO's rollouts; --algo {args.algo} has none")
        if args.timesteps is None:
            args.timesteps = plan.timesteps or DEFAULT_TIMESTEPS
        if plan.warmup is not None and plan.warmup["timesteps"] >= args.timesteps:
            raise ValueError(f"warmup.timesteps ({plan.warmup['timesteps']}) must be below the run's "
                             f"{args.timesteps} steps")
        self.budget = None  # the --max-minutes cap, once training starts
        self.flag: dict = {}
        self.resume_from = None
        self.eval_env = None
        self.eval_env_id: str | None = None  # the env periodic evaluation runs on (None: none)
        self.raw_step_us: float | None = None  # this machine's raw physics step, to scale wall times by
        self.t0 = time.perf_counter()

    # ------------------------------------------------------------------ build
    def make_venv(self, env_id: str, env_kwargs: dict, *, stats=None):
        """The training envs of one stage, normalised (with ``stats``' running statistics when
        given: the policy's inputs keep their scale across stages)."""
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

        args = self.args
        fns = [make_env_fn(env_id, env_kwargs, self.plan.wrapper, self.plan.horizon_terminal)
               for _ in range(args.n_envs)]
        if self.plan.sampling is not None:
            k = self.plan.sampling.get("envs_per_worker", 1)
            if args.n_envs % k:
                raise ValueError(f"--n-envs {args.n_envs} is not a multiple of sampling.envs_per_worker {k}")
            venv = WorkerPool(fns, envs_per_worker=k)
        elif args.n_envs > 1:
            venv = SubprocVecEnv(fns, start_method="fork")
        else:
            venv = DummyVecEnv(fns)
        venv.seed(args.seed + (self.previous.get("timesteps", 0) if args.resume else 0))
        if self.plan.normalize and not args.resume:
            venv = VecNormalize(venv, gamma=self.plan.hyperparameters.get("gamma", 0.99), **self.plan.normalize)
            if stats is not None:
                venv.obs_rms, venv.ret_rms = stats.obs_rms, stats.ret_rms
        return venv

    def make_eval_callback(self):
        """Periodic evaluation on the main env (also during a warm-up: the best model is chosen
        on the task the run is for), on separate seeds, with the training statistics."""
        from stable_baselines3.common.callbacks import EvalCallback
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        args, plan = self.args, self.plan
        env = DummyVecEnv([make_env_fn(plan.env_id, plan.env_kwargs, plan.wrapper)])
        env.seed(args.seed + 1000)  # separate seeds (held-out evaluation uses task seeds >= 10000)
        if plan.normalize:
            env = VecNormalize(env, training=False, norm_reward=False,
                               **{k: v for k, v in plan.normalize.items() if k != "norm_reward"})
        self.eval_env = env
        self.eval_env_id = plan.env_id
        return EvalCallback(env, n_eval_episodes=args.eval_episodes, eval_freq=max(args.eval_freq // args.n_envs, 1),
                            log_path=str(self.out / "eval"), best_model_save_path=str(self.out / "eval"),
                            deterministic=True, verbose=0)

    def build(self) -> None:
        from stable_baselines3.common.callbacks import CheckpointCallback
        from stable_baselines3.common.vec_env import VecNormalize

        args, plan = self.args, self.plan
        WallClockBudget, StopOnSignal, CheckpointClock = _callback_classes()
        self.WallClockBudget, self.CheckpointClock = WallClockBudget, CheckpointClock
        stage = plan.warmup or {"env_id": plan.env_id, "env_kwargs": plan.env_kwargs}
        self.venv = self.make_venv(stage["env_id"], stage.get("env_kwargs") or {})
        if args.resume:
            model_path, norm_path, resume_steps = _latest_checkpoint(self.out)
            self.resume_from = {"model": str(model_path), "timesteps": resume_steps}
            if plan.normalize:
                if norm_path is None:
                    raise FileNotFoundError(f"--resume: {model_path} has no saved VecNormalize statistics")
                self.venv = VecNormalize.load(str(norm_path), self.venv)
                self.venv.training = True
        every = max(args.checkpoint_freq // args.n_envs, 1)
        self.callbacks = [
            StopOnSignal(self.flag),
            CheckpointCallback(every, str(self.out / "checkpoints"), name_prefix="model",
                               save_vecnormalize=bool(plan.normalize)),
            CheckpointClock(every, self.out / "checkpoints" / "clock.csv", self.previous.get("wall_seconds", 0.0)),
        ]
        if args.eval_freq > 0:
            self.callbacks.append(self.make_eval_callback())
        self.multiplier = None
        if plan.lagrangian is not None:
            self.multiplier = _lagrange_multiplier_class()(self.out / "lagrangian.csv", **plan.lagrangian)
            self.callbacks.append(self.multiplier)
        algo = algo_class(args.algo)
        extra = {}
        if plan.sampling is not None:
            algo, extra = SegmentPPO, {"overlap": bool(plan.sampling.get("overlap", False))}
        if self.resume_from is not None:
            self.model = algo.load(self.resume_from["model"], env=self.venv, device="cpu")
            for key, value in extra.items():
                setattr(self.model, key, value)
            buffer = Path(self.resume_from["model"]).with_name("replay_buffer.pkl")
            if hasattr(self.model, "load_replay_buffer") and buffer.is_file():
                self.model.load_replay_buffer(str(buffer))
        else:
            self.model = algo(plan.policy, self.venv, seed=args.seed, verbose=0, device="cpu",
                              tensorboard_log=str(self.out / "tb") if args.tensorboard else None,
                              **extra, **plan.hyperparameters)
        self._share_statistics()
        if not args.resume:  # the settings, while it runs (a resume reads them from here)
            (self.out / "run.json").write_text(json.dumps({**self.record(0.0, None), "running": True}, indent=2))

    def _share_statistics(self) -> None:
        """The evaluation env normalises with the training env's running statistics."""
        if self.eval_env is not None and self.plan.normalize:
            self.eval_env.obs_rms = self.venv.obs_rms

    # ------------------------------------------------------------------ stages
    def _stage_callbacks(self) -> list:
        """The callbacks of a stage: the run's, plus the --max-minutes cap counted from the run's start."""
        if self.args.max_minutes is not None and self.budget is None:
            self.budget = self.WallClockBudget(self.args.max_minutes * 60.0, self.t0)
        return self.callbacks + ([self.budget] if self.budget is not None else [])

    def stopped(self) -> bool:
        return self.flag.get("signal") is not None or (self.budget is not None and self.budget.fired)

    def warm_up(self) -> None:
        """The curriculum's first stage, ``warmup.timesteps`` env steps on the warm-up env (the
        switch is at that step count, whatever the wall clock says); then the main env takes over
        with the same model and normalisation, at ``warmup.after``'s learning rate."""
        from stable_baselines3.common.utils import get_schedule_fn

        args, plan = self.args, self.plan
        self.model.learn(total_timesteps=int(plan.warmup["timesteps"]), callback=self._stage_callbacks(),
                         progress_bar=not args.no_progress, reset_num_timesteps=True)
        (self.out / "warmup.json").write_text(json.dumps(
            {"env_id": plan.warmup["env_id"], "env_kwargs": plan.warmup.get("env_kwargs") or {},
             "timesteps": int(self.model.num_timesteps), "wall_seconds": time.perf_counter() - self.t0,
             "evaluation_env_id": self.eval_env_id}, indent=2))
        if self.stopped():  # the cap or a signal ended the run in its warm-up: it is saved as it is
            return
        stats = self.venv if plan.normalize else None
        self.venv.close()
        self.venv = self.make_venv(plan.env_id, plan.env_kwargs, stats=stats)
        self.model.set_env(self.venv)
        self._share_statistics()
        if "learning_rate" in plan.after:  # fine-tune on the main env at its own step size
            self.model.learning_rate = float(plan.after["learning_rate"])
            self.model.lr_schedule = get_schedule_fn(self.model.learning_rate)
        for c in self.callbacks:  # the clock goes on counting from the start of the run
            if isinstance(c, self.CheckpointClock):
                c.offset += time.perf_counter() - self.t0

    def train_main(self) -> None:
        args = self.args
        remaining = max(args.timesteps - self.model.num_timesteps, 0)
        if remaining and not self.stopped():
            self.model.learn(total_timesteps=remaining, callback=self._stage_callbacks(),
                             progress_bar=not args.no_progress,
                             reset_num_timesteps=self.resume_from is None and self.plan.warmup is None)

    def record(self, wall: float, interrupted) -> dict:
        args, plan = self.args, self.plan
        total_wall = wall + self.previous.get("wall_seconds", 0.0)
        steps = int(self.model.num_timesteps)
        return {
            "algo": args.algo, "task": args.task, "env_id": plan.env_id, "env_kwargs": plan.env_kwargs,
            "wrapper": plan.wrapper, "warmup": plan.warmup, "horizon_terminal": plan.horizon_terminal,
            "config_file": args.config,
            "timesteps": steps, "timesteps_asked": args.timesteps, "n_envs": args.n_envs, "seed": args.seed,
            "wall_seconds": total_wall, "steps_per_second": steps / total_wall if total_wall > 0 else 0.0,
            "raw_step_us": self.raw_step_us,
            "hyperparameters": plan.hyperparameters, "normalize": plan.normalize, "sampling": plan.sampling,
            "evaluation_env_id": self.eval_env_id, "lagrangian": plan.lagrangian,
            "lagrange_multiplier": None if self.multiplier is None else self.multiplier.value,
            "interrupted_by": interrupted,
            "stopped_by_max_minutes": bool(self.budget is not None and self.budget.fired),
            "steps_missing": max(args.timesteps - steps, 0),
            "resumed_from": self.previous.get("resumed_from", []) + ([self.resume_from] if self.resume_from else []),
            "command": " ".join(["python", "train/train_leader.py", *sys.argv[1:]]),
        }

    def train(self) -> dict:
        """Every stage in order, with this machine's raw physics step recorded; SIGINT or SIGTERM
        ends training at the next step and the run is saved as it stands."""
        import torch

        torch.set_num_threads(1)
        from .speed import raw_step_us

        self.raw_step_us = raw_step_us()
        self.build()
        self.t0 = time.perf_counter()  # the run's clock starts with its training

        def on_signal(signum, _frame):
            self.flag["signal"] = signal.Signals(signum).name

        handlers = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            if self.plan.warmup is not None:
                self.warm_up()
            self.train_main()
        finally:
            for sig, old in handlers.items():
                signal.signal(sig, old)
        return self.save()

    def save(self) -> dict:
        wall = time.perf_counter() - self.t0
        self.model.save(self.out / "model.zip")
        if hasattr(self.model, "save_replay_buffer") and self.flag.get("signal"):
            self.model.save_replay_buffer(str(self.out / "replay_buffer.pkl"))  # an interrupted off-policy run resumes
        if self.plan.normalize:
            self.venv.save(str(self.out / "vecnormalize.pkl"))
        run = self.record(wall, self.flag.get("signal"))
        (self.out / "run.json").write_text(json.dumps(run, indent=2))
        self.venv.close()
        if self.eval_env is not None:
            self.eval_env.close()
        return run


def train(args) -> dict:
    """Build, warm up (if the config has a warm-up stage), train on the main env, save:
    :meth:`Run.train` of :meth:`Run.from_args`."""
    return Run.from_args(args).train()


def main(argv=None) -> int:
    parser = build_parser()
    try:
        experiment = Run.from_args(parser.parse_args(argv))
    except ValueError as exc:
        parser.error(str(exc))
    run = experiment.train()
    print(json.dumps({k: run[k] for k in ("algo", "env_id", "timesteps", "wall_seconds", "steps_per_second",
                                          "raw_step_us")}, indent=2))
    if run["stopped_by_max_minutes"]:
        print(f"--max-minutes stopped the run at {run['timesteps']} of {run['timesteps_asked']} steps: "
              f"{run['steps_missing']} steps missing", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

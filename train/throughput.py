"""How busy training keeps the cores: PPO's env steps per second with the committed reach config
against what the environment alone runs, measured in one process run.

    python train/throughput.py            # both samplers, one JSON object
    python -m coopenv.bench --only sb3_training_efficiency

``sb3_training_efficiency`` = PPO's env steps/s with ``train/configs/ppo_reach.yml`` (its worker
pool, 2 workers) over twice the single-process ``leader_env_steps_per_s`` (CoopManip-v0, zero
actions), that rate taken as the mean of a measurement just before and one just after the
training, so that drift in the machine's speed cancels. ``sb3_training_efficiency_subproc`` is
the same with SB3's lock-step SubprocVecEnv (the config's ``sampling`` removed): the sampler the
runs used before the pool.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

if __package__:
    from .common import load_config
else:
    from common import load_config


def _ppo_steps_per_s(sampling: bool, steps: int, n_envs: int = 2) -> float:
    """Env steps/s of PPO's learn() with the committed reach config, after one rollout of warm-up
    (worker start, compiled kernels' cache)."""
    if __package__:
        from .train_leader import Plan, Run, parse_args
    else:
        from train_leader import Plan, Run, parse_args

    cfg = dict(load_config("ppo", "reach"))
    if not sampling:
        cfg.pop("sampling", None)
    plan = Plan.from_config(cfg)
    with tempfile.TemporaryDirectory() as out:
        args = parse_args(["--task", "reach", "--n-envs", str(n_envs), "--out", out, "--eval-freq", "0",
                           "--no-progress", "--seed", "0"])
        run = Run(args, plan)
        run.build()
        try:
            rollout = plan.hyperparameters["n_steps"] * n_envs
            run.model.learn(rollout)
            t = time.perf_counter()
            run.model.learn(steps, reset_num_timesteps=False)
            wall = time.perf_counter() - t
            done = run.model.num_timesteps - rollout
        finally:
            run.venv.close()
    return done / wall


def training_efficiency(steps: int = 8192) -> dict:
    """Both samplers' efficiency (see the module's docstring) and the rates behind them."""
    import torch

    from coopenv.bench import leader_env_steps_per_s

    torch.set_num_threads(1)
    before = leader_env_steps_per_s()
    pool = _ppo_steps_per_s(True, steps)
    subproc = _ppo_steps_per_s(False, steps)
    after = leader_env_steps_per_s()
    single = 0.5 * (before + after)
    return {
        "sb3_training_efficiency": pool / (2.0 * single),
        "sb3_training_efficiency_subproc": subproc / (2.0 * single),
        "sb3_training_steps_per_s": pool,
        "sb3_training_steps_per_s_subproc": subproc,
        "sb3_single_env_steps_per_s": single,
    }


def main() -> int:
    print(json.dumps(training_efficiency(), indent=2))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    sys.exit(main())

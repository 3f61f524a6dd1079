"""How busy training keeps the cores: PPO's env steps per second with the committed reach config
against what the environment alone runs, measured in one process run.

    python train/throughput.py            # both samplers, one JSON object
    python train/throughput.py --breakdown   # where the pool's time goes while PPO trains
    python train/throughput.py --contention  # what two env processes side by side cost each other
    python train/throughput.py --steps 32768  # a longer measured window (less noise a call)
    python -m coopenv.bench --only sb3_training_efficiency

``sb3_training_efficiency`` = PPO's env steps/s with ``train/configs/ppo_reach.yml`` (its worker
pool, 2 workers) over twice the single-process ``leader_env_steps_per_s`` (CoopManip-v0, zero
actions), that rate taken as the mean of a measurement just before and one just after the
training, so that drift in the machine's speed cancels. ``sb3_training_efficiency_subproc`` is
the same with SB3's lock-step SubprocVecEnv (the config's ``sampling`` removed): the sampler the
runs used before the pool.

``--breakdown``: the same PPO training with the pool, each worker's segments timed (the fraction
of the wall time a worker spends collecting, the rest is waiting for the learner's next request)
and the learner process's CPU (PPO's update and filling SB3's buffer).

``--contention``: the machine's own ceiling for the key, with no learner and no sampler: the
single-process rate of two processes running side by side, over the same rate alone (alone and
together in turn, starting and ending alone; the alone runs averaged). Two processes that shared nothing would
give 1.0; what a machine gives below it (shared caches, memory bandwidth, a hypervisor's
scheduling of its virtual cores) no training loop can win back.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from .common import load_config


def _ppo_steps_per_s(sampling: bool, steps: int, n_envs: int = 2, timing: dict | None = None) -> float:
    """Env steps/s of PPO's learn() with the committed reach config, after one rollout of warm-up
    (worker start, compiled kernels' cache). ``timing``, if given, gets the measured window's
    start and end (``time.time()``) and the learner process's CPU seconds in it."""
    from .train_leader import Plan, Run, parse_args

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
            t, start, cpu = time.perf_counter(), time.time(), time.process_time()
            run.model.learn(steps, reset_num_timesteps=False)
            wall = time.perf_counter() - t
            if timing is not None:
                timing.update(start=start, end=time.time(), learner_cpu=time.process_time() - cpu)
            done = run.model.num_timesteps - rollout
        finally:
            run.venv.close()
    return done / wall


def training_efficiency(steps: int = 8192) -> dict:
    """Both samplers' efficiency (see the module's docstring) and the rates behind them, ``steps``
    env steps of PPO each."""
    import torch

    from .speed import leader_env_steps_per_s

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


def pool_breakdown(steps: int = 16384) -> dict:
    """PPO on the worker pool with each worker's segments timed: ``worker_busy`` (per worker, the
    fraction of the measured wall time spent inside a segment), ``learner_cores`` (the learner
    process's CPU over the wall time) and the env steps/s."""
    import os
    import shutil

    import torch

    from . import sampling

    torch.set_num_threads(1)
    log = Path(tempfile.mkdtemp()) / "segments.jsonl"
    collect = sampling._Segments.collect

    def timed(self, *args, **kwargs):  # runs in the forked workers
        t0 = time.time()
        out = collect(self, *args, **kwargs)
        with open(log, "a") as fh:
            fh.write(json.dumps({"pid": os.getpid(), "t0": t0, "t1": time.time()}) + "\n")
        return out

    sampling._Segments.collect = timed
    timing: dict = {}
    try:
        rate = _ppo_steps_per_s(True, steps, timing=timing)
    finally:
        sampling._Segments.collect = collect
    start, end = timing["start"], timing["end"]
    busy: dict[int, float] = {}
    for line in log.read_text().splitlines():
        seg = json.loads(line)
        overlap = min(seg["t1"], end) - max(seg["t0"], start)
        busy[seg["pid"]] = busy.get(seg["pid"], 0.0) + max(overlap, 0.0)
    shutil.rmtree(log.parent, ignore_errors=True)
    wall = end - start
    return {"sb3_training_steps_per_s": rate, "worker_busy": [round(b / wall, 3) for b in busy.values()],
            "learner_cores": timing["learner_cpu"] / wall}


def _side_by_side_rate(steps: int, conn) -> None:  # a forked process's single-env rate
    from .speed import leader_env_steps_per_s

    conn.send(leader_env_steps_per_s(steps))
    conn.close()


def contention(steps: int = 1200, repeats: int = 2) -> dict:
    """``single_env_steps_per_s`` alone (the mean of the ``repeats + 1`` runs around the others),
    ``side_by_side_steps_per_s`` (each of two processes' rate, run at once, ``repeats`` times) and
    ``contention_ceiling``, the mean of the second over the first."""
    import multiprocessing as mp

    from .speed import leader_env_steps_per_s

    ctx = mp.get_context("fork")
    alone, together = [leader_env_steps_per_s(steps)], []
    for _ in range(repeats):
        pipes = [ctx.Pipe(duplex=False) for _ in range(2)]
        procs = [ctx.Process(target=_side_by_side_rate, args=(steps, send)) for _, send in pipes]
        for p in procs:
            p.start()
        together += [recv.recv() for recv, _ in pipes]
        for p in procs:
            p.join()
        alone.append(leader_env_steps_per_s(steps))
    single, pair = sum(alone) / len(alone), sum(together) / len(together)
    return {"single_env_steps_per_s": single, "side_by_side_steps_per_s": together,
            "contention_ceiling": pair / single}


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    what = ap.add_mutually_exclusive_group()
    what.add_argument("--breakdown", action="store_true", help="where the pool's time goes (see above)")
    what.add_argument("--contention", action="store_true", help="two env processes side by side (see above)")
    ap.add_argument("--steps", type=int, default=None,
                    help="PPO's measured env steps (default 8192, the bench key's; --breakdown 16384)")
    args = ap.parse_args(argv)
    if args.steps is not None and args.contention:
        ap.error("--steps: the training measurements' window; --contention runs the single env only")
    if args.steps is not None and (args.steps < 1024 or args.steps % 1024):
        ap.error(f"--steps: a positive multiple of a rollout (1024 env steps), got {args.steps}")
    window = {} if args.steps is None else {"steps": args.steps}
    if args.breakdown:
        out = pool_breakdown(**window)
    elif args.contention:
        out = contention()
    else:
        out = training_efficiency(**window)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Helpers shared by the training and evaluation scripts: configs, environments, loading."""

from __future__ import annotations

import multiprocessing
from pathlib import Path

import gymnasium as gym

import coopenv  # noqa: F401  (registers the environments)
from coopenv.envs.learned import ALGOS, algo_class, leader_from_files, load_leader  # noqa: F401  (re-exported)
from coopenv.registration import FAMILY_ENV_IDS

from .configs import CONFIG_DIR, read_config
from .jobs import map_jobs, one_thread  # noqa: F401  (re-exported)

TASK_ENV_IDS = FAMILY_ENV_IDS  # task family -> the variant that runs it


def load_config(algo: str, task: str, path: str | None = None) -> dict:
    """The hyperparameters for (algo, task): the packaged {algo}_{task}.yml (train/configs/), or ``path``."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    file = Path(path) if path else CONFIG_DIR / f"{algo}_{task}.yml"
    cfg = read_config(file, "env_id", f" (tasks with configs: {sorted(TASK_ENV_IDS)})")
    wrapper = cfg.get("wrapper")
    if wrapper is not None:
        from coopenv.envs.wrappers import WRAPPERS

        if wrapper not in WRAPPERS:
            raise ValueError(f"{file}: wrapper must be one of {sorted(WRAPPERS)}, got {wrapper!r}")
    return cfg


def append_clock(path: Path, timesteps: int, wall_seconds: float) -> None:
    """A row of a run's ``checkpoints/clock.csv`` (timesteps, wall seconds at that checkpoint; the
    header written first), which train/curves.py reads to draw a curve against wall-clock time."""
    path.parent.mkdir(parents=True, exist_ok=True)
    new = not path.is_file()
    with open(path, "a") as fh:
        if new:
            fh.write("timesteps,wall_seconds\n")
        fh.write(f"{timesteps},{wall_seconds:.3f}\n")


def make_env_fn(env_id: str, env_kwargs: dict | None = None, wrapper: str | None = None,
                horizon_terminal: bool = False):
    """A factory of Monitor-wrapped envs (SubprocVecEnv takes factories), with an optional
    observation wrapper from :data:`coopenv.envs.wrappers.WRAPPERS` and, with
    ``horizon_terminal``, :class:`~coopenv.envs.wrappers.HorizonIsTerminal`."""

    def make():
        import signal

        from stable_baselines3.common.monitor import Monitor

        if multiprocessing.parent_process() is not None:
            # a SubprocVecEnv worker: Ctrl-C is the trainer's to handle (it saves, then closes us)
            signal.signal(signal.SIGINT, signal.SIG_IGN)

        env = gym.make(env_id, **(env_kwargs or {}))
        if wrapper:
            from coopenv.envs.wrappers import WRAPPERS

            env = WRAPPERS[wrapper](env)
        if horizon_terminal:
            from coopenv.envs.wrappers import HorizonIsTerminal

            env = HorizonIsTerminal(env)
        return Monitor(env)

    return make


def report_table(rows: list[dict], cols: list[str], out: Path, width: int = 14) -> None:
    """Print ``rows`` as a table of ``cols`` and write every field of them to ``out``/results.csv
    (lists as JSON)."""
    import csv
    import json

    print()
    print(" | ".join(f"{c:>{width}s}" for c in cols))
    for r in rows:
        print(" | ".join(f"{r[c]:>{width}.4f}" if isinstance(r[c], float) else f"{str(r[c]):>{width}s}" for c in cols))
    fields = list(rows[0].keys()) + [k for r in rows[1:] for k in r if k not in rows[0]]
    with open(Path(out) / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(fields)))
        w.writeheader()
        for r in rows:
            w.writerow({k: (json.dumps(v) if isinstance(v, list) else v) for k, v in r.items()})


map_episodes = map_jobs  # the name the scripts import

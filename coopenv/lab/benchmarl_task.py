"""coopenv's team tasks for BenchMARL (and TorchRL), shipped with the package.

TorchRL's :class:`~torchrl.envs.libs.pettingzoo.PettingZooWrapper` takes the ParallelEnv as it
comes (numeric infos, the same keys at reset and at every step: :mod:`coopenv.envs.info`). Its
default group map puts the agents in one group per name prefix: ``follower`` (N_f x 28) and
``leader`` (1 x 36), each with ``observation``, ``info`` and ``action``; with ``return_state``
the global ``state`` (:meth:`~coopenv.envs.CoopManipParallelEnv.state`) sits at the root, for
centralised critics. :func:`torchrl_env` builds it.

BenchMARL runs experiments on an enum of tasks; :class:`CoopManipTask` is one, its members the
team suites' tasks (``TEAM_REACH``: the ``team-reach`` suite's ParallelEnv; ``TEAM_SEQUENCE``:
the same on sequence tasks). Their configuration (:data:`TASK_CONFIGS`, overridden by
``get_task(config=...)``) is the ParallelEnv's keyword arguments plus ``max_steps``, the rollout
length BenchMARL evaluates with. Observations are float32 (``observation_dtype``), what
BenchMARL's networks take. ``baseline_roles=["leader"]`` runs the PPC leader inside, so the
followers are the only group (how ``train/benchmarl_mappo.py`` trains them).

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig
    from coopenv.lab.benchmarl_task import CoopManipTask

    task = CoopManipTask.TEAM_REACH.get_task()
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(), model_config=MlpConfig.get_from_yaml(),
               critic_model_config=MlpConfig.get_from_yaml(), seed=0,
               config=ExperimentConfig.get_from_yaml()).run()

:func:`export_policy` writes a trained experiment's deterministic actors to a folder with a
``policy.py`` whose ``follower`` / ``leader`` factories the benchmark takes
(``coopenv benchmark --suite team-reach --policy follower=RUN/policy.py:follower``).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any

from coopenv.extras import require

require("benchmarl", purpose="BenchMARL tasks")

from benchmarl.environments.common import Task  # noqa: E402
from benchmarl.environments.pettingzoo.common import PettingZooClass  # noqa: E402

__all__ = ["TASK_CONFIGS", "CoopManipTask", "CoopManipTaskClass", "torchrl_env", "export_policy", "train_mappo", "main"]

#: each task's default configuration: the ParallelEnv's keywords (the team suite's) and
#: ``max_steps``, the longest episode of the task's suite in env steps (reach tasks: at most 30 s
#: of task at 20 Hz, then 20 s of release when a release phase is configured)
TASK_CONFIGS: dict[str, dict[str, Any]] = {
    "team_reach": {"task": "reach", "n_followers": 2, "leader_start_delay": 0.6, "observation_dtype": "float32",
                   "baseline_roles": [], "max_steps": 600},
    "team_sequence": {"task": "sequence", "n_followers": 2, "leader_start_delay": 0.6,
                      "observation_dtype": "float32", "baseline_roles": [], "max_steps": 1000},
}


def torchrl_env(seed: int | None = None, device="cpu", **env_kwargs):
    """The ParallelEnv (``coopenv.parallel_env(**env_kwargs)``) in TorchRL's PettingZooWrapper,
    with the global state (``return_state=True``)."""
    require("torchrl", purpose="TorchRL's PettingZoo wrapper")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    import coopenv

    kwargs = dict(env_kwargs)
    if "baseline_roles" in kwargs:
        kwargs["baseline_roles"] = tuple(kwargs["baseline_roles"])
    return PettingZooWrapper(coopenv.parallel_env(**kwargs), return_state=True, seed=seed, device=device)


class CoopManipTaskClass(PettingZooClass):
    """A :class:`CoopManipTask`'s BenchMARL class: the ParallelEnv through :func:`torchrl_env`;
    continuous actions only; the global state for centralised critics; the specs as TorchRL's
    PettingZoo wrapper groups them (PettingZooClass's readers)."""

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None, device):
        if not continuous_actions:
            raise ValueError("continuous_actions: coopenv's agents act with wrenches (continuous); got False")
        config = copy.deepcopy(self.config)
        config.pop("max_steps", None)
        return lambda: torchrl_env(seed=seed, device=device, **config)

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_state(self) -> bool:
        return True

    def has_render(self, env) -> bool:
        return False

    def max_steps(self, env) -> int:
        return int(self.config["max_steps"])

    @staticmethod
    def env_name() -> str:
        return "coopenv"


class CoopManipTask(Task):
    """coopenv's team tasks (:data:`TASK_CONFIGS`): ``get_task()`` with the defaults,
    ``get_task(config={...})`` with the fields given replacing them."""

    TEAM_REACH = None
    TEAM_SEQUENCE = None

    @staticmethod
    def associated_class():
        return CoopManipTaskClass

    def get_task(self, config: dict[str, Any] | None = None) -> CoopManipTaskClass:
        merged = {**copy.deepcopy(TASK_CONFIGS[self.name.lower()]), **(config or {})}
        return CoopManipTaskClass(name=self.name, config=merged)


_POLICY_PY = '''"""Factories for coopenv's benchmark (a team suite's --policy ROLE=policy.py:ROLE): the
deterministic actors of a BenchMARL run, written by coopenv.lab.benchmarl_task.export_policy."""

from pathlib import Path

from coopenv.lab.benchmarl_task import load_role_policy

HERE = Path(__file__).resolve().parent


def follower(penv):
    return load_role_policy(HERE, "follower", penv)


def leader(penv):
    return load_role_policy(HERE, "leader", penv)
'''


def export_policy(experiment, folder) -> Path:
    """Write ``experiment``'s actors (one per group, deterministic: the action distribution's
    mode) to ``folder``: ``actor_GROUP.pt`` and the factories' ``policy.py``."""
    import torch

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for group, actor in experiment.group_policies.items():
        torch.save({"actor": actor, "n_agents": len(experiment.group_map[group])}, folder / f"actor_{group}.pt")
    (folder / "policy.py").write_text(_POLICY_PY)
    return folder


def load_role_policy(folder, group: str, penv):
    """The callable (one agent's observation -> its action) of the actor ``actor_GROUP.pt`` in
    ``folder``, for the agents of ``penv`` in that group. The actor shares its parameters across
    the group's agents and reads each agent's own observation (MAPPO's decentralised actor), so
    one observation is answered by feeding it in every agent's row and reading the first."""
    import numpy as np
    import torch
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    path = Path(folder) / f"actor_{group}.pt"
    if not path.is_file():
        raise ValueError(f"--policy: {path} does not exist (the run learned no {group!r} group)")
    saved = torch.load(path, weights_only=False)
    actor, n_agents = saved["actor"], int(saved["n_agents"])

    def act(obs) -> np.ndarray:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32)).expand(1, n_agents, -1)
        td = TensorDict({(group, "observation"): x}, batch_size=[1])
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            out = actor(td)
        return out[(group, "action")][0, 0].numpy().astype(np.float64)

    return act


def train_mappo(out, task: str = "team_reach", frames: int = 200_000, seed: int = 0, envs: int = 4,
                frames_per_batch: int = 4000, minibatch_size: int = 400, minibatch_iters: int = 10,
                lr: float = 3e-4, config: dict | None = None):
    """BenchMARL's MAPPO (a centralised critic on the global state, decentralised actors sharing
    parameters) on ``task`` (a :class:`CoopManipTask` member's name, lower case) for ``frames``
    env steps; the run's actors exported to ``out/policy`` (:func:`export_policy`), also when
    it is interrupted (Ctrl-C: the experiment's ``interrupted`` is then True). Returns the
    experiment. ``config``: task fields replacing :data:`TASK_CONFIGS`'s."""
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    experiment_config = ExperimentConfig.get_from_yaml()
    experiment_config.loggers = ["csv"]
    experiment_config.evaluation = False  # scored afterwards through the benchmark protocol
    experiment_config.render = False
    experiment_config.lr = lr
    experiment_config.max_n_frames = frames
    experiment_config.on_policy_collected_frames_per_batch = frames_per_batch
    experiment_config.on_policy_n_envs_per_worker = envs
    experiment_config.on_policy_minibatch_size = minibatch_size
    experiment_config.on_policy_n_minibatch_iters = minibatch_iters
    experiment_config.save_folder = str(out)
    experiment_config.checkpoint_at_end = True
    members = {name.lower(): member for name, member in CoopManipTask.__members__.items()}
    if task not in members:
        raise ValueError(f"task must be one of {sorted(members)}, got {task!r}")
    experiment = Experiment(task=members[task].get_task(config=config),
                            algorithm_config=MappoConfig.get_from_yaml(), model_config=MlpConfig.get_from_yaml(),
                            critic_model_config=MlpConfig.get_from_yaml(), seed=seed, config=experiment_config)
    try:
        experiment.run()
    except KeyboardInterrupt:  # BenchMARL closes the experiment, then re-raises: keep what was learned
        experiment.interrupted = True
    export_policy(experiment, out / "policy")
    return experiment


def main(argv=None) -> int:
    """``coopenv train-mappo`` (``python train/benchmarl_mappo.py``): :func:`train_mappo`, the
    run's settings and wall time in ``OUT/run.json``."""
    ap = argparse.ArgumentParser(prog="coopenv train-mappo", description=main.__doc__)
    ap.add_argument("--out", required=True, help="the run's folder")
    ap.add_argument("--task", default="team_reach", help="a CoopManipTask member, lower case (default team_reach)")
    ap.add_argument("--frames", type=int, default=200_000, help="env steps to train for (default 200000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=4, help="envs per collector (default 4)")
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--followers-only", action="store_true",
                    help="the PPC leader runs inside (baseline_roles=['leader']): the followers are the one group")
    args = ap.parse_args(argv)
    config = {"baseline_roles": ["leader"]} if args.followers_only else None
    start = time.perf_counter()
    experiment = train_mappo(args.out, args.task, args.frames, args.seed, args.envs, lr=args.lr, config=config)
    wall = time.perf_counter() - start
    record = {"algorithm": "mappo (BenchMARL)", "task": args.task, "frames": args.frames,
              "frames_done": int(experiment.total_frames), "interrupted": getattr(experiment, "interrupted", False),
              "seed": args.seed, "envs": args.envs, "lr": args.lr, "config": config, "wall_seconds": wall,
              "command": "coopenv train-mappo " + " ".join(argv if argv is not None else sys.argv[1:])}
    (Path(args.out) / "run.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"MAPPO: {experiment.total_frames} frames in {wall:.0f} s; the actors in {args.out}/policy")
    return 0

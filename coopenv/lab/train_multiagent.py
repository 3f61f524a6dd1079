"""Multi-agent training on Ray RLlib: learned followers and/or leader through the ParallelEnv.

    python train/train_multiagent.py --roles follower --task reach --iterations 50 --out runs/ma_followers

RLlib's PPO on the new API stack over ``ParallelPettingZooEnv(coopenv.parallel_env(...))``, one
policy (RLModule) per role: ``follower`` (shared by every follower) and ``leader``, mapped by the
agent's name (RLlib's wrapper does not keep the agents' order). ``--roles`` says which roles learn;
the others are driven inside the env by the paper's controllers (``baseline_roles``), so "learned
followers + PPC leader" (``--roles follower``), "PPC followers + learned leader" (``--roles
leader``) and "both learned" (``--roles follower leader``) are one flag. Followers act through
residual wrenches added to the paper's law at every physics step (the env's default action mode) or,
with ``follower_action: damping`` in ``env_kwargs``, by scaling the law's damping (a variable impedance),
or, with ``follower_action: wrench``, by their raw wrench, no law inside; ``--init-followers DIR``
starts such followers from a clone of the paper's (:mod:`coopenv.lab.clone_followers`), which PPO can then
fine-tune after a critic warm-up (``rllib_reach_team_finetune.yml``).

Hyperparameters come from ``train/configs/rllib_{task}.yml`` (or ``--config``); besides PPOConfig's
sections it may hold ``observation_filter`` (RLlib's MeanStdFilter connector on every env runner:
each agent's observation standardised by running statistics, as SB3's VecNormalize does for the
single-agent leaders; the statistics travel in the checkpoint and :func:`load_policies` applies
them) and ``log_std_init`` (a state-independent log standard deviation of the Gaussian policy,
started at this value as SB3's ``log_std_init``: RLlib's default starts at 0, a standard deviation
of one full action unit; a number for every learning role, or a mapping ``{role: number}`` that
names each of them), ``role_training`` (``{role: {training key: value}}``: one role's module
trained with its own ``lr`` or other PPOConfig.training keys), ``frozen_roles`` (roles that act
with the policy ``--init-followers`` or ``--init-leader`` started them with, never trained) and
``critic_warmup`` (``{role: iterations}``: the first iterations in which that role's critic learns
while its actor is held, :class:`coopenv.lab.rllib_learners.CriticWarmupPPOTorchLearner`). ``--init-leader
CHECKPOINT`` starts the leader from a finished run's checkpoint (network and observation
statistics; it keeps its log std). Sampling scales
with ``--num-env-runners`` (Ray actors, one CPU each, on this machine or on a cluster given by
``--address``: start it with ``ray start --head`` and join machines with ``ray start --address``).
Writes into ``--out``: run.json (command, config, per-iteration progress), checkpoints/iter_N
and checkpoints/final, also after SIGINT or SIGTERM (at the end of the running iteration).
``Algorithm.from_checkpoint`` resumes one (``--resume``); :func:`load_policies` loads the policies alone.

``--validate-episodes M`` runs each saved checkpoint (and the final one) on M validation tasks,
training seeds from ``--validate-seed-start`` (9000, below the held-out 10000), each with the
evaluation's 20 s release, and keeps the best in checkpoints/best: the most episodes meeting every
target of the role set (:func:`coopenv.lab.evaluate_multiagent.validation_score`), ties to the higher
mean robustness. PPO with a constant step size can lose a task it had learned; the held-out
evaluation then reads checkpoints/best, chosen without a held-out seed. The validation runs in
``min(M, 2)`` fresh processes while the env runners wait, and counts in the run's wall time.
``--validate-run DIR --validate-episodes M`` does the same after the fact for a run trained
without it, over the checkpoints it saved.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from coopenv.cli import nonnegative_int, positive_int
from coopenv.envs.config import ROLES
from coopenv.stl import EVAL_SEED_START

from .configs import CONFIG_DIR
from .rllib_common import (
    ENV_NAME,
    env_config_for,
    load_config,
    make_env,
    observation_filter_clip,
    parallel_env_for,
    policy_for,
)
from .rllib_policies import (
    filter_statistics,
    load_policies,
    module_predictor,
    observation_filters,
    rl_module_dir,
    standardised,
)

__all__ = ["CONFIG_DIR", "ENV_NAME", "env_config_for", "load_config", "make_env", "observation_filter_clip",
           "parallel_env_for", "policy_for", "filter_statistics", "load_policies", "module_predictor",
           "observation_filters", "rl_module_dir", "standardised", "build_config", "main", "parse_args"]


def mean_std_filter(clip: float):
    """The env-to-module connector factory of ``observation_filter``: a MeanStdFilter per agent
    (:class:`coopenv.lab.rllib_connectors.PerAgentMeanStdFilter`: RLlib's, merging each agent's
    statistics on its own, so that agents of different observation sizes can share a run)."""
    def make(env, spaces, device):
        from .rllib_connectors import PerAgentMeanStdFilter

        return PerAgentMeanStdFilter(multi_agent=True, clip_by_value=clip)

    return make


def initial_log_stds(cfg: dict, roles) -> dict[str, float] | None:
    """``log_std_init`` of a hyperparameter dict for each learning role (None: RLlib's default).
    A number serves every role; a mapping ``{role: number}`` must name exactly the learning roles
    (a role it leaves out, or one that does not learn, is refused by name, as a non-number)."""
    value = cfg.get("log_std_init")
    if value is None:
        return None
    roles = sorted(set(roles))
    values = value if isinstance(value, dict) else dict.fromkeys(roles, value)
    if set(values) != set(roles):
        raise ValueError(f"log_std_init: a mapping must name the learning roles {roles}, got {sorted(values)}")
    for role, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v:
            raise ValueError(f"log_std_init must be a number (for role {role!r}), got {v!r}")
    return {role: float(v) for role, v in values.items()}


def set_log_std(algo, values: dict[str, float]) -> None:
    """Start each learning role's free log standard deviation at its value (``log_std_init``,
    :func:`initial_log_stds`) on the learner, then send the weights to the env runners."""
    def fill(learner):
        for role, value in values.items():
            learner.module[role].pi.log_std.data.fill_(value)

    algo.learner_group.foreach_learner(fill)
    algo.env_runner_group.sync_weights(from_worker_or_learner_group=algo.learner_group, inference_only=True)


def frozen_roles(cfg: dict, roles) -> list[str]:
    """``frozen_roles`` of a hyperparameter dict: learned roles whose policy acts as it was
    started (``--init-followers``) and is not trained (RLlib's ``policies_to_train`` leaves it
    out). A role that is not learned, or every learned role, is refused by name."""
    frozen = cfg.get("frozen_roles") or []
    if not isinstance(frozen, list) or any(r not in roles for r in frozen):
        raise ValueError(f"frozen_roles must list learned roles of {sorted(set(roles))}, got {frozen!r}")
    if set(frozen) >= set(roles):
        raise ValueError(f"frozen_roles {frozen}: no role left to train")
    return list(frozen)


def role_training(cfg: dict, roles) -> dict:
    """``role_training`` of a hyperparameter dict: ``{role: {PPOConfig.training key: value}}``
    that overrides ``training`` for that role's module alone (RLlib's per-module overrides: a
    cloned follower fine-tuned at a smaller ``lr`` than the leader learns at). A role that does
    not learn, or a key PPOConfig does not know, is refused by name."""
    from ray.rllib.algorithms.ppo import PPOConfig

    section = cfg.get("role_training") or {}
    if not isinstance(section, dict):
        raise ValueError(f"role_training must be a mapping {{role: {{key: value}}}}, got {section!r}")
    out = {}
    for role, keys in section.items():
        if role not in roles:
            raise ValueError(f"role_training: {role!r} is not a learning role ({sorted(set(roles))})")
        if not isinstance(keys, dict):
            raise ValueError(f"role_training.{role} must be a mapping of training keys, got {keys!r}")
        try:
            out[role] = PPOConfig.overrides(**keys)
        except (KeyError, AttributeError, TypeError) as exc:
            raise ValueError(f"role_training.{role}: {exc}") from None
    return out


def critic_warmup(cfg: dict, roles) -> dict[str, int]:
    """``critic_warmup`` of a hyperparameter dict: ``{role: iterations}``, the first training
    iterations in which that role's critic learns and its actor is held
    (:class:`coopenv.lab.rllib_learners.CriticWarmupPPOTorchLearner`): a policy started from a clone
    acts as the clone while its value function learns that policy's returns. A role that does not
    learn or is frozen, a count that is not a positive integer, a config whose actor and critic
    share layers (``model.vf_share_layers``), and an lr schedule (the role's ``role_training`` or
    the team's) with a point inside the first released iteration, which RLlib would apply an
    iteration late (:func:`iteration_lr`), are refused by name."""
    section = cfg.get("critic_warmup") or {}
    if not isinstance(section, dict):
        raise ValueError(f"critic_warmup must be a mapping {{role: iterations}}, got {section!r}")
    trained = set(roles) - set(frozen_roles(cfg, roles))
    for role, count in section.items():
        if role not in trained:
            raise ValueError(f"critic_warmup: {role!r} is not a trained role ({sorted(trained)})")
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"critic_warmup.{role} must be a positive number of iterations, got {count!r}")
    if section and cfg.get("model", {}).get("vf_share_layers", True):
        raise ValueError("critic_warmup holds the actor while the critic learns: it needs model.vf_share_layers "
                         f"false, got {cfg.get('model', {}).get('vf_share_layers', True)!r}")
    training = cfg.get("training", {})
    batch = training.get("train_batch_size_per_learner")
    for role, count in section.items():
        lr = (cfg.get("role_training") or {}).get(role, {}).get("lr", training.get("lr"))
        if batch is None or not isinstance(lr, (list, tuple)):
            continue
        start, end = count * batch, (count + 1) * batch
        late = [point for point in lr if start < point[0] <= end]
        if late:
            raise ValueError(
                f"critic_warmup.{role}: the lr schedule {lr!r} has a point at {late[0][0]} env steps, inside the "
                f"first released iteration ({start}-{end} env steps after {count} held iterations of {batch}): "
                f"RLlib's learner sets each update's lr from the env steps sampled before it, so that iteration "
                f"would update at {iteration_lr(lr, count + 1, batch):g}; put the point at {start} or before")
    return dict(section)


def iteration_lr(lr, iteration: int, batch: int) -> float:
    """The step size RLlib's PPO learner updates with in training iteration ``iteration``
    (counted from 1) under ``lr`` (a number, or a schedule ``[[env_steps, lr], ...]``, RLlib's
    piecewise-linear :class:`~ray.rllib.utils.schedules.scheduler.Scheduler`) with ``batch`` env
    steps an iteration: the schedule at the env steps sampled in the iterations *before* it, since
    the learner sets the next update's lr after each update
    (``Learner.after_gradient_based_update``)."""
    from ray.rllib.utils.schedules.scheduler import Scheduler

    if not isinstance(lr, (list, tuple)):
        return float(lr)
    return float(Scheduler(lr).update(timestep=(iteration - 1) * batch))


def actors_held(warmup: dict[str, int], iteration: int) -> list[str]:
    """The roles whose actor is held in training iteration ``iteration`` (counted from 1)."""
    return sorted(role for role, count in warmup.items() if iteration <= count)


#: the flag that starts each role's policy from elsewhere (:func:`init_role`)
INIT_FLAGS = {"follower": "--init-followers", "leader": "--init-leader"}


def init_role(algo, role: str, module_state: dict, stats: dict) -> None:
    """Start a role's policy from elsewhere: its RLModule state on the learner (sent on to the
    env runners), and its observation statistics ``{"mean", "std", "count"}`` in every env
    runner's observation filter, for each agent of the role, as if that filter had seen the data
    the policy was fitted or trained on (deltas zero, so merges do not count them again). The
    followers from a clone (``--init-followers``, :mod:`coopenv.lab.clone_followers`: its critic
    untrained), the leader from a finished run's checkpoint (``--init-leader``)."""
    from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter
    from ray.rllib.utils.filter import RunningStat

    def load(learner):
        learner.module[role].set_state(module_state)

    algo.learner_group.foreach_learner(load)
    algo.env_runner_group.sync_weights(from_worker_or_learner_group=algo.learner_group, inference_only=True)
    count = int(stats["count"])
    seeded = RunningStat(stats["mean"].shape)
    seeded.num_pushes = count  # the statistics themselves; their deltas (what a merge adds) zero
    seeded.mean_array[...] = stats["mean"]
    seeded.sum_sq_diff_array[...] = stats["std"] ** 2 * (count - 1)
    running = [seeded.to_state()]

    def seed_filter(env_runner):
        filters = [c for c in env_runner._env_to_module.connectors if isinstance(c, MeanStdFilter)]
        if not filters:
            raise ValueError(f"{INIT_FLAGS[role]}: the {role} policy acts on standardised observations; the config "
                             "needs observation_filter")
        for connector in filters:
            state = connector.get_state()
            for agent_id in state:
                if policy_for(agent_id) == role:
                    state[agent_id]["running_stats"] = running
            connector.set_state(state)

    algo.env_runner_group.foreach_env_runner(seed_filter, local_env_runner=True)


def checkpoint_role(checkpoint: str | Path, role: str) -> tuple[dict, dict]:
    """``(module_state, stats)`` of one role in an RLlib checkpoint of this script, as
    :func:`init_role` takes them (the filter's statistics of the role's agents pooled)."""
    import pickle

    path = rl_module_dir(checkpoint) / role / "module_state.pkl"
    if not path.is_file():
        raise ValueError(f"{INIT_FLAGS[role]}: no {role} module in checkpoint {str(checkpoint)!r}")
    stats = filter_statistics(checkpoint).get(role)
    if stats is None:
        raise ValueError(f"{INIT_FLAGS[role]}: checkpoint {str(checkpoint)!r} has no observation filter for the "
                         f"{role}")
    with open(path, "rb") as fh:
        return pickle.load(fh), stats


def check_role_start(start: tuple[dict, dict], role: str, penv) -> None:
    """A role's starting policy (``(module_state, stats)`` of :func:`checkpoint_role`) checked against
    the env the run trains on: the observation it standardises and the action its log std sizes;
    ValueError names the flag and the two sizes."""
    state, stats = start
    agent = f"{role}_0"
    size, actions = penv.observation_space(agent).shape[0], penv.action_space(agent).shape[0]
    seen, acted = {"leader": ("leader_wrapper", "leader_action"), "follower": ("follower_action",) * 2}[role]
    if stats["mean"].shape != (size,):
        raise ValueError(f"{INIT_FLAGS[role]}: the checkpoint's {role} observes {stats['mean'].shape[0]} entries, "
                         f"this config's {size} (its {seen} must match)")
    if "pi.log_std" in state and tuple(state["pi.log_std"].shape) != (actions,):
        raise ValueError(f"{INIT_FLAGS[role]}: the checkpoint's {role} acts with {state['pi.log_std'].shape[0]} "
                         f"entries, this config's {actions} (its {acted} must match)")


def build_config(args, cfg: dict):
    """The PPOConfig for these arguments and hyperparameters (new API stack)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    register_env(ENV_NAME, make_env)
    roles = list(dict.fromkeys(args.roles))
    env_config = env_config_for(args.task, args.n_followers, roles, cfg.get("env_kwargs"))
    sampling = dict(cfg.get("env_runners", {}))
    clip = observation_filter_clip(cfg)
    if clip is not None:
        sampling["env_to_module_connector"] = mean_std_filter(clip)
    model = dict(cfg.get("model", {}))
    if cfg.get("log_std_init") is not None:
        model["free_log_std"] = True  # one parameter per action dimension, as SB3's Gaussian
    learners = {"num_learners": 0}
    if critic_warmup(cfg, roles):
        from .rllib_learners import CriticWarmupPPOTorchLearner

        learners["learner_class"] = CriticWarmupPPOTorchLearner
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config=env_config)
        .env_runners(num_env_runners=args.num_env_runners, **sampling)
        .learners(**learners)
        .training(**cfg["training"])
        .multi_agent(policies=set(roles), policy_mapping_fn=policy_for,
                     policies_to_train=[r for r in roles if r not in frozen_roles(cfg, roles)],
                     algorithm_config_overrides_per_module=role_training(cfg, roles))
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(rl_module_specs={r: RLModuleSpec() for r in roles}),
            model_config=DefaultModelConfig(**model),
        )
        .debugging(seed=args.seed)
    )


def fresh_roles(roles, from_checkpoint) -> list[str]:
    """The learning roles whose log std ``log_std_init`` starts: all but those in
    ``from_checkpoint`` (the roles started from a trained run's checkpoint, which keep its log std;
    :meth:`TeamExperiment.checkpoint_started`)."""
    return [r for r in dict.fromkeys(roles) if r not in set(from_checkpoint)]


def is_clone_folder(folder: str | Path) -> bool:
    """Whether ``--init-followers`` names a clone (:mod:`coopenv.lab.clone_followers`'s folder) rather
    than a checkpoint of this script; ValueError for a folder that is neither."""
    from .clone_followers import MODULE_FILE, STATS_FILE

    if (Path(folder) / MODULE_FILE).is_file():
        return True
    if (rl_module_dir(folder) / "follower" / "module_state.pkl").is_file():
        return False
    raise ValueError(f"--init-followers: {str(folder)!r} is neither a clone ({MODULE_FILE} and {STATS_FILE}) nor a "
                     "checkpoint of this script with a follower module")


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser (:func:`parse_args`)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="reach", help="task family of the ParallelEnv (default reach)")
    ap.add_argument("--n-followers", type=positive_int, default=2)
    ap.add_argument("--roles", nargs="+", choices=ROLES, default=["follower"], help="roles that learn")
    ap.add_argument("--iterations", type=positive_int, default=50)
    ap.add_argument("--num-env-runners", type=nonnegative_int, default=1,
                    help="sampling actors (0: sample in the driver)")
    ap.add_argument("--address", default=None, help="an existing Ray cluster (default: start a local one)")
    ap.add_argument("--num-cpus", type=positive_int, default=None, help="CPUs of the local Ray instance")
    ap.add_argument("--max-minutes", type=float, default=None, help="stop after this wall time")
    ap.add_argument("--checkpoint-every", type=positive_int, default=10, help="iterations between checkpoints")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--config", default=None, help="hyperparameter file (default train/configs/rllib_{task}.yml)")
    ap.add_argument("--out", default=None, help="output folder (default runs/rllib_{task}_{roles})")
    ap.add_argument("--validate-episodes", type=nonnegative_int, default=0,
                    help="run each saved checkpoint on this many validation tasks and keep the best in "
                         "checkpoints/best (default 0: no validation)")
    ap.add_argument("--validate-seed-start", type=nonnegative_int, default=9_000,
                    help="first validation task seed (training seeds, below the held-out 10000)")
    ap.add_argument("--validate-run", metavar="DIR", default=None,
                    help="no training: validate the checkpoints a finished run saved in DIR at multiples of "
                         "--checkpoint-every (with --validate-episodes), and keep the best in DIR/checkpoints/best, "
                         "as the run would have")
    ap.add_argument("--init-followers", metavar="DIR", default=None,
                    help="start the follower policy from a clone of the paper's raw-wrench followers "
                         "(train/clone_followers.py's folder) or from a checkpoint of this script (a trained "
                         "follower run, e.g. to fine-tune it under perturbations): its network and observation "
                         "statistics")
    ap.add_argument("--init-leader", metavar="CHECKPOINT", default=None,
                    help="start the leader policy from a checkpoint of this script (its network and observation "
                         "statistics), e.g. a finished team run's checkpoints/best")
    ap.add_argument("--resume", metavar="DIR", default=None,
                    help="continue the run saved in DIR from its final checkpoint (its task, team, roles, seed and "
                         "hyperparameters; --iterations and --max-minutes count the whole run)")
    return ap


def parse_args(argv=None) -> argparse.Namespace:
    """The command line's arguments, parsed, with the flags that exclude each other refused (exit
    status 2); nothing is read or built (:meth:`TeamExperiment.from_args` does that)."""
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.validate_seed_start + args.validate_episodes > EVAL_SEED_START:
        ap.error(f"--validate-seed-start {args.validate_seed_start} with --validate-episodes {args.validate_episodes} "
                 f"reaches the held-out seeds (from {EVAL_SEED_START})")
    for flag, value, role, learns in (("--init-followers", args.init_followers, "follower", "the followers must "
                                       "learn (--roles follower ...)"),
                                      ("--init-leader", args.init_leader, "leader", "the leader must learn "
                                       "(--roles ... leader)")):
        if value is None:
            continue
        if args.resume is not None or args.validate_run is not None:
            ap.error(f"{flag} starts a new run: not with --resume or --validate-run")
        if role not in args.roles:
            ap.error(f"{flag}: {learns}")
    if args.validate_run is not None:
        if args.resume is not None:
            ap.error("--validate-run and --resume: give one")
        if not args.validate_episodes:
            ap.error("--validate-run: give --validate-episodes (how many validation tasks a checkpoint)")
    return args


class TeamExperiment:
    """One RLlib run of the ParallelEnv, the experiment object of :mod:`coopenv.lab.train_multiagent`.

    :meth:`from_args` resolves it before Ray starts (a resumed run's own settings, the
    hyperparameters read and checked, the env it trains on built once to check the starting
    policies against, the clone and the leader checkpoint loaded; a ValueError names what is
    wrong); :meth:`build` starts Ray and the algorithm (restored from the final checkpoint when it
    resumes, else new with its starting policies); :meth:`train` runs the iterations, saving and
    validating checkpoints on the way (:meth:`save`) and a final one at the end, after SIGINT or
    SIGTERM too; :meth:`close` stops the algorithm and Ray.
    """

    def __init__(self, args, cfg: dict, previous: dict | None = None, clone=None, leader_start=None):
        self.args, self.cfg, self.previous = args, cfg, previous
        self.clone, self.leader_start = clone, leader_start  # (module state, statistics) of each start
        self.out = Path(args.out or f"runs/rllib_{args.task}_{'_'.join(sorted(set(args.roles)))}")
        self.algo = None
        self.meta: dict = {}

    @classmethod
    def from_args(cls, args) -> TeamExperiment:
        """The experiment of parsed arguments (:func:`parse_args`), checked before any Ray call."""
        if args.validate_run is not None:
            if not (Path(args.validate_run) / "run.json").is_file():
                raise ValueError(f"--validate-run: no run.json in {args.validate_run!r}")
            return cls(args, {})
        previous = None
        if args.resume is not None:
            run_file = Path(args.resume) / "run.json"
            if not run_file.is_file() or not (Path(args.resume) / "checkpoints" / "final").is_dir():
                raise ValueError(f"--resume: no run.json and checkpoints/final in {args.resume!r}")
            previous = json.loads(run_file.read_text())
            for key in ("task", "n_followers", "roles", "seed"):
                setattr(args, key, previous[key])
            args.out = args.resume
        cfg = previous["hyperparameters"] if previous else load_config(args.task, args.config, args.roles)
        cls.check_config(args, cfg, previous)
        clone, leader_start = cls.starting_policies(args, cfg)
        return cls(args, cfg, previous, clone, leader_start)

    @staticmethod
    def check_config(args, cfg: dict, previous: dict | None) -> None:
        """Every section of the hyperparameters that names roles or values, checked for this role set."""
        observation_filter_clip(cfg)
        started = {"follower": args.init_followers, "leader": args.init_leader}
        unstarted = [r for r in frozen_roles(cfg, args.roles) if started[r] is None]
        if unstarted and args.resume is None:
            raise ValueError(f"frozen_roles {cfg['frozen_roles']}: a frozen role starts from "
                             f"{' or '.join(INIT_FLAGS[r] for r in unstarted)} (none for {unstarted})")
        initial_log_stds(cfg, fresh_roles(args.roles, TeamExperiment.checkpoint_started(args, previous)))
        role_training(cfg, args.roles)
        critic_warmup(cfg, args.roles)

    @staticmethod
    def starting_policies(args, cfg: dict):
        """``(clone, leader_start)``: the policies ``--init-followers`` and ``--init-leader`` name,
        loaded and checked against the observation and action sizes of the env the run trains on."""
        penv = parallel_env_for(env_config_for(args.task, args.n_followers, args.roles, cfg.get("env_kwargs")))
        penv.close()
        clone = leader_start = None
        if args.init_followers is not None and not is_clone_folder(args.init_followers):
            clone = checkpoint_role(Path(args.init_followers).resolve(), "follower")
            check_role_start(clone, "follower", penv)
        elif args.init_followers is not None:
            from .clone_followers import load_clone

            if penv.follower_laws_inside:
                raise ValueError("--init-followers: the clone acts with raw wrenches; the config's followers run the "
                                 f"paper's law inside (follower_action {penv.config.follower_action!r})")
            clone = load_clone(args.init_followers)
            size = penv.observation_space("follower_0").shape[0]
            if clone[1]["mean"].shape != (size,):
                raise ValueError(f"--init-followers: the clone observes {clone[1]['mean'].shape[0]} entries, "
                                 f"the followers {size}")
        if args.init_leader is not None:
            leader_start = checkpoint_role(Path(args.init_leader).resolve(), "leader")
            check_role_start(leader_start, "leader", penv)
        return clone, leader_start

    @staticmethod
    def checkpoint_started(args, previous: dict | None) -> list[str]:
        """The roles this run starts (or a resumed run started) from a trained run's checkpoint:
        the leader with ``--init-leader``, the followers with ``--init-followers`` naming a checkpoint
        (a clone's followers start a fresh log std)."""
        if previous is not None:  # a resumed run: what its record says (runs before 0.6 name only the leader's)
            return list(previous.get("started_from_checkpoint", ["leader"] if previous.get("init_leader") else []))
        started = []
        if args.init_followers is not None and not is_clone_folder(args.init_followers):
            started.append("follower")
        if args.init_leader is not None:
            started.append("leader")
        return started

    # ------------------------------------------------------------------ build
    def build(self, command: str) -> dict:
        """Start Ray and the algorithm: restored from the final checkpoint when the run resumes (its
        iterations, wall time and env steps carry over), else new with its starting policies and
        initial log stds. Returns the last logged iteration (zeros for a new run)."""
        import ray

        args = self.args
        (self.out / "checkpoints").mkdir(parents=True, exist_ok=True)
        if args.address:
            ray.init(address=args.address)
        else:
            # a cluster of its own ("local"): another process's Ray on this machine is not joined
            ray.init(address="local", num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
        config = build_config(args, self.cfg)
        fresh = {"iteration": 0, "wall_seconds": 0.0, "env_steps": 0}
        if self.previous is not None:
            from ray.rllib.algorithms.algorithm import Algorithm

            self.meta = self.previous
            self.meta.setdefault("resumed_by", []).append(command)
            self.algo = Algorithm.from_checkpoint(str((self.out / "checkpoints" / "final").resolve()))
            return self.meta["iterations"][-1] if self.meta["iterations"] else fresh
        self.meta = {
            "command": command,
            "task": args.task, "n_followers": args.n_followers, "roles": sorted(set(args.roles)),
            "env_config": config.env_config, "hyperparameters": self.cfg, "seed": args.seed,
            "num_env_runners": args.num_env_runners, "address": args.address, "iterations": [],
        }
        self.algo = config.build_algo()
        if self.clone is not None:
            init_role(self.algo, "follower", *self.clone)
            self.meta["init_followers"] = str(args.init_followers)
        if self.leader_start is not None:
            init_role(self.algo, "leader", *self.leader_start)
            self.meta["init_leader"] = str(args.init_leader)
        self.meta["started_from_checkpoint"] = started = self.checkpoint_started(args, None)
        log_stds = initial_log_stds(self.cfg, fresh_roles(args.roles, started))
        if log_stds is not None:
            set_log_std(self.algo, log_stds)
        return fresh

    # ------------------------------------------------------------------ run
    def train(self, done: dict) -> None:
        """The training iterations after ``done`` up to ``--iterations`` (or ``--max-minutes``, or a
        signal), each logged in run.json, every ``--checkpoint-every``-th saved (and validated),
        then the final checkpoint."""
        args, meta = self.args, self.meta
        start = time.perf_counter() - done["wall_seconds"]
        steps_offset = None
        stop: dict = {}
        previous = {sig: signal.signal(sig, lambda signum, _f: stop.setdefault("signal", signal.Signals(signum).name))
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        warmup = critic_warmup(self.cfg, meta["roles"])
        held = None
        try:
            for it in range(done["iteration"] + 1, args.iterations + 1):
                if warmup and actors_held(warmup, it) != held:
                    held = actors_held(warmup, it)
                    self.algo.learner_group.foreach_learner(lambda learner, ids=tuple(held): learner.hold_actors(ids))
                result = self.algo.train()
                steps = _metric(result, "env_runners/num_env_steps_sampled_lifetime", "num_env_steps_sampled_lifetime")
                if steps_offset is None:  # a restored algorithm may count its env steps from zero again
                    steps_offset = done["env_steps"] if steps < done["env_steps"] else 0
                row = self.log_iteration(it, result, time.perf_counter() - start, steps + steps_offset,
                                         held if warmup else None)
                if it % args.checkpoint_every == 0:
                    self.save(f"iter_{it}", row)
                self.write_record()
                if args.max_minutes is not None and time.perf_counter() - start > 60.0 * args.max_minutes:
                    break
                if stop:  # SIGINT / SIGTERM: finish with a final checkpoint
                    meta["interrupted_by"] = stop["signal"]
                    break
            last = meta["iterations"][-1] if meta["iterations"] else None
            # the final checkpoint is validated where iterations ran since the last saved one
            unvalidated = last is not None and last["iteration"] % args.checkpoint_every
            final = self.save("final", last if unvalidated else None)
            cwd = Path.cwd().resolve()
            meta["final_checkpoint"] = str(final.relative_to(cwd) if final.is_relative_to(cwd) else final)
            meta["wall_seconds"] = time.perf_counter() - start
            self.write_record()
            print(f"checkpoint: {final}")
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def log_iteration(self, it: int, result: dict, wall: float, env_steps, held) -> dict:
        """One iteration's row of run.json, appended and printed."""
        row = {
            "iteration": it,
            "wall_seconds": wall,
            "env_steps": env_steps,
            "episode_return_mean": _metric(result, "env_runners/episode_return_mean"),
            "episode_len_mean": _metric(result, "env_runners/episode_len_mean"),
        }
        if held is not None:
            row["actors_held"] = held
        self.meta["iterations"].append(row)
        print(f"iter {it:4d}  {row['wall_seconds']:7.1f} s  env steps {row['env_steps']}  "
              f"return {row['episode_return_mean']:.3f}  length {row['episode_len_mean']:.1f}", flush=True)
        return row

    def save(self, name: str, validate_row: dict | None) -> Path:
        """Save checkpoints/NAME; with ``--validate-episodes``, validate it as saved at
        ``validate_row``'s iteration (None: not validated) and keep it in checkpoints/best if best."""
        saved = (self.out / "checkpoints" / name).resolve()
        self.algo.save_to_path(str(saved))
        if self.args.validate_episodes and validate_row is not None:
            keep_if_best(self.meta, self.out, saved, validate_row, self.args)
        return saved

    def write_record(self) -> None:
        """run.json as it stands."""
        (self.out / "run.json").write_text(json.dumps(self.meta, indent=2, default=str))

    def close(self) -> None:
        """Stop the algorithm and Ray."""
        import ray

        if self.algo is not None:
            self.algo.stop()
        ray.shutdown()

def _metric(result: dict, *keys, default=float("nan")):
    for key in keys:
        node = result
        for part in key.split("/"):
            if not isinstance(node, dict) or part not in node:
                break
            node = node[part]
        else:
            return node
    return default


def validate(checkpoint: Path, env_config: dict, roles, seeds) -> dict:
    """A saved checkpoint on validation task seeds, in fresh processes (the Ray driver is not
    forked; its torch threads are left as they were):
    :func:`coopenv.lab.evaluate_multiagent.validation_score` with the seconds it took."""
    import torch

    from .evaluate_multiagent import run_episodes, validation_score

    threads, t0 = torch.get_num_threads(), time.perf_counter()
    try:
        episodes = run_episodes(env_config, seeds, checkpoint, jobs=min(len(seeds), 2), start_method="spawn")
    finally:
        torch.set_num_threads(threads)
    return {**validation_score(episodes, roles), "seconds": time.perf_counter() - t0}


def keep_if_best(meta: dict, out: Path, checkpoint: Path, row: dict, args) -> None:
    """Validate ``checkpoint`` (saved at ``row``'s iteration) and copy it to checkpoints/best
    where it beats ``meta["best"]`` (more episodes passed, then a higher mean robustness)."""
    import shutil

    from .evaluate_multiagent import episode_env_config

    env_config = episode_env_config(meta["env_config"])
    seeds = list(range(args.validate_seed_start, args.validate_seed_start + args.validate_episodes))
    score = {"checkpoint": checkpoint.name, "iteration": row["iteration"], "env_steps": row["env_steps"],
             "wall_seconds": row["wall_seconds"], **validate(checkpoint, env_config, meta["roles"], seeds)}
    meta.setdefault("validation", []).append(score)
    best = meta.get("best")
    if best is None or (score["passed"], score["robustness_mean"]) > (best["passed"], best["robustness_mean"]):
        target = out / "checkpoints" / "best"
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(checkpoint, target)
        meta["best"] = score
    print(f"validation {checkpoint.name}: {score['passed']}/{score['episodes']} passed, robustness "
          f"{score['robustness_mean']:.4f} ({score['seconds']:.0f} s); best {meta['best']['checkpoint']}", flush=True)


def validate_saved(args) -> int:
    """``--validate-run``: each checkpoint the finished run saved at a multiple of
    ``--checkpoint-every`` (checkpoints/iter_N in order, then checkpoints/final where its iteration
    was not one of them) through :func:`keep_if_best`, its earlier validation replaced; run.json
    rewritten."""
    import shutil

    from .evaluate_multiagent import saved_checkpoints

    out = Path(args.validate_run)
    meta = json.loads((out / "run.json").read_text())
    logged = {row["iteration"]: row for row in meta["iterations"]}
    checkpoints = [(d, logged[it]) for it, d in saved_checkpoints(out)
                   if it in logged and it % args.checkpoint_every == 0]
    last = meta["iterations"][-1] if meta["iterations"] else None
    if last is not None and (out / "checkpoints" / "final").is_dir() and last["iteration"] not in {
            row["iteration"] for _, row in checkpoints}:
        checkpoints.append((out / "checkpoints" / "final", last))
    if not checkpoints:
        raise SystemExit(f"--validate-run: no saved checkpoint with a logged iteration in {out}")
    meta["validation"], meta["validated_by"] = [], f"--validate-run --validate-episodes {args.validate_episodes}"
    meta.pop("best", None)
    shutil.rmtree(out / "checkpoints" / "best", ignore_errors=True)
    for checkpoint, row in checkpoints:
        keep_if_best(meta, out, checkpoint, row, args)
        (out / "run.json").write_text(json.dumps(meta, indent=2, default=str))
    return 0


def experiment_from_argv(argv=None) -> TeamExperiment:
    """The experiment of a command line: parsed (:func:`parse_args`) and resolved
    (:meth:`TeamExperiment.from_args`); a bad value is refused in one argparse line (exit status 2)."""
    args = parse_args(argv)
    try:
        return TeamExperiment.from_args(args)
    except ValueError as exc:
        build_parser().error(str(exc))


def main(argv=None) -> int:
    experiment = experiment_from_argv(argv)
    if experiment.args.validate_run is not None:
        return validate_saved(experiment.args)
    command = "python " + " ".join([sys.argv[0], *(argv if argv is not None else sys.argv[1:])])
    try:
        done = experiment.build(command)
        experiment.train(done)
    finally:
        experiment.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Leaders learned from PPC's demonstrations: behaviour cloning, DAgger, and PPO fine-tuned from the
clone, into the same SB3 policy (network, observation wrapper, normalisation) as train_leader.py.

    python train/imitate.py --method bc --task reach --collect 200 --jobs 2 --seed 0 --out runs/bc_reach_s0
    python train/imitate.py --method dagger --task sequence --collect 100 --rounds 3 --out runs/dagger_sequence_s0
    python train/imitate.py --method bc-ppo --task reach --dataset coopenv/reach-ppc-v0 --ppo-steps 100000

The demonstrations are a Minari dataset (``coopenv.datasets``): ``--dataset ID`` reads one,
``--collect N`` first collects N PPC episodes (reset seeds from ``--seed-start``, training seeds
below 10000) into ``coopenv/{task}-ppc-imitate-{out}-v0`` (``{out}``: the output folder's name);
the wall time reported includes it.

- ``bc``: the policy's mean regressed on the expert's actions (mean squared error on the
  normalised wrench, the features and normalisation of ``train/configs/ppo_{task}.yml``); the
  value head fitted to the demonstrations' discounted returns of the normalised rewards, so that
  PPO can start from it.
- ``dagger``: BC, then ``--rounds`` rounds of ``--dagger-episodes`` episodes acted by the current
  clone (the expert's action taken instead with probability 0.5^round), every visited observation
  labelled with PPC's action for it, the clone retrained on all of them (Ross et al. 2011).
  ``--expert replan`` labels with PPC planned again from a visited state outside the plan's
  funnel (:class:`coopenv.envs.ReplanningLeader`), so that a state on the other side of an
  obstacle than the first plan's is labelled with the way round from there.
- ``bc-ppo``: BC, then ``--ppo-steps`` env steps of PPO from it (the config's hyperparameters and
  worker pool, learning rate ``--ppo-learning-rate``, exploration noise ``--ppo-log-std``).
- ``dagger-ppo``: DAgger, then PPO from its clone as ``bc-ppo``.

The output folder is a train_leader.py run (model.zip, vecnormalize.pkl, run.json): evaluate.py,
curves.py and ``coopenv.envs.learned.load_leader`` take it as they take a PPO run.
The `imitation` library was not used: its last release needs gymnasium 0.29 and
stable-baselines3 2.2, below what coopenv runs on; the supervised loop here is ~40 lines on the SB3
policy's own network.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import pickle
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_float, positive_int

from .common import TASK_ENV_IDS, append_clock, load_config, make_env_fn
from .sampling import SegmentPPO, WorkerPool
from .train_leader import Plan

METHODS = ("bc", "dagger", "bc-ppo", "dagger-ppo")
EXPERTS = ("plan", "replan")
FINE_TUNE_ENVS = 2  # bc-ppo: PPO's workers, as train_leader.py's --n-envs 2


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", choices=METHODS, default="bc")
    ap.add_argument("--task", default="reach", help="a task family with a PPO config (reach, sequence, ...)")
    source = ap.add_mutually_exclusive_group(required=True)
    source.add_argument("--dataset", help="a Minari dataset id of PPC demonstrations on the task")
    source.add_argument("--collect", type=positive_int, help="collect this many PPC episodes first")
    ap.add_argument("--seed-start", type=nonnegative_int, default=0, help="first reset seed of --collect")
    ap.add_argument("--jobs", type=positive_int, default=2, help="processes that collect episodes (default 2)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="network initialisation and minibatch order")
    ap.add_argument("--epochs", type=positive_int, default=30, help="passes over the demonstrations (default 30)")
    ap.add_argument("--batch-size", type=positive_int, default=256)
    ap.add_argument("--learning-rate", type=positive_float, default=1e-3)
    ap.add_argument("--rounds", type=positive_int, default=3, help="dagger: rounds after BC (default 3)")
    ap.add_argument("--round-epochs", type=positive_int, default=None,
                    help="dagger: passes over the aggregated data after each round (default --epochs / 3)")
    ap.add_argument("--net-arch", type=positive_int, nargs="+", default=None,
                    help="the policy's hidden layer sizes (default the task's PPO config)")
    ap.add_argument("--dagger-episodes", type=positive_int, default=40, help="dagger: episodes a round (default 40)")
    ap.add_argument("--expert", choices=EXPERTS, default="plan",
                    help="dagger: the labels' PPC: 'plan' the episode's plan from t = 0, 'replan' planned again "
                         "from a state outside the plan's funnel (coopenv.envs.ReplanningLeader; default plan)")
    ap.add_argument("--off-plan", type=positive_float, default=1.0,
                    help="dagger --expert replan: plan again beyond this fraction of the funnel (default 1.0)")
    ap.add_argument("--perturb", action="append", default=[], metavar="KEY=VALUE",
                    help="a perturbation of every episode, collected and DAgger's (as coopenv benchmark's; with "
                         "randomize_levels=true each episode draws its levels: domain randomisation)")
    ap.add_argument("--privileged-expert", action="store_true",
                    help="dagger: label each state with PPC's action for the true observation (without the "
                         "perturbation's sensor noise and delay) where the clone acts on the perturbed one")
    ap.add_argument("--ppo-steps", type=positive_int, default=100_000, help="bc-ppo, dagger-ppo: env steps of PPO")
    ap.add_argument("--ppo-log-std", type=float, default=None,
                    help="bc-ppo, dagger-ppo: the Gaussian's log std (per action entry) PPO starts from (default "
                         "the config's log_std_init); a smaller one keeps the clone's precision while it explores")
    ap.add_argument("--ppo-learning-rate", type=positive_float, default=1e-4)
    ap.add_argument("--checkpoints", action="store_true",
                    help="save the clone after BC and after each DAgger round (checkpoints/, for train/curves.py)")
    ap.add_argument("--out", default=None, help="output folder (default runs/{method}_{task}_s{seed})")
    args = ap.parse_args(argv)
    if args.round_epochs is None:
        args.round_epochs = max(args.epochs // 3, 1)
    if args.task not in TASK_ENV_IDS:
        ap.error(f"--task: expected one of {sorted(TASK_ENV_IDS)}, got {args.task!r}")
    from .benchmark import parse_perturbation

    try:
        args.perturbation = parse_perturbation(args.perturb)
    except (ValueError, TypeError) as exc:
        ap.error(str(exc))
    try:
        load_config("ppo", args.task)
    except ValueError as exc:
        ap.error(str(exc))
    return args


# ------------------------------------------------------------------------------ data

def demonstrations(dataset, features) -> tuple[np.ndarray, np.ndarray, list]:
    """(features of every observation an action was taken on, the actions, each episode's rewards)."""
    xs, ys, rewards = [], [], []
    for ep in dataset.iterate_episodes():
        obs = ep.observations[:-1]
        xs.append(np.stack([features(o) for o in obs]) if features else obs.astype(np.float32))
        ys.append(np.asarray(ep.actions, dtype=np.float32))
        rewards.append(np.asarray(ep.rewards, dtype=np.float64))
    return np.concatenate(xs), np.concatenate(ys), rewards


# ------------------------------------------------------------------------------ the model

class Clone:
    """The SB3 PPO model (train_leader.py's, from the task's config) and its VecNormalize, trained
    by supervision."""

    def __init__(self, task: str, seed: int, net_arch: list[int] | None = None):
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        self.task, self.seed = task, seed
        self.config = load_config("ppo", task)
        if net_arch is not None:  # the policy's hidden layers, in place of the config's
            self.config["policy_kwargs"] = {**self.config.get("policy_kwargs", {}), "net_arch": list(net_arch)}
        self.plan = Plan.from_config(self.config)
        env_fn = make_env_fn(self.plan.env_id, self.plan.env_kwargs, self.plan.wrapper)
        self.venv = DummyVecEnv([env_fn] * FINE_TUNE_ENVS)  # (its spaces; PPO fine-tuning swaps in workers)
        if self.plan.normalize:
            self.venv = VecNormalize(self.venv, gamma=self.plan.hyperparameters.get("gamma", 0.99),
                                     **self.plan.normalize)
        self.model = SegmentPPO(self.plan.policy, self.venv, seed=seed, device="cpu", verbose=0,
                                **self.plan.hyperparameters)
        from coopenv.envs.wrappers import WRAPPERS

        self.features = WRAPPERS[self.plan.wrapper].features if self.plan.wrapper else None

    def normalize(self, x: np.ndarray) -> np.ndarray:
        if self.plan.normalize and self.plan.normalize.get("norm_obs", True):
            return self.venv.normalize_obs(x).astype(np.float32)
        return x

    def fit_statistics(self, x: np.ndarray, rewards: list) -> None:
        """The observation statistics from the demonstrations, and the return statistics from their
        rewards (as VecNormalize would have gathered them while the expert acted)."""
        if not self.plan.normalize:
            return
        self.venv.obs_rms.mean, self.venv.obs_rms.var = x.mean(axis=0).astype(np.float64), x.var(axis=0) + 1e-8
        self.venv.obs_rms.count = float(len(x))
        gamma = self.venv.gamma
        for r in rewards:
            ret = np.zeros(1)
            for value in r:
                ret = ret * gamma + value
                self.venv.ret_rms.update(ret)

    def fit(self, x: np.ndarray, y: np.ndarray, rewards: list | None, epochs: int, batch_size: int, lr: float,
            rng: np.random.Generator) -> dict:
        """Mean squared error of the policy's mean on the actions; with ``rewards`` (per episode, in
        ``x``'s order) the value head on the discounted returns of the normalised rewards."""
        import torch as th

        policy = self.model.policy
        xn = th.as_tensor(self.normalize(x))
        ya = th.as_tensor(y)
        targets = None
        if rewards is not None:
            targets = th.as_tensor(self._returns(rewards).astype(np.float32))
        actor = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
        critic = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
        opt_actor = th.optim.Adam(actor, lr=lr)
        opt_critic = th.optim.Adam(critic, lr=lr) if targets is not None else None
        policy.set_training_mode(True)
        n = len(xn)
        for _ in range(epochs):
            order = th.as_tensor(rng.permutation(n))
            for start in range(0, n, batch_size):
                idx = order[start:start + batch_size]
                features = policy.extract_features(xn[idx])
                latent_pi, latent_vf = policy.mlp_extractor(features)
                loss = ((policy.action_net(latent_pi) - ya[idx]) ** 2).mean()
                opt_actor.zero_grad()
                loss.backward(retain_graph=opt_critic is not None)
                opt_actor.step()
                if opt_critic is not None:
                    value_loss = ((policy.value_net(latent_vf).squeeze(-1) - targets[idx]) ** 2).mean()
                    opt_critic.zero_grad()
                    value_loss.backward()
                    opt_critic.step()
        policy.set_training_mode(False)
        with th.no_grad():
            mse = float(((policy._predict(xn, deterministic=True) - ya) ** 2).mean())
        return {"samples": n, "action_mse": mse}

    def _returns(self, rewards: list) -> np.ndarray:
        gamma = self.plan.hyperparameters.get("gamma", 0.99)
        out = []
        for r in rewards:
            scaled = self.venv.normalize_reward(r) if self.plan.normalize else r
            g, ret = 0.0, np.empty(len(r))
            for t in range(len(r) - 1, -1, -1):
                g = scaled[t] + gamma * g
                ret[t] = g
            out.append(ret)
        return np.concatenate(out)

    def save(self, out: Path) -> None:
        out.mkdir(parents=True, exist_ok=True)
        self.model.save(out / "model.zip")
        if self.plan.normalize:
            self.venv.save(str(out / "vecnormalize.pkl"))

    def checkpoint(self, out: Path, steps: int, wall_seconds: float) -> None:
        """The clone as train_leader.py's checkpoints are laid out (``checkpoints/model_<steps>_steps.zip``,
        its statistics, a row of ``clock.csv``), so that train/curves.py draws its learning curve;
        ``steps``: the env steps behind it so far (demonstrations and DAgger's rollouts)."""
        folder = out / "checkpoints"
        folder.mkdir(parents=True, exist_ok=True)
        self.model.save(folder / f"model_{steps}_steps.zip")
        if self.plan.normalize:
            self.venv.save(str(folder / f"model_vecnormalize_{steps}_steps.pkl"))
        append_clock(folder / "clock.csv", steps, wall_seconds)

    def meta(self) -> dict:
        return {"algo": "ppo", "task": self.task, "env_id": self.plan.env_id, "env_kwargs": self.plan.env_kwargs,
                "wrapper": self.plan.wrapper, "seed": self.seed}


# ------------------------------------------------------------------------------ DAgger

_ROLLOUT: dict = {}


def _dagger_episode(request):
    """One episode acted by the clone (the expert instead with probability ``beta`` per step);
    every visited observation with PPC's action for it."""
    import gymnasium as gym

    from coopenv.envs import ReplanningLeader, baseline_leader
    from coopenv.envs.learned import leader_from_files

    env_id, env_kwargs, model_dir, seed, beta, off_plan, privileged = request
    if _ROLLOUT.get("key") != (env_id, model_dir):
        import torch

        torch.set_num_threads(1)
        meta = json.loads((Path(model_dir) / "run.json").read_text())
        _ROLLOUT.update(key=(env_id, model_dir), env=gym.make(env_id, **env_kwargs),
                        predict=leader_from_files(meta, Path(model_dir) / "model.zip",
                                                  Path(model_dir) / "vecnormalize.pkl"))
    env, predict = _ROLLOUT["env"], _ROLLOUT["predict"]
    rng = np.random.default_rng([seed, 7])
    obs, _ = env.reset(seed=seed)
    expert = baseline_leader(env) if off_plan is None else ReplanningLeader(env, off_plan)
    episode, leader_row = env.unwrapped.episode, env.unwrapped.config.n_followers
    observations, labels, done = [], [], False
    while not done:
        label = np.clip(expert(episode.observation(leader_row, true=True) if privileged else obs), -1.0, 1.0)
        observations.append(obs)
        labels.append(label)
        action = label if rng.random() < beta else predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    return np.array(observations), np.array(labels, dtype=np.float32)


def dagger_round(clone: Clone, seeds, beta: float, jobs: int,
                 off_plan: float | None = None, privileged: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """One DAgger round's (features, labels); ``off_plan``: label with a
    :class:`~coopenv.envs.ReplanningLeader` of that threshold (None: the episode's plan);
    ``privileged``: the expert sees the true observation, the clone the perturbed one."""
    with tempfile.TemporaryDirectory() as tmp:
        clone.save(Path(tmp))
        (Path(tmp) / "run.json").write_text(json.dumps(clone.meta()))
        requests = [(clone.plan.env_id, clone.plan.env_kwargs, tmp, int(s), beta, off_plan, privileged)
                    for s in seeds]
        with multiprocessing.get_context("fork").Pool(min(jobs, len(requests))) as pool:
            results = pool.map(_dagger_episode, requests, chunksize=1)
    features = clone.features
    x = np.concatenate([np.stack([features(o) for o in obs]) if features else obs for obs, _ in results])
    return x.astype(np.float32), np.concatenate([y for _, y in results])


# ------------------------------------------------------------------------------ the run

def imitate(args) -> dict:
    import minari
    import torch

    from coopenv import datasets

    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    t0 = time.perf_counter()
    out = Path(args.out or f"runs/{args.method.replace('-', '_')}_{args.task}_s{args.seed}")
    if args.checkpoints and (out / "checkpoints").is_dir():
        shutil.rmtree(out / "checkpoints")  # a rerun's curve is its own
    clone = Clone(args.task, args.seed, args.net_arch)
    if args.perturbation:  # every episode's, collected, DAgger's and fine-tuning's; recorded in run.json
        clone.plan.env_kwargs = {**clone.plan.env_kwargs, "perturbation": args.perturbation}
    if args.collect:
        dataset_id = f"coopenv/{args.task}-ppc-imitate-{out.name.replace('_', '-')}-v0"  # one per run
        if dataset_id in minari.list_local_datasets():
            minari.delete_dataset(dataset_id)
        dataset = datasets.collect("ppc", args.task, args.collect, dataset_id, seed_start=args.seed_start,
                                   jobs=args.jobs, progress=False,
                                   env_kwargs={"perturbation": args.perturbation} if args.perturbation else None)
    else:
        dataset = minari.load_dataset(args.dataset)
        datasets.check_same_env(dataset, clone.plan.env_id, clone.plan.env_kwargs)
    collected = time.perf_counter() - t0
    x, y, rewards = demonstrations(dataset, clone.features)
    clone.fit_statistics(x, rewards)
    rng = np.random.default_rng(args.seed)
    fit = clone.fit(x, y, rewards, args.epochs, args.batch_size, args.learning_rate, rng)
    steps = len(x)  # env steps behind the clone so far
    if args.checkpoints:
        clone.checkpoint(out, steps, time.perf_counter() - t0)
    rounds = []
    if args.method in ("dagger", "dagger-ppo"):
        used = set(datasets.episode_seeds(dataset))
        next_seed = max(used) + 1
        for k in range(1, args.rounds + 1):
            seeds = range(next_seed, next_seed + args.dagger_episodes)
            next_seed += args.dagger_episodes
            xk, yk = dagger_round(clone, seeds, 0.5 ** k, args.jobs,
                                  args.off_plan if args.expert == "replan" else None, args.privileged_expert)
            x, y = np.concatenate([x, xk]), np.concatenate([y, yk])
            rounds.append({"round": k, "beta": 0.5 ** k, "episodes": args.dagger_episodes, "new_samples": len(xk),
                           **clone.fit(x, y, None, args.round_epochs, args.batch_size, args.learning_rate,
                                       rng)})
            steps += len(xk)
            if args.checkpoints:
                clone.checkpoint(out, steps, time.perf_counter() - t0)
    ppo_steps = 0
    if args.method in ("bc-ppo", "dagger-ppo"):
        ppo_steps = fine_tune(clone, args)
    clone.save(out)
    wall = time.perf_counter() - t0
    run = {**clone.meta(), "method": args.method, "dataset": dataset.spec.dataset_id,
           "demonstration_episodes": dataset.total_episodes, "demonstration_steps": int(dataset.total_steps),
           "fit": fit, "dagger_rounds": rounds, "expert": args.expert,
           "privileged_expert": args.privileged_expert,
           "off_plan": args.off_plan if args.expert == "replan" else None, "timesteps": ppo_steps, "wall_seconds": wall,
           "collection_seconds": collected, "n_envs": FINE_TUNE_ENVS,
           "steps_per_second": ppo_steps / wall if ppo_steps else 0.0,
           "hyperparameters": clone.plan.hyperparameters, "normalize": clone.plan.normalize,
           "command": " ".join(["python", "train/imitate.py", *sys.argv[1:]])}
    (out / "run.json").write_text(json.dumps(run, indent=2))
    return run


def fine_tune(clone: Clone, args) -> int:
    """PPO from the clone: the config's worker pool (2 workers), the clone's statistics carried
    over, at ``--ppo-learning-rate``."""
    from stable_baselines3.common.utils import get_schedule_fn
    from stable_baselines3.common.vec_env import VecNormalize

    plan = clone.plan
    fns = [make_env_fn(plan.env_id, plan.env_kwargs, plan.wrapper) for _ in range(FINE_TUNE_ENVS)]
    venv = WorkerPool(fns, envs_per_worker=1) if plan.sampling else None
    if venv is None:
        from stable_baselines3.common.vec_env import SubprocVecEnv

        venv = SubprocVecEnv(fns, start_method="fork")
    venv.seed(args.seed)
    if plan.normalize:
        stats = pickle.loads(pickle.dumps(clone.venv))
        venv = VecNormalize(venv, gamma=clone.venv.gamma, **plan.normalize)
        venv.obs_rms, venv.ret_rms = stats.obs_rms, stats.ret_rms
    model = clone.model
    if args.ppo_log_std is not None:
        import torch as th

        with th.no_grad():
            model.policy.log_std.fill_(args.ppo_log_std)
    model.overlap = bool((plan.sampling or {}).get("overlap", False))
    model.set_env(venv)
    model.learning_rate = args.ppo_learning_rate
    model.lr_schedule = get_schedule_fn(args.ppo_learning_rate)
    model.learn(total_timesteps=args.ppo_steps, progress_bar=False)
    clone.venv.obs_rms, clone.venv.ret_rms = venv.obs_rms, venv.ret_rms
    venv.close()
    return int(model.num_timesteps)


def main(argv=None) -> int:
    run = imitate(parse_args(argv))
    keys = ("method", "env_id", "demonstration_episodes", "demonstration_steps", "timesteps", "wall_seconds",
            "collection_seconds")
    print(json.dumps({k: run[k] for k in keys}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

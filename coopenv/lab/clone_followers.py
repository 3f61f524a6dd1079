"""Raw-wrench followers cloned from the paper's: the start of a team with no analytic controller.

    python train/clone_followers.py --config train/configs/rllib_reach_team_wrench.yml --out runs/follower_clone

A follower whose action is its raw wrench (``follower_action="wrench"``) has no adaptive law
inside: PPO from a random network must find the weight share (0.015 of an action unit for the
0.05 kg slab) and the damping that stops the slab, under exploration noise many times larger.
This script collects the paper's followers (eq. (12)-(14), :class:`coopenv.control.
AdaptiveStiffnessFollower`, acting as agents at the control rate) carrying the slab beside the PPC
leader, in the run's ParallelEnv with a release phase after every task (``--release-seconds``)
and, on each episode, Gaussian noise of a random size up to ``--leader-noise`` added to the
leader's action (the states a learning leader will visit: the followers' labels are the paper's
law's answer there). It fits the follower RLModule of the run's config (its ``model`` section,
RLlib's default PPO network) to those actions by regression of the Gaussian's mean, on the
observations standardised by the data's statistics, and writes into ``--out``:

* ``module_state.pkl``: the RLModule's state (``RLModule.get_state()``; the critic untrained);
* ``observation_stats.npz``: the standardisation (mean, std, count), which
  ``train_multiagent.py --init-followers`` loads into the env runners' observation filter;
* ``clone.json``: the command, the env config, the fit, and the clone beside the PPC leader on
  validation tasks (training seeds from 9000) against the paper's followers on the same tasks.

Collection seeds start at ``--seed-start`` (8000; every seed is below the held-out 10000).
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_int
from coopenv.stl import EVAL_SEED_START

from .common import map_episodes
from .configs import CONFIG_DIR
from .evaluate_multiagent import episode_env_config, run_episodes, validation_score
from .rllib_common import env_config_for, load_config, observation_filter_clip
from .rllib_policies import module_predictor, standardised

VALIDATION_SEED_START = 9000  # the clone's validation tasks (training seeds; collection stays below them)
STATS_FILE = "observation_stats.npz"
MODULE_FILE = "module_state.pkl"


def collection_config(env_config: dict, release_seconds: float) -> dict:
    """The run's env config for the paper's team as agents: a release after every task, the PPC
    leader with its wrench and its own observation (no learned leader's features or action)."""
    config = {k: v for k, v in env_config.items() if k not in ("leader_wrapper", "leader_action", "task_seed")}
    config["release"] = {"probability": 1.0, "seconds": (release_seconds, release_seconds)}
    if config.get("follower_action") != "wrench":
        raise ValueError("follower_action: the clone is of raw-wrench followers (env_kwargs follower_action: wrench), "
                         f"got {config.get('follower_action', 'residual')!r}")
    return config


def clone_clip(cfg: dict) -> float:
    """The clip of the clone's standardised observations: the run's observation filter's, or 10
    (RLlib's MeanStdFilter default) for a run without one."""
    return observation_filter_clip(cfg) or 10.0


def run_config(config: str, task: str, n_followers: int, release_seconds: float) -> tuple[dict, dict]:
    """``(cfg, env_config)`` of a raw-wrench team's training config (the file at ``config``), the
    env config checked for collection (:func:`collection_config`); ValueError names what is wrong."""
    cfg = load_config(task, config)
    env_config = env_config_for(task, n_followers, ["follower", "leader"], cfg.get("env_kwargs"))
    collection_config(env_config, release_seconds)
    return cfg, env_config


def collect_episode(request: tuple) -> tuple[np.ndarray, np.ndarray]:
    """One episode of the paper's team as agents: every follower agent's (observation, action)."""
    import coopenv
    from coopenv.envs import baseline_policies

    config, seed, noise = request
    rng = np.random.default_rng(seed)
    penv = coopenv.parallel_env(task_seed=seed, **config)
    obs, _ = penv.reset(seed=seed)
    policy = baseline_policies(penv)
    observations, actions = [], []
    while penv.agents:
        act = {a: np.clip(policy[a](obs[a]), -1.0, 1.0) for a in penv.agents}
        for a in penv.agents:
            if a.startswith("follower"):
                observations.append(np.asarray(obs[a], dtype=np.float32))
                actions.append(act[a].astype(np.float32))
            elif noise > 0:
                act[a] = np.clip(act[a] + rng.normal(0.0, noise, act[a].shape), -1.0, 1.0)
        obs, *_ = penv.step(act)
    penv.close()
    return np.array(observations), np.array(actions)


def build_module(model: dict, obs_size: int, act_size: int):
    """The follower RLModule of a run's ``model`` section, as RLlib builds it for PPO (free log std)."""
    from gymnasium import spaces
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import DefaultPPOTorchRLModule
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    spec = RLModuleSpec(module_class=DefaultPPOTorchRLModule,
                        observation_space=spaces.Box(-np.inf, np.inf, (obs_size,), np.float32),
                        action_space=spaces.Box(-1.0, 1.0, (act_size,), np.float64),
                        model_config={**model, "free_log_std": True})
    return spec.build()


def fit(module, x: np.ndarray, y: np.ndarray, epochs: int, seed: int, batch: int = 256, lr: float = 3e-3) -> dict:
    """Regress the module's Gaussian mean on the standardised observations ``x`` to the actions
    ``y``, each action entry's error over its spread in the data (the weight share is 0.015 of an
    action unit: unscaled, the moments' larger entries would drown it). Returns the fit's errors
    on a held-back tenth."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(x))
    n_val = max(len(x) // 10, 1)
    val, tr = order[:n_val], order[n_val:]
    xt, yt = torch.as_tensor(x), torch.as_tensor(y)
    scale = torch.as_tensor(y.std(axis=0) + 1e-3)
    act = y.shape[1]
    actor = getattr(module.encoder, "actor_encoder", module.encoder)  # the whole encoder where it is shared
    params = list(actor.parameters()) + list(module.pi.net.parameters())
    opt = torch.optim.Adam(params, lr=lr)
    steps = max(epochs * len(tr) // batch, 1)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    for _ in range(steps):
        idx = torch.as_tensor(rng.choice(tr, batch))
        mean = module.forward_train({"obs": xt[idx]})["action_dist_inputs"][:, :act]
        loss = (((mean - yt[idx]) / scale) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    with torch.no_grad():
        pred = module.forward_train({"obs": xt[val]})["action_dist_inputs"][:, :act].numpy()
    err = pred - y[val]
    return {"steps": steps, "rmse": np.sqrt((err ** 2).mean(axis=0)).tolist(),
            "r2": (1.0 - (err ** 2).mean(axis=0) / np.maximum(y[val].var(axis=0), 1e-12)).tolist(),
            "train_samples": int(len(tr)), "held_back": int(n_val)}


def load_clone(folder: str | Path) -> tuple[dict, dict]:
    """``(module_state, stats)`` of a clone folder (:data:`MODULE_FILE`, :data:`STATS_FILE`);
    ValueError names a folder without them."""
    folder = Path(folder)
    if not (folder / MODULE_FILE).is_file() or not (folder / STATS_FILE).is_file():
        raise ValueError(f"--init-followers: no {MODULE_FILE} and {STATS_FILE} in {str(folder)!r}")
    with open(folder / MODULE_FILE, "rb") as fh:
        state = pickle.load(fh)
    with np.load(folder / STATS_FILE) as data:
        stats = {k: data[k] for k in ("mean", "std", "count")}
    return state, stats


def clone_predictor(folder: str | Path, model: dict, clip: float):
    """The clone's deterministic action (its Gaussian's mean) of a raw follower observation."""
    state, stats = load_clone(folder)
    module = build_module(model, stats["mean"].size, 6)
    module.set_state(state)
    return module_predictor(module, (stats["mean"], stats["std"], clip))


_CLONES: dict = {}  # a worker's loaded clone, by folder: built once, not once an episode


def _validate_request(request):
    folder, model, clip, env_config, seed = request
    from .evaluate_multiagent import run_episode

    if folder not in _CLONES:
        _CLONES[folder] = clone_predictor(folder, model, clip)
    return run_episode(env_config, seed, {"follower": _CLONES[folder]})


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(CONFIG_DIR / "rllib_reach_team_wrench.yml"))
    ap.add_argument("--task", default="reach")
    ap.add_argument("--n-followers", type=positive_int, default=2)
    ap.add_argument("--episodes", type=positive_int, default=60, help="episodes of the paper's team collected")
    ap.add_argument("--seed-start", type=nonnegative_int, default=8000)
    ap.add_argument("--release-seconds", type=float, default=20.0)
    ap.add_argument("--leader-noise", type=float, default=0.3,
                    help="largest std (action units) of the noise on the PPC leader's action, drawn per episode")
    ap.add_argument("--epochs", type=positive_int, default=30)
    ap.add_argument("--validate-episodes", type=nonnegative_int, default=10)
    ap.add_argument("--jobs", type=positive_int, default=2)
    ap.add_argument("--seed", type=nonnegative_int, default=0,
                    help="seeds the network, the fit and each episode's size of the leader's noise")
    ap.add_argument("--out", default="runs/follower_clone")
    args = ap.parse_args(argv)
    if VALIDATION_SEED_START + args.validate_episodes > EVAL_SEED_START:
        ap.error(f"--validate-episodes {args.validate_episodes}: validation seeds from {VALIDATION_SEED_START} would "
                 f"reach the held-out seeds (from {EVAL_SEED_START})")
    if args.seed_start + args.episodes > VALIDATION_SEED_START:
        ap.error(f"--seed-start {args.seed_start} + --episodes {args.episodes}: collection seeds must stay below "
                 f"{VALIDATION_SEED_START} (from it they validate, from {EVAL_SEED_START} on they are held out)")
    if not args.release_seconds > 0 or not 0 <= args.leader_noise <= 1:
        ap.error(f"--release-seconds must be > 0 and --leader-noise in [0, 1], got {args.release_seconds}, "
                 f"{args.leader_noise}")
    try:
        args.cfg, args.env_config = run_config(args.config, args.task, args.n_followers, args.release_seconds)
    except ValueError as exc:
        ap.error(str(exc))
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    config = collection_config(args.env_config, args.release_seconds)
    noise = np.random.default_rng(args.seed).uniform(0.0, args.leader_noise, args.episodes)
    requests = [(config, args.seed_start + i, float(noise[i])) for i in range(args.episodes)]
    parts = map_episodes(collect_episode, requests, args.jobs)
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    collect_s = time.perf_counter() - t0
    mean, std = x.mean(axis=0), x.std(axis=0, ddof=1)
    clip = clone_clip(args.cfg)
    xs = standardised(x, mean, std, clip)
    model = dict(args.cfg.get("model", {}))
    module = build_module(model, x.shape[1], y.shape[1])
    report = fit(module, xs, y, args.epochs, args.seed)
    with open(out / MODULE_FILE, "wb") as fh:
        pickle.dump(module.get_state(), fh)
    np.savez(out / STATS_FILE, mean=mean, std=std, count=np.array(len(x)))
    _CLONES.pop(str(out), None)  # a clone written again in this process is loaded again
    fit_s = time.perf_counter() - t0 - collect_s
    print(f"collected {len(x)} follower steps from {args.episodes} episodes ({collect_s:.0f} s); fit {fit_s:.0f} s: "
          f"r2 {np.round(report['r2'], 3).tolist()}", flush=True)
    meta = {"command": " ".join(sys.argv), "config": args.config, "env_config": args.env_config,
            "collection": {"seeds": [args.seed_start, args.seed_start + args.episodes - 1], "steps": int(len(x)),
                           "release_seconds": args.release_seconds, "leader_noise": args.leader_noise,
                           "seconds": collect_s},
            "fit": {**report, "epochs": args.epochs, "seconds": fit_s}}
    if args.validate_episodes:
        # training seeds, below the held-out ones (parse_args)
        seeds = range(VALIDATION_SEED_START, VALIDATION_SEED_START + args.validate_episodes)
        eval_config = episode_env_config(config)  # run_episode gives each its 20 s release
        clone = map_episodes(_validate_request, [(str(out), model, clip, eval_config, s) for s in seeds], args.jobs)
        paper = run_episodes(eval_config, seeds, None, args.jobs)
        meta["validation"] = {}
        for name, eps in (("clone + PPC leader", clone), ("paper's followers + PPC leader", paper)):
            score = validation_score(eps, ["follower"])
            keys = ("load_share_per_follower", "internal_force_N", "release_speed", "release_drift_m")
            meta["validation"][name] = {**score, "episodes": [{k: e.get(k) for k in ("seed", "robustness", *keys)}
                                                               for e in eps]}
            drift = np.mean([e.get("release_drift_m", np.nan) for e in eps])
            share = np.mean([e["load_share_per_follower"] for e in eps], axis=0)
            print(f"{name}: {score['passed']}/{len(eps)} meet every target, load share {np.round(share, 3).tolist()}, "
                  f"internal {np.mean([e['internal_force_N'] for e in eps]):.2f} N, drift {drift * 100:.2f} cm",
                  flush=True)
    (out / "clone.json").write_text(json.dumps(meta, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

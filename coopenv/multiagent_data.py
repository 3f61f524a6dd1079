"""Multi-agent episodes of the ParallelEnv in one HDF5 file, one group per agent.

Minari holds single-agent Gymnasium data only (its PettingZoo support, Minari issue 190, is not in a
release), so ParallelEnv episodes get a documented layout of their own, readable with h5py alone:

| path | shape | meaning |
|---|---|---|
| ``/`` attrs ``format``, ``env_kwargs`` (JSON), ``agents`` (JSON list), ``policy`` | | what recorded it |
| ``/episode_K`` attrs ``seed``, ``steps`` (T) | | the reset seed and the episode's length |
| ``/episode_K/state`` | (T + 1, S) | the global ``state()`` (the centralised critic's input) |
| ``/episode_K/robustness`` | (T + 1,) | the team's STL robustness so far (the reset's, then each step's) |
| ``/episode_K/agents/NAME/observations`` | (T + 1, O) | the agent's observations |
| ``/episode_K/agents/NAME/actions`` | (T, A) | its actions, as the env clipped them |
| ``/episode_K/agents/NAME/rewards``, ``terminations``, ``truncations`` | (T,) | its rewards and flags |

Every agent acts at every step until the episode ends (the env ends all agents together).
``coopenv.parallel_env(**env_kwargs)`` reset with ``seed`` and stepped with the recorded actions
reproduces every observation (:func:`replay_parallel`, tested).

    python -m coopenv.multiagent_data --task reach --episodes 20 --out runs/team_reach.h5
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .extras import require

__all__ = ["FORMAT", "record_parallel", "load_parallel", "replay_parallel", "main"]

FORMAT = "coopenv-parallel-episodes-v1"


def _episode(env, policies_for, seed: int) -> dict:
    obs, infos = env.reset(seed=seed)
    policies = policies_for(env)
    agents = list(env.agents)
    spaces = {a: env.action_space(a) for a in agents}
    data = {"state": [env.state()], "robustness": [infos[agents[0]]["robustness"]],
            "agents": {a: {"observations": [obs[a]], "actions": [], "rewards": [], "terminations": [],
                           "truncations": []} for a in agents}}
    while env.agents:
        actions = {a: np.clip(np.asarray(policies[a](obs[a]), dtype=spaces[a].dtype), spaces[a].low, spaces[a].high)
                   for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        data["state"].append(env.state())
        data["robustness"].append(infos[agents[0]]["robustness"])
        for a in agents:
            d = data["agents"][a]
            d["observations"].append(obs[a])
            d["actions"].append(actions[a])
            d["rewards"].append(rewards[a])
            d["terminations"].append(terms[a])
            d["truncations"].append(truncs[a])
    return data


def record_parallel(path: str | Path, env_kwargs: dict, episodes: int, seed_start: int = 0, policy: str = "baseline",
                    policies_for=None) -> Path:
    """Records ``episodes`` episodes of ``coopenv.parallel_env(**env_kwargs)`` (reset seeds from
    ``seed_start``) into ``path``; ``policies_for(env) -> {agent: policy}`` (after each reset;
    default the paper's controllers, :func:`coopenv.envs.baseline_policies`)."""
    require("h5py", purpose="the multi-agent HDF5 layout")
    import h5py

    import coopenv

    from .envs import baseline_policies
    from .validation import check_int

    check_int("episodes", episodes, low=1)
    policies_for = policies_for or baseline_policies
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    env = coopenv.parallel_env(**env_kwargs)
    try:
        with h5py.File(path, "w") as fh:
            fh.attrs.update(format=FORMAT, env_kwargs=json.dumps(env_kwargs), agents=json.dumps(env.possible_agents),
                            policy=policy)
            for k in range(episodes):
                seed = seed_start + k
                data = _episode(env, policies_for, seed)
                g = fh.create_group(f"episode_{k}")
                g.attrs.update(seed=seed, steps=len(data["state"]) - 1)
                g.create_dataset("state", data=np.asarray(data["state"]))
                g.create_dataset("robustness", data=np.asarray(data["robustness"], dtype=np.float64))
                for a, d in data["agents"].items():
                    ga = g.create_group(f"agents/{a}")
                    for key, values in d.items():
                        ga.create_dataset(key, data=np.asarray(values))
    finally:
        env.close()
    return path


def load_parallel(path: str | Path) -> tuple[dict, list[dict]]:
    """(the file's attributes, its episodes: each a dict of ``seed``, ``state``, ``robustness`` and
    ``agents`` -> name -> arrays), from a file :func:`record_parallel` wrote."""
    require("h5py", purpose="the multi-agent HDF5 layout")
    import h5py

    with h5py.File(path, "r") as fh:
        if fh.attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a {FORMAT} file (format {fh.attrs.get('format')!r})")
        meta = {"env_kwargs": json.loads(fh.attrs["env_kwargs"]), "agents": json.loads(fh.attrs["agents"]),
                "policy": str(fh.attrs["policy"])}
        episodes = []
        for k in range(len([n for n in fh if n.startswith("episode_")])):
            g = fh[f"episode_{k}"]
            episodes.append({"seed": int(g.attrs["seed"]), "state": g["state"][:], "robustness": g["robustness"][:],
                             "agents": {a: {key: g[f"agents/{a}/{key}"][:] for key in g[f"agents/{a}"]}
                                        for a in meta["agents"]}})
    return meta, episodes


def replay_parallel(path: str | Path) -> int:
    """Replays every episode of ``path`` with its recorded actions; AssertionError at the first
    observation or state that differs. Returns how many it replayed."""
    import coopenv

    meta, episodes = load_parallel(path)
    env = coopenv.parallel_env(**meta["env_kwargs"])
    try:
        for k, ep in enumerate(episodes):
            obs, _ = env.reset(seed=ep["seed"])
            steps = len(ep["state"]) - 1
            for t in range(steps + 1):
                for a in meta["agents"]:
                    if not np.array_equal(obs[a], ep["agents"][a]["observations"][t]):
                        raise AssertionError(f"episode {k}: agent {a}'s observation {t} differs")
                if not np.array_equal(env.state(), ep["state"][t]):
                    raise AssertionError(f"episode {k}: the state {t} differs")
                if t < steps:
                    obs, *_ = env.step({a: ep["agents"][a]["actions"][t] for a in meta["agents"]})
    finally:
        env.close()
    return len(episodes)


def main(argv=None) -> int:
    from .cli import nonnegative_int, positive_int

    ap = argparse.ArgumentParser(prog="python -m coopenv.multiagent_data", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="reach", help="a task family or an STL formula (default reach)")
    ap.add_argument("--followers", type=positive_int, default=2)
    ap.add_argument("--episodes", type=positive_int, default=20)
    ap.add_argument("--seed-start", type=nonnegative_int, default=0)
    ap.add_argument("--out", default="runs/team_episodes.h5")
    args = ap.parse_args(argv)
    kwargs = {"task": args.task, "n_followers": args.followers, "n_leaders": 1}
    path = record_parallel(args.out, kwargs, args.episodes, args.seed_start)
    meta, episodes = load_parallel(path)
    print(json.dumps({"file": str(path), "episodes": len(episodes), "agents": meta["agents"],
                      "steps": int(sum(len(e["state"]) - 1 for e in episodes))}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

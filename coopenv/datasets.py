"""Demonstrations as Minari datasets: the leader's view of CoopManip episodes, acted by PPC, a
trained model or a person, in the format Gymnasium's offline-RL and imitation tools read.

    python -m coopenv.datasets collect --policy ppc --task reach --episodes 200 --jobs 2
    python -m coopenv.datasets collect --policy runs/ppo_reach_s0 --task reach --episodes 50
    python -m coopenv.datasets replay coopenv/reach-ppc-v0          # replays every episode, checks it
    python -m coopenv.datasets list

A dataset holds, per episode, the observations (T + 1, the env's own 36 LEADER_LAYOUT entries),
the actions (T, the normalised leader wrench in [-1, 1], as the env clips it), rewards,
terminations and truncations, and ``infos`` with the STL robustness so far (``robustness``), the
simulated time ``t`` and ``robustness_final`` at every step; the episode's reset seed is Minari's
own episode ``seed`` (its task is drawn from it), and the dataset keeps the env spec (id and
keyword arguments), so ``dataset.recover_environment()`` rebuilds the env and replaying an
episode's actions from ``reset(seed=episode seed)`` reproduces its observations bit for bit
(:func:`replay`, tested). Datasets live where Minari keeps them (``MINARI_DATASETS_PATH``, by
default ``~/.minari/datasets``). Needs ``pip install -e .[datasets]`` (minari with h5py).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from pathlib import Path

import numpy as np

from .extras import MissingExtra, require
from .lab.jobs import one_thread
from .registration import FAMILY_ENV_IDS, FORMULA_ENV_ID
from .teleop.demonstrations import INFO_KEYS as DEMONSTRATION_INFO_KEYS

__all__ = ["FAMILY_ENV_IDS", "INFO_KEYS", "collect", "episode_buffer", "make_policy", "replay", "write_episodes",
           "demonstration_buffer", "main"]

#: the per-step infos a dataset keeps (the same entries at reset and at every step, as Minari needs)
INFO_KEYS = DEMONSTRATION_INFO_KEYS


def env_for(task: str, env_kwargs: dict | None = None) -> tuple[str, dict]:
    """(env id, keyword arguments) of a task family or an STL formula."""
    if task in FAMILY_ENV_IDS:
        return FAMILY_ENV_IDS[task], dict(env_kwargs or {})
    return FORMULA_ENV_ID, {"task": task, **(env_kwargs or {})}


def make_policy(spec: str):
    """``policy_for(env) -> predict(obs)``, called after each reset: ``"ppc"`` (the paper's leader
    for the episode's task) or the folder of a model saved by train/train_leader.py."""
    if spec == "ppc":
        from .envs import baseline_leader

        return baseline_leader
    from .envs.learned import load_leader

    predict, _ = load_leader(spec)
    return lambda env: predict


#: how each kept info is stored
_INFO_TYPES = {"t": np.float64, "robustness": np.float64, "robustness_final": np.bool_}


def _infos(info: dict) -> dict:
    return {key: _INFO_TYPES[key](info[key]) for key in INFO_KEYS}


def demonstration_buffer(demo, episode_id: int | None = None):
    """A recorded :class:`coopenv.teleop.Demonstration` (with its infos) as a Minari
    ``EpisodeBuffer``; a run cut short (neither terminated nor truncated) is marked truncated."""
    require("minari", purpose="a Minari episode buffer")
    from minari.data_collector import EpisodeBuffer

    if demo.infos is None:
        raise ValueError("demo: a demonstration without its step infos (recorded without reset_info)")
    if len(demo) == 0:
        raise ValueError("demo: an empty demonstration")
    truncations = [bool(v) for v in demo.truncations]
    if not (demo.terminations[-1] or truncations[-1]):
        truncations[-1] = True  # the run ended before the episode did
    observations = [*demo.observations, demo.next_observations[-1]]
    infos = {key: np.asarray(demo.infos[key], _INFO_TYPES[key]) for key in INFO_KEYS}
    return EpisodeBuffer(id=episode_id, seed=demo.seed, observations=list(observations),
                         actions=list(np.asarray(demo.actions)),  # as the env stepped them
                         rewards=[float(r) for r in demo.rewards], terminations=[bool(v) for v in demo.terminations],
                         truncations=truncations, infos={k: list(v) for k, v in infos.items()})


def episode_buffer(env, policy_for, seed: int, episode_id: int = 0):
    """One episode from ``reset(seed=seed)`` as a Minari ``EpisodeBuffer`` (see the module's
    docstring for what it holds)."""
    require("minari", purpose="a Minari episode buffer")
    from minari.data_collector import EpisodeBuffer

    obs, info = env.reset(seed=seed)
    predict = policy_for(env)
    space = env.action_space
    observations, actions, rewards, terminations, truncations = [obs], [], [], [], []
    infos = {key: [value] for key, value in _infos(info).items()}
    done = False
    while not done:
        action = np.clip(np.asarray(predict(obs), dtype=space.dtype), space.low, space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        terminations.append(bool(terminated))
        truncations.append(bool(truncated))
        for key, value in _infos(info).items():
            infos[key].append(value)
        done = terminated or truncated
    return EpisodeBuffer(id=episode_id, seed=int(seed), observations=observations, actions=actions, rewards=rewards,
                         terminations=terminations, truncations=truncations, infos=infos)


_JOB: dict = {}  # the collecting process's env and policy (one per forked process)


def _collect_one(request):
    env_id, env_kwargs, policy, seed, episode_id = request
    if _JOB.get("key") != (env_id, json.dumps(env_kwargs, sort_keys=True), policy):
        import gymnasium as gym

        import coopenv  # noqa: F401  (registers the environments)

        if "env" in _JOB:
            _JOB["env"].close()
        _JOB.update(key=(env_id, json.dumps(env_kwargs, sort_keys=True), policy),
                    env=gym.make(env_id, **env_kwargs), policy=make_policy(policy))
        one_thread()  # (a model's loading imported torch)
    return episode_buffer(_JOB["env"], _JOB["policy"], seed, episode_id)


def collect_buffers(env_id: str, env_kwargs: dict, policy: str, seeds, jobs: int = 1, progress: bool = True) -> list:
    """The episodes of ``seeds`` (in order) as EpisodeBuffers, in ``jobs`` forked processes."""
    from tqdm.auto import tqdm

    requests = [(env_id, env_kwargs, policy, int(s), i) for i, s in enumerate(seeds)]
    bar = tqdm(total=len(requests), desc="collect", unit="episode", disable=not progress)
    out = []
    if jobs == 1:
        one_thread()
        for r in requests:
            out.append(_collect_one(r))
            bar.update()
    else:
        with multiprocessing.get_context("fork").Pool(min(jobs, len(requests)), initializer=one_thread) as pool:
            for buf in pool.imap(_collect_one, requests, chunksize=1):
                out.append(buf)
                bar.update()
    bar.close()
    if "env" in _JOB:  # collected here (jobs 1): the env goes with this call
        _JOB.pop("env").close()
        _JOB.clear()
    return out


def collect(policy: str, task: str = "reach", episodes: int = 200, dataset_id: str | None = None, *,
            env_kwargs: dict | None = None, seed_start: int = 0, jobs: int = 1, progress: bool = True,
            append: bool = False):
    """Collects ``episodes`` episodes (reset seeds ``seed_start``, ``seed_start + 1``...) acted by
    ``policy`` (see :func:`make_policy`) on ``task`` into the Minari dataset ``dataset_id``
    (default ``coopenv/{task}-{policy}-v0``; a new one, or with ``append`` episodes added to an
    existing one). Returns the MinariDataset."""
    from .validation import check_int

    check_int("episodes", episodes, low=1)
    check_int("jobs", jobs, low=1)
    check_int("seed_start", seed_start, low=0)
    env_id, kwargs = env_for(task, env_kwargs)
    if dataset_id is None:
        name = "ppc" if policy == "ppc" else Path(policy).name
        dataset_id = f"coopenv/{task if task in FAMILY_ENV_IDS else 'formula'}-{name}-v0"
    make_policy(policy)  # a bad model folder fails here, before any episode runs
    _existing_target(dataset_id, env_id, kwargs, append)  # refused before any episode runs
    buffers = collect_buffers(env_id, kwargs, policy, range(seed_start, seed_start + episodes), jobs, progress)
    description = (f"CoopManip episodes of the leader's view acted by {policy!r}; reset seeds from {seed_start}; "
                   f"infos: {', '.join(INFO_KEYS)}")
    return write_episodes(dataset_id, env_id, kwargs, buffers, algorithm_name=str(policy), description=description,
                          append=append)


def write_episodes(dataset_id: str, env_id: str, env_kwargs: dict, buffers: list, *, algorithm_name: str,
                   description: str, append: bool = True):
    """``buffers`` into the Minari dataset ``dataset_id`` of ``env_id`` with ``env_kwargs``: a new
    dataset, or (``append``) episodes added to an existing one of the same env. Returns it."""
    import gymnasium as gym

    require("minari", "h5py", purpose="a Minari dataset")
    import minari

    import coopenv  # noqa: F401  (registers the environments)

    dataset = _existing_target(dataset_id, env_id, env_kwargs, append)
    if dataset is not None:
        first = dataset.total_episodes
        dataset.storage.update_episodes([_renumbered(b, first + i) for i, b in enumerate(buffers)])
        return minari.load_dataset(dataset_id)
    import warnings
    from dataclasses import replace

    registered = gym.spec(env_id)
    spec = replace(registered, kwargs={**registered.kwargs, **env_kwargs})  # recover_environment() makes this
    with warnings.catch_warnings():  # Minari asks every dataset for a contact e-mail; a local one has none
        warnings.filterwarnings("ignore", message=".*author_email.*", category=UserWarning)
        return minari.create_dataset_from_buffers(
            dataset_id=dataset_id, buffer=[_renumbered(b, i) for i, b in enumerate(buffers)], env=spec,
            eval_env=spec, algorithm_name=algorithm_name, description=description, author="coopenv",
        )


def _existing_target(dataset_id: str, env_id: str, env_kwargs: dict, append: bool):
    """The existing dataset ``dataset_id`` episodes would go into, or None if there is none;
    ValueError if it exists and ``append`` is off, or was recorded on another env."""
    import minari

    if dataset_id not in minari.list_local_datasets():
        return None
    if not append:
        raise ValueError(f"dataset {dataset_id!r} exists: give append=True (--append) or another id")
    dataset = minari.load_dataset(dataset_id)
    check_same_env(dataset, env_id, env_kwargs)
    return dataset


def _renumbered(buf, episode_id: int):
    from dataclasses import replace

    return replace(buf, id=episode_id)


def check_same_env(dataset, env_id: str, kwargs: dict) -> None:
    """ValueError unless ``dataset`` was recorded on ``env_id`` with ``kwargs`` (appending)."""
    spec = dataset.spec.env_spec
    if spec is None or spec.id != env_id or any(spec.kwargs.get(k) != v for k, v in kwargs.items()):
        raise ValueError(f"the dataset was recorded on {getattr(spec, 'id', None)!r} {getattr(spec, 'kwargs', {})}, "
                         f"not on {env_id!r} {kwargs}")


def replay(dataset, episode_indices=None) -> int:
    """Replays episodes of ``dataset`` (a MinariDataset or its id) through
    ``recover_environment()``: from ``reset(seed=episode seed)``, its actions; returns how many it
    replayed, and raises AssertionError at the first observation that differs."""
    import minari

    import coopenv  # noqa: F401  (registers the environments)

    if isinstance(dataset, str):
        dataset = minari.load_dataset(dataset)
    env = dataset.recover_environment()
    count = 0
    try:
        for ep in dataset.iterate_episodes(episode_indices):
            seed = _episode_seed(dataset, ep.id)
            obs, _ = env.reset(seed=seed)
            if not np.array_equal(obs, ep.observations[0]):
                raise AssertionError(f"episode {ep.id}: the first observation differs")
            for t, action in enumerate(ep.actions):
                obs, *_ = env.step(action)
                if not np.array_equal(obs, ep.observations[t + 1]):
                    raise AssertionError(f"episode {ep.id}: the observation after step {t} differs")
            count += 1
    finally:
        env.close()
    return count


def _episode_seed(dataset, episode_id: int) -> int:
    meta = next(iter(dataset.storage.get_episode_metadata([episode_id])))
    if "seed" not in meta:
        raise ValueError(f"episode {episode_id} has no reset seed: it cannot be replayed")
    return int(meta["seed"])


def episode_seeds(dataset) -> list[int]:
    """The reset seed of every episode of ``dataset``."""
    return [int(m["seed"]) for m in dataset.storage.get_episode_metadata(range(dataset.total_episodes))]


# ------------------------------------------------------------------------------ command line

def main(argv=None) -> int:
    from .cli import nonnegative_int, positive_int

    ap = argparse.ArgumentParser(prog="python -m coopenv.datasets", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect", help="collect episodes into a Minari dataset")
    c.add_argument("--policy", default="ppc", help="ppc, or the folder of a model saved by train/train_leader.py")
    c.add_argument("--task", default="reach", help=f"a task family {sorted(FAMILY_ENV_IDS)} or an STL formula")
    c.add_argument("--episodes", type=positive_int, default=200)
    c.add_argument("--seed-start", type=nonnegative_int, default=0, help="first reset seed (training seeds < 10000)")
    c.add_argument("--out", default=None, help="the dataset id (default coopenv/{task}-{policy}-v0)")
    c.add_argument("--env-kwargs", default="{}", help="JSON keyword arguments of the env (e.g. physics_hz)")
    c.add_argument("--jobs", type=positive_int, default=1, help="episodes in parallel processes (default 1)")
    c.add_argument("--append", action="store_true", help="add the episodes to an existing dataset")
    c.add_argument("--no-progress", action="store_true")
    r = sub.add_parser("replay", help="replay a dataset's episodes and check every observation")
    r.add_argument("dataset")
    r.add_argument("--episodes", type=positive_int, default=None, help="only the first N episodes")
    sub.add_parser("list", help="the local datasets")
    args = ap.parse_args(argv)
    try:
        require("minari", "h5py", purpose=f"python -m coopenv.datasets {args.command}")
    except MissingExtra as exc:
        ap.error(str(exc))
    if args.command == "collect":
        try:
            kwargs = json.loads(args.env_kwargs)
            if not isinstance(kwargs, dict):
                raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
            import time

            t0 = time.perf_counter()
            dataset = collect(args.policy, args.task, args.episodes, args.out, env_kwargs=kwargs,
                              seed_start=args.seed_start, jobs=args.jobs, progress=not args.no_progress,
                              append=args.append)
        except ValueError as exc:
            ap.error(str(exc))
        print(json.dumps({"dataset_id": dataset.spec.dataset_id, "episodes": dataset.total_episodes,
                          "steps": dataset.total_steps, "wall_seconds": time.perf_counter() - t0}, indent=2))
    elif args.command == "replay":
        import minari

        dataset = minari.load_dataset(args.dataset)
        n = dataset.total_episodes if args.episodes is None else min(args.episodes, dataset.total_episodes)
        print(f"{replay(dataset, range(n))} episodes replayed: every observation identical")
    else:
        import minari

        for dataset_id, meta in minari.list_local_datasets().items():
            print(f"{dataset_id}: {meta.get('total_episodes')} episodes, {meta.get('total_steps')} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())

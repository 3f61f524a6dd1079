"""PPO rollouts collected by worker processes that run the policy themselves.

Stable-Baselines3's ``SubprocVecEnv`` steps the environments in lock step with the learner: at
every env step the learner runs the policy, sends the actions, and waits for the slowest worker;
while it trains, the workers wait. On two cores that used ~0.4 of what the environment alone runs
(``python -m coopenv.bench --only sb3_training_efficiency``). Here each worker process owns
``envs_per_worker`` environments and a copy of the policy's weights, and collects a whole
rollout segment (``n_steps`` per env) without a round trip per step; the learner gathers the
segments, updates the observation and return statistics, fills SB3's ``RolloutBuffer`` exactly
as :meth:`OnPolicyAlgorithm.collect_rollouts` does (the same timeout bootstrap, the same
callbacks at every step) and trains.

What changes against SB3's own loop, and why it is sound:

- **Observation normalisation** uses the statistics as they were when the segment began (SB3
  updates them at every step, before normalising). The statistics are updated from the segment's
  raw observations afterwards (the same running moments: the update of one batch equals the
  sequence of per-step updates).
- **Reward normalisation** divides a segment's rewards by the return statistics updated with that
  segment's discounted returns (SB3: updated step by step). The returns are kept per env across
  segments as ``VecNormalize`` keeps them.
- **Exploration noise** comes from one generator per environment, seeded from the env's seed, so a
  run gives the same leader for any split of its envs over workers (a test checks 1 x 2 against
  2 x 1) and on any machine, whatever its speed.
- Each worker limits BLAS (and OpenMP) to one thread (threadpoolctl): with one worker per core, a
  library's helper threads only take time from the other workers (measured: ~0.6 s of spinning a
  worker per 10 segments, ``python train/throughput.py``).
- With ``overlap=True`` the workers collect the next segment while the learner trains on the last
  one, so the behaviour policy lags the learner by one update (as in APPO or Sample Factory; PPO's
  ratio is then taken against the policy that acted, whose log-probabilities the segment carries).
  Each worker starts its next segment as soon as it has handed in the last, not when the slowest
  worker has: the next segment's request (the weights, and the observation statistics as they were
  before the last segment came in, so one segment older than without overlap) is made before the
  last segment is gathered. Off by default in :class:`SegmentPPO`; the committed configs turn it on.

:class:`WorkerPool` is also an ordinary SB3 ``VecEnv`` (``step``, ``reset``, ``env_method``...), so
evaluation and callbacks see nothing unusual; :class:`SegmentPPO` is PPO with
:meth:`collect_rollouts` taken from the pool when its env is one (any other VecEnv: SB3's loop).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_for_any

import numpy as np

from coopenv.validation import check_int

# ------------------------------------------------------------------------------ the policy, in numpy

_ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, 0.0)}


@dataclass
class NumpyGaussianPolicy:
    """The forward pass of an SB3 ``ActorCriticPolicy`` with a flat observation, MLP heads and a
    diagonal Gaussian (``MlpPolicy`` on a Box), in float32 numpy: ~10 us a call where the torch
    module takes ~200 us, next to a ~1.7 ms env step.

    ``pi`` and ``vf`` are lists of (weight, bias, activation name or None) layers, ending with
    the action and value heads."""

    pi: list
    vf: list
    log_std: np.ndarray

    @classmethod
    def from_sb3(cls, policy) -> NumpyGaussianPolicy:
        from stable_baselines3.common.distributions import DiagGaussianDistribution
        from stable_baselines3.common.torch_layers import FlattenExtractor

        if not isinstance(policy.action_dist, DiagGaussianDistribution) or policy.use_sde or policy.squash_output:
            raise TypeError("NumpyGaussianPolicy needs a diagonal Gaussian policy, got "
                            f"{type(policy.action_dist).__name__}")
        if not isinstance(policy.features_extractor, FlattenExtractor):
            raise TypeError("NumpyGaussianPolicy needs a FlattenExtractor, got "
                            f"{type(policy.features_extractor).__name__}")

        def layers(sequential, head):
            out, modules = [], [*sequential, head]
            for m in modules:
                name = type(m).__name__
                if name == "Linear":
                    out.append([m.weight.detach().cpu().numpy().T.astype(np.float32).copy(),
                                m.bias.detach().cpu().numpy().astype(np.float32).copy(), None])
                elif name in _ACTIVATIONS and out:
                    out[-1][2] = name
                else:
                    raise TypeError(f"NumpyGaussianPolicy: unsupported layer {name}")
            return out

        return cls(pi=layers(policy.mlp_extractor.policy_net, policy.action_net),
                   vf=layers(policy.mlp_extractor.value_net, policy.value_net),
                   log_std=policy.log_std.detach().cpu().numpy().astype(np.float32).copy())

    @staticmethod
    def _run(layers, x: np.ndarray) -> np.ndarray:
        for w, b, act in layers:
            x = x @ w + b
            if act is not None:
                x = _ACTIVATIONS[act](x)
        return x

    def mean(self, obs: np.ndarray) -> np.ndarray:
        return self._run(self.pi, obs)

    def value(self, obs: np.ndarray) -> np.ndarray:
        return self._run(self.vf, obs)[:, 0]

    def mean_rows(self, obs: np.ndarray) -> np.ndarray:
        """:meth:`mean`, one row at a time: a matrix product's last bits depend on how many rows
        it holds, and a run must not depend on how its envs are split over workers."""
        return np.concatenate([self._run(self.pi, obs[i:i + 1]) for i in range(len(obs))])

    def value_rows(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([self._run(self.vf, obs[i:i + 1])[:, 0] for i in range(len(obs))])

    def log_prob(self, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """The diagonal Gaussian's log density, summed over the action's entries (SB3's ``log_prob``)."""
        std = np.exp(self.log_std)
        z = (actions - mean) / std
        return np.sum(-0.5 * z * z - self.log_std - 0.5 * np.log(2.0 * np.pi), axis=-1, dtype=np.float32)


@dataclass(frozen=True)
class ObsNormalizer:
    """``VecNormalize``'s observation normalisation, frozen for one segment."""

    mean: np.ndarray
    var: np.ndarray
    clip: float
    epsilon: float

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip, self.clip)


# ------------------------------------------------------------------------------ the worker

def _noise_generator(seed: int | None) -> np.random.Generator:
    return np.random.default_rng(None if seed is None else [int(seed), 0x5EED])


class _Segments:
    """A worker's environments (stepped in turn, reset when an episode ends, as SB3's VecEnvs
    do) and its side of a segment."""

    def __init__(self, env_fns):
        self.envs = [fn() for fn in env_fns]
        k = len(self.envs)
        self.observation_space, self.action_space = self.envs[0].observation_space, self.envs[0].action_space
        self.obs = None
        self.starts = np.ones(k, dtype=bool)
        self.returns = np.zeros(k)
        self.noise = [_noise_generator(None) for _ in range(k)]

    def reset(self, seeds):
        if seeds is not None:
            self.noise = [_noise_generator(s) for s in seeds]
        seeds = seeds if seeds is not None else [None] * len(self.envs)
        self.obs = np.stack([env.reset(seed=s)[0] for env, s in zip(self.envs, seeds)])
        self.starts[:] = True
        self.returns[:] = 0.0
        return self.obs

    def step(self, actions):
        """SB3's VecEnv step: (obs, rewards, dones, infos), an ended episode's last observation in
        its info as ``terminal_observation`` and the env reset."""
        out_obs, rewards, dones, infos = [], np.empty(len(self.envs), np.float32), np.empty(len(self.envs), bool), []
        for i, env in enumerate(self.envs):
            obs, reward, terminated, truncated, info = env.step(actions[i])
            dones[i] = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if dones[i]:
                info["terminal_observation"] = obs
                obs, _ = env.reset()
            out_obs.append(obs)
            rewards[i] = reward
            infos.append(info)
        self.obs = np.stack(out_obs)
        return self.obs, rewards, dones, infos

    def collect(self, policy: NumpyGaussianPolicy, normalize, n_steps: int, gamma: float, return_gamma: float):
        k = len(self.envs)
        space = self.action_space
        low, high = space.low, space.high
        obs_dim = self.obs.shape[1:]
        seg = {
            "raw_obs": np.empty((n_steps, k, *obs_dim), np.float32),
            "obs": np.empty((n_steps, k, *obs_dim), np.float32),
            "actions": np.empty((n_steps, k, *space.shape), np.float32),
            "values": np.empty((n_steps, k), np.float32),
            "log_probs": np.empty((n_steps, k), np.float32),
            "rewards": np.empty((n_steps, k), np.float32),
            "returns": np.empty((n_steps, k)),
            "starts": np.empty((n_steps, k), bool),
            "dones": np.empty((n_steps, k), bool),
            "bootstrap": np.zeros((n_steps, k), np.float32),
            "infos": [],
        }
        std = np.exp(policy.log_std)
        means = np.empty((n_steps, k, *space.shape), np.float32)
        for t in range(n_steps):
            raw = self.obs
            obs = seg["obs"][t]
            obs[...] = normalize(raw) if normalize is not None else raw
            mean = means[t]
            mean[...] = policy.mean_rows(obs)  # one row at a time: the same bits for any split
            actions = seg["actions"][t]
            for i, g in enumerate(self.noise):
                actions[i] = mean[i] + std * g.standard_normal(mean.shape[1], dtype=np.float32)
            new_obs, rewards, dones, infos = self.step(np.clip(actions, low, high))
            self.returns = self.returns * return_gamma + rewards
            seg["returns"][t] = self.returns
            if dones.any():
                self.returns[dones] = 0.0
                for i in np.flatnonzero(dones):
                    info = infos[i]
                    if info.get("terminal_observation") is not None and info.get("TimeLimit.truncated", False):
                        terminal = np.asarray(info["terminal_observation"])[None]
                        terminal = (normalize(terminal) if normalize is not None else terminal).astype(np.float32)
                        seg["bootstrap"][t, i] = gamma * policy.value(terminal)[0]
            seg["raw_obs"][t] = raw
            seg["rewards"][t], seg["starts"][t], seg["dones"][t] = rewards, self.starts, dones
            seg["infos"].append([{key: info[key] for key in ("episode", "is_success", "cost") if key in info}
                                 for info in infos])
            self.obs, self.starts = new_obs, dones
        # values and log-probabilities after the segment, each env's steps as one batch: the
        # same rows whatever the split of envs over workers, so the same bits
        for i in range(k):
            seg["values"][:, i] = policy.value(seg["obs"][:, i])
        seg["log_probs"][...] = policy.log_prob(seg["actions"], means)
        last = (normalize(self.obs) if normalize is not None else self.obs).astype(np.float32)
        seg["last_obs"], seg["last_values"] = self.obs.astype(np.float32), policy.value_rows(last)
        return seg


def _worker(remote, parent_remote, env_fns_wrapper) -> None:
    from stable_baselines3.common.env_util import is_wrapped
    from threadpoolctl import threadpool_limits

    parent_remote.close()
    # One thread per worker: a segment's batched value pass (n_steps rows) is large enough for
    # OpenBLAS to start its helper threads, which then spin on the core the other worker needs.
    threadpool_limits(limits=1)
    worker = _Segments(env_fns_wrapper.var)
    envs = worker.envs
    try:
        while True:
            cmd, data = remote.recv()
            if cmd == "collect":
                remote.send(worker.collect(*data))
            elif cmd == "step":
                remote.send(worker.step(data))
            elif cmd == "reset":
                remote.send(worker.reset(data))
            elif cmd == "get_spaces":
                remote.send((worker.observation_space, worker.action_space))
            elif cmd == "env_method":
                local, name, args, kwargs = data
                remote.send([envs[i].get_wrapper_attr(name)(*args, **kwargs) for i in local])
            elif cmd == "get_attr":
                local, name = data
                remote.send([envs[i].get_wrapper_attr(name) for i in local])
            elif cmd == "set_attr":
                local, name, value = data
                for i in local:
                    setattr(envs[i], name, value)
                remote.send([None] * len(local))
            elif cmd == "is_wrapped":
                local, cls = data
                remote.send([is_wrapped(envs[i], cls) for i in local])
            elif cmd == "render":
                remote.send([env.render() for env in envs])
            elif cmd == "close":
                for env in envs:
                    env.close()
                remote.close()
                break
            else:
                raise NotImplementedError(f"WorkerPool worker: unknown command {cmd!r}")
    except (EOFError, KeyboardInterrupt):
        pass


# ------------------------------------------------------------------------------ the pool

def _vec_env_base():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    return VecEnv


class WorkerPool(_vec_env_base()):
    """``n_workers`` processes, each with ``envs_per_worker`` of the environments made by
    ``env_fns`` (in order: env ``i`` lives on worker ``i // envs_per_worker``). A VecEnv, plus
    :meth:`collect` for whole segments."""

    def __init__(self, env_fns: Sequence[Callable], envs_per_worker: int = 1, start_method: str = "fork"):
        from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper

        check_int("envs_per_worker", envs_per_worker, low=1)
        n = len(env_fns)
        if n == 0 or n % envs_per_worker:
            raise ValueError(f"the number of envs ({n}) must be a positive multiple of envs_per_worker "
                             f"({envs_per_worker})")
        self.envs_per_worker = envs_per_worker
        self.n_workers = n // envs_per_worker
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        for w in range(self.n_workers):
            fns = list(env_fns[w * envs_per_worker:(w + 1) * envs_per_worker])
            remote, work_remote = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(work_remote, remote, CloudpickleWrapper(fns)), daemon=True)
            proc.start()
            work_remote.close()
            self.remotes.append(remote)
            self.processes.append(proc)
        self._pending = False  # a segment under way (overlap)
        self._actions = None
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super().__init__(n, observation_space, action_space)
        self.closed = False

    # -- VecEnv
    def _split(self, indices):
        by_worker: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            by_worker.setdefault(i // self.envs_per_worker, []).append(i % self.envs_per_worker)
        return by_worker

    def _ask(self, indices, cmd: str, *payload) -> list:
        self.drain()
        by_worker = self._split(indices)
        for w, local in by_worker.items():
            self.remotes[w].send((cmd, (local, *payload)))
        return [x for w in by_worker for x in self.remotes[w].recv()]

    def step_async(self, actions: np.ndarray) -> None:
        self.drain()
        self._actions = np.asarray(actions)

    def step_wait(self):
        k = self.envs_per_worker
        for w, remote in enumerate(self.remotes):
            remote.send(("step", self._actions[w * k:(w + 1) * k]))
        results = [remote.recv() for remote in self.remotes]
        obs = np.concatenate([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        return obs, rewards, dones, infos

    def reset(self):
        self.drain()
        k = self.envs_per_worker
        for w, remote in enumerate(self.remotes):
            seeds = self._seeds[w * k:(w + 1) * k]
            remote.send(("reset", None if all(s is None for s in seeds) else list(seeds)))
        obs = np.concatenate([remote.recv() for remote in self.remotes])
        self._reset_seeds()
        self._reset_options()
        return obs

    def close(self) -> None:
        if self.closed:
            return
        self.drain()
        for remote in self.remotes:
            remote.send(("close", None))
        for proc in self.processes:
            proc.join()
        self.closed = True

    def get_attr(self, attr_name: str, indices=None) -> list:
        return self._ask(indices, "get_attr", attr_name)

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        self._ask(indices, "set_attr", attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        return self._ask(indices, "env_method", method_name, method_args, method_kwargs)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list:
        return self._ask(indices, "is_wrapped", wrapper_class)

    def get_images(self):
        self.drain()
        for remote in self.remotes:
            remote.send(("render", None))
        return [img for remote in self.remotes for img in remote.recv()]

    # -- segments
    def start_collect(self, policy: NumpyGaussianPolicy, normalize, n_steps: int, gamma: float,
                      return_gamma: float) -> None:
        """Every worker starts a segment of ``n_steps`` per env with ``policy`` (see :meth:`collect`)."""
        if self._pending:
            raise RuntimeError("a segment is already under way: finish_collect() first")
        for remote in self.remotes:
            remote.send(("collect", (policy, normalize, n_steps, gamma, return_gamma)))
        self._pending = True

    def finish_collect(self, next_request: tuple | None = None) -> dict:
        """The segment started by :meth:`start_collect`, every array (n_steps, num_envs, ...).
        ``next_request``: :meth:`start_collect`'s arguments for the next segment, which each worker
        then starts as soon as its part of this one has come in (rather than wait for the slowest)."""
        if not self._pending:
            raise RuntimeError("no segment under way: start_collect() first")
        parts: list = [None] * self.n_workers
        waiting = {remote: w for w, remote in enumerate(self.remotes)}
        while waiting:
            for remote in wait_for_any(list(waiting)):
                parts[waiting.pop(remote)] = remote.recv()
                if next_request is not None:
                    remote.send(("collect", next_request))
        self._pending = next_request is not None
        per_env = ("last_obs", "last_values")
        seg = {key: np.concatenate([p[key] for p in parts], axis=1) for key in parts[0]
               if key not in ("infos", *per_env)}
        for key in per_env:
            seg[key] = np.concatenate([p[key] for p in parts])
        seg["infos"] = [[info for p in parts for info in p["infos"][t]] for t in range(len(parts[0]["infos"]))]
        return seg

    def collect(self, policy, normalize, n_steps: int, gamma: float, return_gamma: float) -> dict:
        """A segment of ``n_steps`` steps of every env, acted by ``policy`` on observations
        normalised by ``normalize`` (or raw when None): raw and normalised observations, actions
        (before clipping to the action space), values, log-probabilities, raw rewards, the
        discounted returns (``return_gamma``) for the reward statistics, episode starts, dones,
        ``gamma`` V(terminal observation) for episodes cut by a time limit, the Monitor's episode
        infos, and the last (raw) observations."""
        self.start_collect(policy, normalize, n_steps, gamma, return_gamma)
        return self.finish_collect()

    def drain(self) -> None:
        """Waits for (and drops) a segment under way, so that the pipes are free."""
        if self._pending:
            self.finish_collect()


# ------------------------------------------------------------------------------ PPO on the pool

def _ppo_base():
    from stable_baselines3 import PPO

    return PPO


class SegmentPPO(_ppo_base()):
    """SB3's PPO whose rollouts come from a :class:`WorkerPool` (under an optional
    ``VecNormalize``) in whole segments; with any other VecEnv it is PPO unchanged. A saved
    SegmentPPO loads as PPO. ``overlap``: collect the next segment while training (policy lag
    one update; see the module's notes)."""

    def __init__(self, *args, overlap: bool = False, **kwargs):
        self.overlap = bool(overlap)
        super().__init__(*args, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "overlap"]

    def _pool_and_normalizer(self, env):
        from stable_baselines3.common.vec_env import VecNormalize

        norm = env if isinstance(env, VecNormalize) else None
        inner = norm.venv if norm is not None else env
        return (inner if isinstance(inner, WorkerPool) else None), norm

    def _segment_request(self, norm):
        frozen = None
        if norm is not None and norm.norm_obs:
            frozen = ObsNormalizer(norm.obs_rms.mean.copy(), norm.obs_rms.var.copy(), float(norm.clip_obs),
                                   float(norm.epsilon))
        return_gamma = float(norm.gamma) if norm is not None else self.gamma
        return NumpyGaussianPolicy.from_sb3(self.policy), frozen, return_gamma

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        import torch as th

        pool, norm = self._pool_and_normalizer(env)
        if pool is None or self.use_sde:
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        policy, frozen, return_gamma = self._segment_request(norm)
        request = (policy, frozen, n_rollout_steps, self.gamma, return_gamma)
        if not pool._pending:
            pool.start_collect(*request)
        # overlap: the next segment, with these weights and statistics, started by each worker as
        # soon as it hands in this one, and collected while this one trains
        seg = pool.finish_collect(request if self.overlap else None)
        n_envs = pool.num_envs
        if norm is not None and norm.training:
            if norm.norm_obs:
                norm.obs_rms.update(seg["raw_obs"].reshape(-1, *seg["raw_obs"].shape[2:]))
            if norm.norm_reward:
                norm.ret_rms.update(seg["returns"].reshape(-1))
        rewards_all = norm.normalize_reward(seg["rewards"]) if norm is not None else seg["rewards"].copy()
        rewards_all = rewards_all + seg["bootstrap"]
        if norm is not None:
            norm.old_obs, norm.old_reward = seg["last_obs"], seg["rewards"][-1]
        for t in range(n_rollout_steps):
            new_obs, rewards, dones, infos = seg["obs"][t], rewards_all[t], seg["dones"][t], seg["infos"][t]
            actions = seg["actions"][t]
            self.num_timesteps += n_envs
            callback.update_locals(locals())
            if not callback.on_step():
                pool.drain()
                return False
            self._update_info_buffer(infos, dones)
            rollout_buffer.add(seg["obs"][t], actions, rewards, seg["starts"][t],
                               th.as_tensor(seg["values"][t]), th.as_tensor(seg["log_probs"][t]))
        last = seg["last_obs"]
        self._last_obs = (norm.normalize_obs(last) if norm is not None else last).astype(np.float32)
        self._last_episode_starts = seg["dones"][-1]
        values = th.as_tensor(seg["last_values"])
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=seg["dones"][-1])
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

"""What the RLlib runs, evaluations and clones share: hyperparameter files, the env each run samples,
and the agents' policies (one RLModule a role)."""

from __future__ import annotations

from pathlib import Path

from coopenv.envs.config import ROLES

from .configs import CONFIG_DIR, read_config

__all__ = ["ENV_NAME", "ROLE_SET_CONFIGS", "default_config", "load_config", "policy_for", "parallel_env_for",
           "make_env", "env_config_for", "observation_filter_clip"]

ENV_NAME = "coopmanip_parallel"


#: the packaged config each role set trains with when ``--config`` names none (its task's
#: ``rllib_{task}_{name}.yml``, else ``rllib_{task}.yml``)
ROLE_SET_CONFIGS = {("follower",): "follower", ("leader",): "leader", ("follower", "leader"): "team"}


def default_config(task: str, roles=("follower",)) -> Path:
    """The packaged hyperparameter file a role set trains with on ``task``: the role set's own
    (:data:`ROLE_SET_CONFIGS`: ``rllib_reach_leader.yml`` for ``--roles leader``), else the task's
    ``rllib_{task}.yml``."""
    key = tuple(sorted(set(roles)))
    own = CONFIG_DIR / f"rllib_{task}_{ROLE_SET_CONFIGS[key]}.yml"
    return own if own.is_file() else CONFIG_DIR / f"rllib_{task}.yml"


def load_config(task: str, path: str | None = None, roles=("follower",)) -> dict:
    """The RLlib hyperparameters for ``task``: ``path``, or the role set's packaged file
    (:func:`default_config`), its bases composed (:func:`coopenv.lab.configs.read_config`)."""
    return read_config(Path(path) if path else default_config(task, roles), "training")


def policy_for(agent_id: str, *args, **kwargs) -> str:
    """The policy (RLModule) of an agent: its role, the name before the underscore."""
    role = agent_id.split("_")[0]
    if role not in ROLES:
        raise ValueError(f"agent {agent_id!r} has no role in {ROLES}")
    return role


def parallel_env_for(env_config: dict):
    """The ParallelEnv of an env config: ``coopenv.parallel_env``'s keywords, and
    ``leader_wrapper`` (the features a learned leader observes, :class:`LeaderFeatures`)."""
    import coopenv

    config = dict(env_config)
    leader_wrapper = config.pop("leader_wrapper", None)
    penv = coopenv.parallel_env(**config)
    if leader_wrapper is not None:
        from coopenv.envs.wrappers import LeaderFeatures

        penv = LeaderFeatures(penv, leader_wrapper)
    return penv


def make_env(env_config: dict):
    """RLlib's view of the ParallelEnv (registered as ``coopmanip_parallel``)."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    return ParallelPettingZooEnv(parallel_env_for(env_config))


def env_config_for(task: str, n_followers: int, roles, extra: dict | None = None) -> dict:
    """The ParallelEnv's keywords: the roles that do not learn are driven inside it. Release
    phases (``release`` in ``extra``) are kept only where followers learn: they are what the
    phases teach, and a learned leader would spend those steps idle. ``leader_wrapper`` (the
    features a learned leader observes, :class:`coopenv.envs.wrappers.LeaderFeatures`) is kept only
    where the leader learns, and so are its cost ``leader_role`` and its action ``leader_action``."""
    baseline = tuple(r for r in ROLES if r not in roles)
    extra = dict(extra or {})
    if "follower" not in roles:
        extra.pop("release", None)
    if "leader" not in roles:
        extra.pop("leader_wrapper", None)  # features for a learned leader only
        extra.pop("leader_role", None)  # a learned leader's cost: no leader agent to charge
        extra.pop("leader_action", None)  # a leader agent's action: the PPC inside keeps its wrench
    return {"task": task, "n_followers": n_followers, "baseline_roles": list(baseline), **extra}


def observation_filter_clip(cfg: dict) -> float | None:
    """``observation_filter.clip`` of a hyperparameter dict (None: no filter); a ValueError names
    a bad value."""
    section = cfg.get("observation_filter")
    if section is None or section is False:
        return None
    if section is True:
        section = {}
    if not isinstance(section, dict):
        raise ValueError(f"observation_filter must be true, false or a mapping with 'clip', got {section!r}")
    clip = section.get("clip", 10.0)
    if not isinstance(clip, (int, float)) or isinstance(clip, bool) or not clip > 0:
        raise ValueError(f"observation_filter.clip must be a positive number, got {clip!r}")
    return float(clip)


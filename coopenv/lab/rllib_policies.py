"""Policies out of an RLlib checkpoint of :mod:`coopenv.lab.train_multiagent`, without Ray: each
role's RLModule as ``predict(obs) -> action``, the observations standardised as the run's env
runners did."""

from __future__ import annotations

from pathlib import Path

from coopenv.envs.config import ROLES

from ..extras import require
from .rllib_common import policy_for

__all__ = ["rl_module_dir", "filter_statistics", "observation_filters", "standardised", "module_predictor",
           "load_policies"]

def rl_module_dir(checkpoint: str | Path) -> Path:
    """The folder of an RLlib checkpoint that holds one sub-folder per role's RLModule."""
    from ray.rllib.core import COMPONENT_LEARNER, COMPONENT_LEARNER_GROUP, COMPONENT_RL_MODULE

    return Path(checkpoint) / COMPONENT_LEARNER_GROUP / COMPONENT_LEARNER / COMPONENT_RL_MODULE


def filter_statistics(checkpoint: str | Path) -> dict:
    """``{role: {"mean", "std", "count", "clip"}}``: the MeanStdFilter statistics saved in an RLlib
    checkpoint (``observation_filter``), the agents of one role pooled (followers share one
    policy, so a team of another size reads the same statistics); ``{}`` for a run without the filter."""
    import pickle

    import numpy as np
    from ray.rllib.utils.filter import RunningStat

    connectors = Path(checkpoint) / "env_runner" / "env_to_module_connector"
    files = [connectors / name / "state.pkl" for name in ("PerAgentMeanStdFilter", "MeanStdFilter")]
    file = next((f for f in files if f.is_file()), None)
    if file is None:
        return {}
    with open(file, "rb") as fh:
        state = pickle.load(fh)
    by_role: dict[str, list] = {}
    for agent_id, agent_state in state.items():
        by_role.setdefault(policy_for(agent_id), []).append(agent_state)
    out = {}
    for role, states in by_role.items():
        stats = [RunningStat.from_state(s["running_stats"][0]) for s in states]
        n = np.array([float(st.n) for st in stats])
        if n.sum() < 2:
            raise ValueError(f"checkpoint: the {role} observation filter has seen {int(n.sum())} observations")
        means = np.stack([st.mean for st in stats])
        mean = (n[:, None] * means).sum(axis=0) / n.sum()  # pooled (Chan et al.): the stats of all the role's steps
        sum_sq = sum(st.sum_sq_diff_array for st in stats) + (n[:, None] * (means - mean) ** 2).sum(axis=0)
        std = np.sqrt(np.maximum(sum_sq / (n.sum() - 1.0), 0.0))
        out[role] = {"mean": mean, "std": std, "count": int(n.sum()), "clip": float(states[0]["clip_by_value"])}
    return out


def observation_filters(checkpoint: str | Path) -> dict:
    """``{role: (mean, std, clip)}`` of :func:`filter_statistics`: how the env runners
    standardised each role's observations."""
    return {role: (s["mean"], s["std"], s["clip"]) for role, s in filter_statistics(checkpoint).items()}


def standardised(x, mean, std, clip: float):
    """Observations as RLlib's MeanStdFilter maps them (1e-6 its SMALL_NUMBER), as float32."""
    import numpy as np

    return np.clip((np.asarray(x) - mean) / (std + 1e-6), -clip, clip).astype(np.float32)


def module_predictor(module, standardise=None):
    """``predict(obs) -> action`` of an RLModule: the deterministic action (the Gaussian's mean,
    clipped to [-1, 1]) of the observation standardised by ``(mean, std, clip)`` as RLlib's
    MeanStdFilter does (None: as it is)."""
    import numpy as np
    import torch

    def predict(obs):
        x = np.asarray(obs, dtype=np.float32)
        if standardise is not None:
            x = standardised(x, *standardise)
        with torch.no_grad():
            dist = module.forward_inference({"obs": torch.as_tensor(x)[None]})["action_dist_inputs"][0].numpy()
        mean_action = dist[: dist.shape[0] // 2]
        return np.clip(mean_action.astype(np.float64), -1.0, 1.0)

    return predict


def load_policies(checkpoint: str | Path) -> dict:
    """``{role: predict(obs) -> action}`` from an RLlib checkpoint's RLModules, without Ray: the
    deterministic action (the Gaussian's mean, clipped to [-1, 1]) of the observation standardised
    as the env runners did (:func:`observation_filters`), where the run filtered observations."""
    require("ray", "torch", purpose="an RLlib checkpoint's policies")
    from ray.rllib.core.rl_module.rl_module import RLModule

    # absolute: RLlib reads it through pyarrow's filesystem, which wants a URI or an absolute path
    base = rl_module_dir(Path(checkpoint).resolve())
    if not base.is_dir():
        raise ValueError(f"checkpoint: no RLModules under {base}")
    filters = observation_filters(Path(checkpoint).resolve())
    out = {}
    for module_dir in sorted(p for p in base.iterdir() if p.is_dir() and p.name in ROLES):
        out[module_dir.name] = module_predictor(RLModule.from_checkpoint(module_dir), filters.get(module_dir.name))
    if not out:
        raise ValueError(f"checkpoint: no follower or leader module under {base}")
    return out


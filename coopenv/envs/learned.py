"""Trained leaders as policies: a Stable-Baselines3 model saved by ``train/train_leader.py``
(model.zip, vecnormalize.pkl, run.json) as ``predict(obs) -> action`` on the env's own observation,
so that a learned leader, PPC and a person are interchangeable (evaluation, dataset collection).
Needs stable-baselines3 (``pip install -e .[train]``)."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np

from ..extras import require

__all__ = ["ALGOS", "algo_class", "leader_from_files", "load_leader"]

#: the algorithms a run can be trained with
ALGOS = ("ppo", "sac")


def algo_class(algo: str):
    """The SB3 class of ``algo`` (one of :data:`ALGOS`)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    require("stable_baselines3", purpose="a Stable-Baselines3 leader")
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def leader_from_files(meta: dict, model_path: Path, norm_path: Path | None):
    """``predict(obs) -> action`` for a saved model (and its VecNormalize statistics, if the file
    exists), with the observation wrapper named in ``meta["wrapper"]``: ``predict`` takes the env's
    own (LEADER_LAYOUT) observation and acts deterministically."""
    model = algo_class(meta["algo"]).load(model_path, device="cpu")
    norm = None
    if norm_path is not None and Path(norm_path).is_file():
        with open(norm_path, "rb") as fh:
            norm = pickle.load(fh)
        norm.training = False
    features = None
    if meta.get("wrapper"):
        from .wrappers import WRAPPERS

        features = WRAPPERS[meta["wrapper"]].features

    def predict(obs):
        o = np.asarray(features(obs) if features else obs, dtype=np.float64)[None, :]
        if norm is not None:
            o = norm.normalize_obs(o)
        action, _ = model.predict(o, deterministic=True)
        return action[0]

    return predict


def load_leader(model_dir: str | Path):
    """A trained leader: ``(predict(obs) -> action, metadata)`` from a training output folder
    (model.zip, vecnormalize.pkl, run.json); see :func:`leader_from_files`."""
    d = Path(model_dir)
    if not (d / "run.json").is_file() or not (d / "model.zip").is_file():
        raise ValueError(f"{str(d)!r} holds no model.zip and run.json (a train/train_leader.py output folder)")
    meta = json.loads((d / "run.json").read_text())
    return leader_from_files(meta, d / "model.zip", d / "vecnormalize.pkl"), meta

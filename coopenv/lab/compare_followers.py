"""How far training moved raw-wrench followers from their clone, in newtons.

    python train/compare_followers.py --clone runs/follower_clone \\
        --checkpoints runs/team_finetune_s0/checkpoints/iter_10 runs/team_finetune_s0/checkpoints/iter_20 \\
        --config train/configs/rllib_reach_team_finetune.yml

A raw-wrench follower (``follower_action="wrench"``) carries the 0.05 kg slab with 0.015 of an
action unit of vertical force (0.25 N of its 16 N) and stops it after the leader lets go by a
damping of about 1.4 N s/m per axis (the clone of the paper's law, eq. (12)-(14)). A constant
horizontal force ``b`` left in every follower's policy moves the released slab at about ``|b| / D``
(``D``: one follower's damping; the leader idle, the slab in the grasps), so the release test's
5 cm in 20 s allows a few millinewtons. This script collects the follower observations of the paper's team
beside the PPC leader on ``--seeds`` (training seeds), and reports, for each checkpoint's follower
policy against the clone on the same observations: the per-entry RMS change (N, N m), the mean
change, the mean change where the slab is at rest (the bias a release sees), both policies'
damping, and the release speed that bias implies (a linear estimate). ``--out`` writes it as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from coopenv.cli import positive_int
from coopenv.control.observation import FOLLOWER_LAYOUT
from coopenv.envs.config import EnvConfig
from coopenv.stl import EVAL_SEED_START

from .clone_followers import (
    clone_clip,
    clone_predictor,
    collect_episode,
    collection_config,
    run_config,
)
from .common import map_episodes
from .configs import CONFIG_DIR
from .rllib_policies import load_policies

REST_SPEED = 0.005  # m/s: slower than this the slab counts as at rest (a threshold of this script's)


def wrench_scale(env_config: dict) -> np.ndarray:
    """Newtons (and newton metres) per action unit of each follower wrench entry: the env
    config's :attr:`EnvConfig.follower_limits`."""
    limits = {k: env_config[k] for k in ("follower_force_limit", "follower_moment_limit") if k in env_config}
    return np.array(EnvConfig(**limits).follower_limits, dtype=float)


def damping(actions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """A damper's constant (N s/m) of each horizontal force entry (N): the least-squares slope of
    the force on the object's velocity along the same axis (with an offset), negated."""
    out = []
    for k in (0, 1):
        design = np.c_[velocities[:, k], np.ones(len(velocities))]
        slope, _ = np.linalg.lstsq(design, actions[:, k], rcond=None)[0]
        out.append(-slope)
    return np.array(out)


def compare(reference: np.ndarray, moved: np.ndarray, velocities: np.ndarray, scale: np.ndarray,
            rest_speed: float = REST_SPEED) -> dict:
    """The change from ``reference`` to ``moved`` actions (action units, one row per observation)
    in N and N m: its RMS and mean over every observation, its mean over those where the object
    moves slower than ``rest_speed`` (the force a released slab at rest feels), both policies'
    damping, and the release speed the moved policy's force at rest implies against its own
    damping (``|b| / D`` per axis, every follower alike; ``inf`` where its damping is not positive:
    a push that grows with the speed runs away)."""
    change = (moved - reference) * scale
    at_rest = np.linalg.norm(velocities, axis=1) < rest_speed
    if not at_rest.any():
        raise ValueError(f"rest_speed: no observation slower than {rest_speed} m/s")
    rest = change[at_rest].mean(axis=0)
    own_damping = damping(moved * scale, velocities)
    speed = float(np.linalg.norm(rest[:2] / own_damping)) if np.all(own_damping > 0) else float("inf")
    return {
        "rms_change": np.sqrt((change ** 2).mean(axis=0)).tolist(),
        "mean_change": change.mean(axis=0).tolist(),
        "rest_change": rest.tolist(),
        "rest_samples": int(at_rest.sum()),
        "reference_damping_Ns_per_m": damping(reference * scale, velocities).tolist(),
        "damping_Ns_per_m": own_damping.tolist(),
        "implied_release_speed_m_s": speed,
    }


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clone", required=True, help="a train/clone_followers.py folder")
    ap.add_argument("--checkpoints", nargs="+", required=True, help="RLlib checkpoints with a follower module")
    ap.add_argument("--config", default=str(CONFIG_DIR / "rllib_reach_team_finetune.yml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[9000, 9001], help="training seeds (below 10000)")
    ap.add_argument("--release-seconds", type=float, default=20.0)
    ap.add_argument("--jobs", type=positive_int, default=2)
    ap.add_argument("--out", default=None, help="write the comparison here (JSON)")
    args = ap.parse_args(argv)
    if not args.release_seconds > 0:
        ap.error(f"--release-seconds must be > 0, got {args.release_seconds}")
    held_out = [s for s in args.seeds if not 0 <= s < EVAL_SEED_START]
    if held_out:
        ap.error(f"--seeds: {held_out} are not training seeds (0 to {EVAL_SEED_START - 1})")
    try:
        args.cfg, args.env_config = run_config(args.config, "reach", 2, args.release_seconds)
    except ValueError as exc:
        ap.error(str(exc))
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    followers = {}
    for checkpoint in args.checkpoints:  # every checkpoint read before the episodes run
        policies = load_policies(checkpoint)
        if "follower" not in policies:
            raise ValueError(f"--checkpoints: {checkpoint!r} has no follower module (it holds {sorted(policies)})")
        followers[checkpoint] = policies["follower"]
    config = collection_config(args.env_config, args.release_seconds)
    parts = map_episodes(collect_episode, [(config, s, 0.0) for s in args.seeds], args.jobs)
    obs = np.concatenate([p[0] for p in parts])
    velocities = obs[:, FOLLOWER_LAYOUT.slice("v_o")][:, :3]
    clone = clone_predictor(args.clone, dict(args.cfg.get("model", {})), clone_clip(args.cfg))
    reference = np.array([clone(o) for o in obs])
    scale = wrench_scale(args.env_config)
    report = {"clone": args.clone, "seeds": args.seeds, "observations": int(len(obs)), "checkpoints": {}}
    for checkpoint, follower in followers.items():
        moved = np.array([follower(o) for o in obs])
        row = compare(reference, moved, velocities, scale)
        report["checkpoints"][checkpoint] = row
        print(f"{checkpoint}: RMS change {np.round(row['rms_change'], 3).tolist()} (N, N m); mean change "
              f"{np.round(row['mean_change'], 3).tolist()}, at rest {np.round(row['rest_change'], 3).tolist()}; "
              f"damping {np.round(row['damping_Ns_per_m'], 2).tolist()} N s/m (the clone's "
              f"{np.round(row['reference_damping_Ns_per_m'], 2).tolist()}); implied release speed "
              f"{row['implied_release_speed_m_s']:.4f} m/s", flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

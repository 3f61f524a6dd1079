"""A frame of each task family beyond the paper's fragment, with its markers, PPC leading.

    python docs/task_families.py        # -> docs/task_families.png

For ``avoid``, ``either``, ``until``, ``patrol``, ``slalom``, ``narrow`` and ``dwell`` (training
seed 3 each): the PPC leader on the extended compiler's plan (coopenv.stl.planning) is run to the
middle of its travel, and the scene is drawn from above by pybullet's software renderer: target
regions blue (the active one green), obstacles red, corridor boxes as yellow plates, regions as yellow floor plates, the
object's path so far as small dots. ``narrow`` has no PPC plan: its frame is the start.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

FAMILIES = ("avoid", "either", "until", "patrol", "slalom", "narrow", "dwell")


def frame(family: str, seed: int = 3, fraction: float = 0.6) -> np.ndarray:
    import gymnasium as gym
    import pybullet as pb

    import coopenv  # noqa: F401
    from coopenv.envs import baseline_leader

    env = gym.make(f"CoopManip{family.capitalize()}-v0", render_mode="rgb_array")
    obs, _ = env.reset(seed=seed)
    ep = env.unwrapped.episode
    ppc = baseline_leader(env) if ep.plan is not None else None
    steps = int(fraction * ep.horizon_steps) if ppc is not None else 0
    cid = ep.sim.scene.world.client_id
    dot = pb.createVisualShape(pb.GEOM_SPHERE, radius=0.012, rgbaColor=(0.1, 0.1, 0.1, 1.0), physicsClientId=cid)
    path = []
    for k in range(steps):
        obs, *_ = env.step(ppc(obs))
        if k % 8 == 0:
            path.append(pb.createMultiBody(baseMass=0.0, baseVisualShapeIndex=dot,
                                           basePosition=list(ep.sim.scene.payload.state.p), physicsClientId=cid))
    goals = [np.asarray(g[2]) for g in ep.plan.goals] if ep.plan is not None else []
    centre = 0.5 * (np.asarray(ep.task.start) + np.mean(goals, axis=0)) if goals else np.asarray(ep.task.start)
    image = ep.render_rgb(480, 360, look_at=centre, distance=2.3, yaw=0.0, pitch=-80.0)
    env.close()
    return image


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "task_families.png"), help="the figure (PNG)")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = 4
    rows = -(-len(FAMILIES) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.4 * rows))
    for ax in axes.flat[len(FAMILIES):]:
        ax.axis("off")
    for ax, family in zip(axes.flat, FAMILIES):
        ax.imshow(frame(family))
        ax.set_title(family, fontsize=11)
        ax.axis("off")
    fig.tight_layout()
    out = Path(args.out)
    fig.savefig(out, dpi=80)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Hold the slab: the grasped scene with the actuation layer and constant lifting forces only.

Each follower pushes up with m_o g / N_f at its end-effector, the leader does nothing; the script
reports how far the slab drifts and tilts, and the worst grasp error.

    python baselines/hold_demo.py --seconds 10 [--gui]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from tqdm import tqdm

from coopenv.actuation import Actuator
from coopenv.sim import SceneConfig, WorldConfig, build_scene


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds (default 10)")
    ap.add_argument("--mass", type=float, default=0.05, help="slab mass in kg (default 0.05)")
    ap.add_argument("--followers", type=int, default=2, help="number of followers (default 2)")
    ap.add_argument("--gui", action="store_true", help="open the pybullet GUI")
    args = ap.parse_args(argv)
    scene = build_scene(SceneConfig(n_followers=args.followers, object_mass=args.mass), WorldConfig(gui=args.gui))
    acts = [Actuator(r) for r in scene.robots]
    nf = scene.config.n_followers
    lift = np.array([0.0, 0.0, scene.payload.mass * scene.world.config.gravity / nf, 0.0, 0.0, 0.0])
    p0 = scene.payload.state.p.copy()
    drift = tilt = grasp = 0.0
    steps = int(round(args.seconds / scene.world.time_step))
    for _ in tqdm(range(steps), desc="holding", unit="step", mininterval=0.5):
        for i, a in enumerate(acts):
            a.apply(lift if i < nf else np.zeros(6))
        scene.world.step()
        scene.update()
        ps = scene.payload.state
        drift = max(drift, float(np.linalg.norm(ps.p - p0)))
        tilt = max(tilt, float(np.degrees(np.arccos(np.clip(ps.R[2, 2], -1.0, 1.0)))))
        grasp = max(grasp, max(g.error()[0] for g in scene.grasps))
    scene.close()
    result = {"sim_seconds": args.seconds, "max_drift_m": drift, "max_tilt_deg": tilt, "max_grasp_error_m": grasp}
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()

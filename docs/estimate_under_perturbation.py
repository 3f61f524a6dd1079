"""The followers' weight estimate under a vertical force from outside and under a centre of mass off
the grasps' centre.

    python docs/estimate_under_perturbation.py [--jobs 2]

The reach env (2 followers, seed 10000), the leader's action zero: the slab held at rest for 15 s
while the perturbation acts (coopenv.team.perturbation). For the paper's law (13) (what the reach
and sequence suites run) and the settling band of release 0.3 (``follower_law="band"``), it reads at
the end

* the team's estimate, sum m_hat, against the slab's mass (%): what the followers believe they carry;
* each follower's estimate against the load its grasp carries, f_z,i / g (the vertical force its
  grasp's constraint puts on the slab, Grasp.force_on_object), worst of the followers (%);
* how far the slab has moved vertically from its start (mm).

Writes docs/estimate_under_perturbation.json and prints the table of docs/robustness.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from coopenv.lab.jobs import map_jobs

ROOT = Path(__file__).resolve().parents[1]
GRAVITY = 9.81
SECONDS = 15.0
#: (label, mass kg, perturbation)
CASES = [
    ("no perturbation", 0.05, {}),
    ("push up 0.2 N from t = 3 s", 0.05, {"slab_force": 0.2, "slab_force_direction": (0, 0, 1),
                                          "disturbance_start": 3.0}),
    ("push up 0.2 N from t = 0", 0.05, {"slab_force": 0.2, "slab_force_direction": (0, 0, 1)}),
    ("press down 1 N from t = 3 s", 0.05, {"slab_force": 1.0, "slab_force_direction": (0, 0, -1),
                                           "disturbance_start": 3.0}),
    ("0.25 kg, centre of mass 0.1 m off", 0.25, {"com_offset": 0.1}),
    ("0.25 kg, centre of mass 0.2 m off", 0.25, {"com_offset": 0.2}),
]
LAWS = ("paper", "band")


def run_case(request) -> dict:
    import gymnasium as gym

    import coopenv  # noqa: F401  (registers the environments)
    from coopenv.envs import termination_reason

    label, mass, perturbation, law = request
    perturbation = {**perturbation, "mass_range": (mass, mass)}
    env = gym.make("CoopManipReach-v0", task_seed=10000, follower_law=law, perturbation=perturbation)
    env.reset(seed=10000)
    episode = env.unwrapped.episode
    start = episode.sim.scene.payload.state.p.copy()
    info = {}
    for _ in range(int(SECONDS / episode.config.control_dt)):
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        if terminated or truncated:
            break
    scene = episode.sim.scene
    estimates = np.array(info["mass_estimates"])
    carried = np.array([g.force_on_object()[2] / GRAVITY for g in scene.grasps[:len(estimates)]])
    drift = float(scene.payload.state.p[2] - start[2])
    env.close()
    return {"case": label, "law": law, "mass": mass, "t": info["t"], "termination": termination_reason(info),
            "team_estimate_error": float(estimates.sum() / mass - 1.0),
            "follower_estimate_error": float(np.max(np.abs(estimates - carried)) / (mass / len(estimates))),
            "estimates": estimates.tolist(), "carried": carried.tolist(), "height_change_mm": 1000 * drift}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args(argv)
    rows = map_jobs(run_case, [(label, mass, p, law) for label, mass, p in CASES for law in LAWS], args.jobs)
    (ROOT / "docs" / "estimate_under_perturbation.json").write_text(json.dumps(rows, indent=1) + "\n")
    print("| case | law | sum m_hat vs mass | worst follower vs its grasp's load | height change (mm) |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['law']} | {100 * r['team_estimate_error']:+.1f} % | "
              f"{100 * r['follower_estimate_error']:.1f} % | {r['height_change_mm']:+.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

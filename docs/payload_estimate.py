"""The followers' weight estimate against the load they carry, apart from how the load is shared.

    python docs/payload_estimate.py [--jobs 2]

The paper's Section VI run (paper funnels, the default followers) with 2, 3 and 4 followers and a
0.02 kg slab and one at the team's capacity (:data:`coopenv.team.PAYLOAD_CAPACITY_KG`), 350 s each,
and one run three times as long (1050 s: 3 followers, 0.2 kg; the leader holds the paper's last
target after its 350 s). Every 0.1 s after the learning window (t >= 2 s) it reads

* the estimate error: the followers' mean m_hat against the load they carry,
  (m_o g - f_lz) / (N_f g), f_lz the vertical force the leader's grasp puts on the slab (read from
  the grasp's constraint in the physics engine, Grasp.force_on_object), in % of m_o / N_f: what
  (13) can learn, if the followers' arms produced exactly the wrench the law asks (where they do
  not, as with a slab much lighter than the arms' residual forces, the difference shows here);
* the load-sharing error: the mean m_hat against m_o / N_f, the paper's Fig. 4 figure, which also
  holds the leader's share f_lz / (m_o g) (reported beside it);

and keeps the worst of each over the run, its value at the end and the estimate error's 95th
percentile (of its size). Writes docs/payload_estimate.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from coopenv.control import AdaptiveStiffnessFollower, FollowerConfig, PrescribedPerformanceLeader
from coopenv.control.leader import default_leader_config
from coopenv.lab.jobs import map_jobs
from coopenv.sim import SceneConfig
from coopenv.stl import paper_funnel_schedule
from coopenv.team import PAYLOAD_CAPACITY_KG, CoopSimulation, SimulationConfig

ROOT = Path(__file__).resolve().parents[1]
GRAVITY = 9.81
AFTER_WINDOW = 2.0  # s: the learning window closes by then (FollowerConfig.max_learning_time)


def runs() -> list[tuple[int, float, float]]:
    """(followers, payload kg, duration s) of every run."""
    short = [(nf, m, 350.0) for nf in (2, 3, 4) for m in (0.02, PAYLOAD_CAPACITY_KG[nf])]
    return short + [(3, 0.2, 1050.0)]


def estimate_run(n_followers: int, mass: float, duration: float, every: int = 24) -> dict:
    scene = SceneConfig(n_followers=n_followers, object_mass=mass)
    sim = CoopSimulation(SimulationConfig(scene=scene),
                         followers=[AdaptiveStiffnessFollower(FollowerConfig()) for _ in range(n_followers)])
    leader = PrescribedPerformanceLeader(paper_funnel_schedule(), default_leader_config(True))
    rows: list[tuple[float, float, float, float]] = []

    def record(s: CoopSimulation) -> None:
        if s.time < AFTER_WINDOW:
            return
        m_hat = float(np.mean(s.mass_estimates))
        lift = float(s.scene.grasps[n_followers].force_on_object()[2])
        carried = (mass * GRAVITY - lift) / (n_followers * GRAVITY)
        rows.append((s.time, m_hat, carried, lift / (mass * GRAVITY)))

    result = sim.rollout(int(round(duration / sim.dt)), leader=leader, record=record, record_every=every)
    sim.close()
    t, m_hat, carried, leader_share = (np.array(c) for c in zip(*rows))
    share = mass / n_followers
    estimate = 100.0 * (m_hat - carried) / share
    sharing = 100.0 * (m_hat - share) / share
    worst = int(np.argmax(np.abs(estimate)))
    return {"followers": n_followers, "mass": mass, "duration_s": duration,
            "estimate_error_worst_percent": float(estimate[worst]), "estimate_error_worst_at_s": float(t[worst]),
            "estimate_error_end_percent": float(estimate[-1]),
            "estimate_error_p95_abs_percent": float(np.percentile(np.abs(estimate), 95)),
            "sharing_error_worst_percent": float(sharing[np.argmax(np.abs(sharing))]),
            "sharing_error_end_percent": float(sharing[-1]),
            "leader_share_end_percent": float(100.0 * leader_share[-1]),
            "leader_share_mean_percent": float(100.0 * np.mean(leader_share)),
            "funnel_violations": int(leader.violations), "ended_by": result.reason}


def _job(args):
    return estimate_run(*args)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the weight estimate against the carried load, and the load sharing")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    args = ap.parse_args(argv)
    jobs = runs()
    rows = map_jobs(_job, jobs, args.jobs)
    for r in rows:
        print(json.dumps(r))
    (ROOT / "docs" / "payload_estimate.json").write_text(json.dumps({"runs": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

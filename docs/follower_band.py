"""The followers' weight estimate under lift-and-hold cycles and under a leader that pushes.

    python docs/follower_band.py [--jobs 2]

For the paper's law (13), the settling band of release 0.2 (its centre follows the estimate at all
times) and the default followers, it runs

* **lift-and-hold**: 3 followers, a 0.2 kg slab, the compiled-funnel PPC leader lifting the slab
  by 1 cm ten times (5 s to reach each new height, then 55 s held; ball radius 1 cm, margin
  4 mm): the followers' mean estimate at the end of each hold, as a fraction of m_o / N_f, and
  the height reached;
* **a push**: the default team (2 followers, 0.05 kg: 0.49 N of weight) and a leader that pushes
  straight up for 3 s, then lets go: 1.2 N from t = 0 (no start delay: a learned leader or a
  person), 0.3 N from t = 0 (weaker than the weight: what the followers cannot tell from a lighter
  slab) and 1.2 N from t = 1 s (after the learning window): the slab's speed 7 s and 18 s after it
  let go, the time it is last above 1 mm/s, and the estimate's error against m_o / N_f at the end
  (30 s after the push began).

Writes docs/follower_band.json.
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
from coopenv.stl import compile_funnels, parse
from coopenv.team import TRACE_SIZE, CoopSimulation, SimulationConfig

ROOT = Path(__file__).resolve().parents[1]
LAWS = {
    "paper's law (13)": FollowerConfig.paper_law(),
    "band of release 0.2": FollowerConfig.band_v02(),
    "default followers": FollowerConfig(),
}
START = (0.0, 0.0, 0.4)


def _team(cfg: FollowerConfig, n_followers: int, mass: float) -> CoopSimulation:
    scene = SceneConfig(n_followers=n_followers, object_mass=mass)
    return CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(cfg)
                                                                    for _ in range(n_followers)])


def lift_and_hold(law: str, cycles: int = 10, rise: float = 0.01, reach: float = 5.0, hold: float = 55.0) -> dict:
    """Ten 1 cm lifts, each reached in ``reach`` s and held ``hold`` s, by PPC on compiled funnels."""
    period = reach + hold
    parts = []
    for k in range(1, cycles + 1):
        z = START[2] + k * rise
        ball = f"(norm(p - [0,0,{z:.4f}]) <= 0.01)"
        t0 = (k - 1) * period
        parts += [f"F[{t0 + 0.6:g},{t0 + reach:g}]{ball}", f"G[{t0 + reach:g},{t0 + period:g}]{ball}"]
    schedule = compile_funnels(parse(" & ".join(parts)), START, margin=0.004)
    mass, n_followers = 0.2, 3
    sim = _team(LAWS[law], n_followers, mass)
    leader = PrescribedPerformanceLeader(schedule, default_leader_config(False, 16.0))
    share = mass / n_followers
    per_cycle, heights = [], []
    steps = int(round(period / sim.dt))
    for _ in range(cycles):
        result = sim.rollout(steps, leader=leader)
        per_cycle.append(float(np.mean(sim.mass_estimates) / share))
        heights.append(float(sim.scene.payload.state.p[2] - START[2]))
        if result.reason is not None:
            break
    sim.close()
    return {"law": law, "estimate_over_share": per_cycle, "height_m": heights,
            "funnel_violations": int(leader.violations), "ended_by": result.reason}


#: (force N, from s, until s) of each push
PUSHES = ((1.2, 0.0, 3.0), (0.3, 0.0, 3.0), (1.2, 1.0, 4.0))


class PushThenRelease:
    """A leader that pushes ``force`` N straight up from ``start`` to ``until`` s, else holds no wrench."""

    def __init__(self, force: float = 1.2, start: float = 0.0, until: float = 3.0):
        self.force, self.start, self.until = force, start, until

    def __call__(self, obs) -> np.ndarray:
        return np.array([0.0, 0.0, self.force if self.start <= obs[0] < self.until else 0.0, 0.0, 0.0, 0.0])


def push(law: str, force: float = 1.2, start: float = 0.0, until: float = 3.0) -> dict:
    mass, n_followers = 0.05, 2
    sim = _team(LAWS[law], n_followers, mass)
    n = int(round((start + 30.0) / sim.dt))
    trace = np.full((n + 1, TRACE_SIZE), np.nan)
    result = sim.rollout(n, leader=PushThenRelease(force, start, until), trace=trace)
    m_hat = sim.mass_estimates
    sim.close()
    t, speed = trace[:, 0], np.linalg.norm(trace[:, 7:10], axis=1)
    fast = np.flatnonzero(speed[: result.steps + 1] >= 1e-3)
    at = {s: float(speed[min(int(round(s / sim.dt)), result.steps)]) for s in (until + 7.0, until + 18.0)}
    return {"law": law, "push_N": force, "from_s": start, "until_s": until,
            "speed_7s_after_m_s": at[until + 7.0], "speed_18s_after_m_s": at[until + 18.0],
            "last_above_1mm_s": float(t[fast[-1]]) if len(fast) else 0.0,
            "estimate_error_percent": float(100.0 * (np.mean(m_hat) - mass / n_followers) / (mass / n_followers)),
            "ended_by": result.reason}


def _job(args):
    kind, law, *rest = args
    return lift_and_hold(law) if kind == "lift" else push(law, *rest)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the followers' estimate under lift-and-hold cycles and a push")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--laws", nargs="*", default=list(LAWS), help="which follower laws (default all)")
    args = ap.parse_args(argv)
    jobs = [("lift", law) for law in args.laws] + [("push", law, *p) for p in PUSHES for law in args.laws]
    rows = map_jobs(_job, jobs, args.jobs)
    for r in rows:
        print(json.dumps(r))
    out = {"lift_and_hold": [r for r in rows if "height_m" in r],
           "push": [r for r in rows if "speed_7s_after_m_s" in r]}
    (ROOT / "docs" / "follower_band.json").write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

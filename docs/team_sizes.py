"""The paper's team at other sizes: PPC and the default followers on held-out reach and sequence tasks
with 2, 4, 6 and 8 followers around objects sized for them.

    python docs/team_sizes.py [--episodes 20] [--jobs 2] [--leader-force 16]

Each team carries the box its size fits (:data:`TEAMS`: the paper's slab for two followers, the 1.5 m
beam for four, the 1 m table for six and eight, :mod:`coopenv.sim.objects`) on the first held-out
seeds of the reach and sequence families (``coopenv benchmark``'s per-episode rows, the leader env
with ``n_followers`` and ``object_size`` set), and reads per size: the tasks the planner accepts for
the team (a refusal is the plan asking more force than the leader's ``--leader-force`` may give the
team's mass), the accepted ones PPC satisfies, the failures by reason, and the followers' summed
estimate against the object's mass at the end. Writes docs/team_sizes.json (``--out``) and prints
the table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from coopenv.cli import positive_float, positive_int
from coopenv.lab.benchmark import parse_policy, run_leader_episode
from coopenv.lab.jobs import map_jobs
from coopenv.sim.objects import BEAM_SIZE, PAPER_OBJECT_SIZE, TABLE_SIZE
from coopenv.stl import EVAL_SEED_START

#: (followers, object) of each team measured
TEAMS = ((2, PAPER_OBJECT_SIZE), (4, BEAM_SIZE), (6, TABLE_SIZE), (8, TABLE_SIZE))
FAMILIES = {"reach": "CoopManipReach-v0", "sequence": "CoopManipSequence-v0"}


def _episode(request) -> dict:
    env_id, seed, kwargs = request
    row = run_leader_episode(env_id, seed, parse_policy("ppc"), kwargs)
    row.pop("trace", None)
    return row


def measure(family: str, n_followers: int, size, episodes: int, jobs: int, leader_force: float) -> dict:
    kwargs = {"n_followers": n_followers, "object_size": tuple(size), "leader_force_limit": leader_force}
    requests = [(FAMILIES[family], seed, kwargs) for seed in range(EVAL_SEED_START, EVAL_SEED_START + episodes)]
    t = time.perf_counter()
    rows = map_jobs(_episode, requests, jobs)
    planned = [r for r in rows if "no_baseline" not in r]
    errors = [abs(r["estimate_error"]) for r in planned if r.get("estimate_error") is not None]
    return {
        "family": family, "n_followers": n_followers, "object_size": list(size), "episodes": episodes,
        "leader_force_N": leader_force, "planned": len(planned),
        "satisfied": sum(bool(r["satisfied"]) for r in planned),
        "failures": dict(Counter(r["failure_reason"] for r in planned if r.get("failure_reason"))),
        "estimate_error_median": float(np.median(errors)) if errors else None,
        "estimate_error_max": float(np.max(errors)) if errors else None,
        "wall_seconds": time.perf_counter() - t,
        "refusals": [r["no_baseline"].split(": ")[-1] for r in rows if "no_baseline" in r][:3],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=positive_int, default=20, help="held-out seeds a size and family (default 20)")
    ap.add_argument("--jobs", type=positive_int, default=2)
    ap.add_argument("--leader-force", type=positive_float, default=16.0,
                    help="the leader's force limit in N (default 16, the families')")
    ap.add_argument("--out", default=str(Path(__file__).with_name("team_sizes.json")))
    args = ap.parse_args(argv)
    rows = []
    print("| family | followers | object (m) | planned | satisfied of planned | failures | |sum m_hat / m_o - 1| "
          "median (max) |")
    print("|---|---|---|---|---|---|---|")
    for family in FAMILIES:
        for n_followers, size in TEAMS:
            row = measure(family, n_followers, size, args.episodes, args.jobs, args.leader_force)
            rows.append(row)
            err = (f"{row['estimate_error_median']:.1%} ({row['estimate_error_max']:.1%})"
                   if row["estimate_error_median"] is not None else "-")
            print(f"| {family} | {n_followers} | {'x'.join(f'{v:g}' for v in size)} | {row['planned']}/{args.episodes} "
                  f"| {row['satisfied']}/{row['planned']} | {row['failures'] or '-'} | {err} |", flush=True)
    Path(args.out).write_text(json.dumps({"command": "python docs/team_sizes.py " + " ".join(argv or sys.argv[1:]),
                                          "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The README's finding about the followers' weight estimate: accuracy against vertical reach.

    python docs/vertical_compliance.py [--jobs 2]

For the paper's law (13) at Gamma = 10, the fixed projection of earlier releases ([0, 0.1] kg), the
settling band of release 0.2 and the settling band of the default followers, it runs

* the paper's Section VI simulation (350 s, paper funnels) with 2, 3 and 4 followers and payloads
  from 0.02 kg up to the team's capacity (:data:`coopenv.team.PAYLOAD_CAPACITY_KG`): the weight
  estimate's error against m_o / N_f at the end, funnel violations, how the run ended;
* a commanded lift and a commanded lowering of 10 cm (PPC on compiled funnels, 2 followers, the
  default slab): the height change reached at 20 s and 30 s, and the estimate's error at 30 s.

Writes docs/vertical_compliance.json and docs/vertical_compliance.png.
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
from coopenv.stl import compile_funnels, paper_funnel_schedule, parse
from coopenv.team import PAYLOAD_CAPACITY_KG, TRACE_SIZE, CoopSimulation, SimulationConfig

ROOT = Path(__file__).resolve().parents[1]
LAWS = {
    "paper's law (13), Gamma 10": FollowerConfig.paper_law(),
    "fixed projection [0, 0.1] kg": FollowerConfig.fixed_projection(),
    "settling band of release 0.2": FollowerConfig.band_v02(),
    "settling band (default)": FollowerConfig(),
}
TEAMS = (2, 3, 4)


def payloads(n_followers: int) -> list[float]:
    return [0.02, 0.05, 0.1, 0.2, PAYLOAD_CAPACITY_KG[n_followers]]


def _team(cfg: FollowerConfig, n_followers: int, mass: float) -> CoopSimulation:
    scene = SceneConfig(n_followers=n_followers, object_mass=mass)
    return CoopSimulation(SimulationConfig(scene=scene), followers=[AdaptiveStiffnessFollower(cfg)
                                                                    for _ in range(n_followers)])


def paper_run(law: str, n_followers: int, mass: float) -> dict:
    sim = _team(LAWS[law], n_followers, mass)
    leader = PrescribedPerformanceLeader(paper_funnel_schedule(), default_leader_config(True))
    result = sim.rollout(int(round(350.0 / sim.dt)), leader=leader)
    m_hat = sim.mass_estimates
    sim.close()
    share = mass / n_followers
    return {"law": law, "followers": n_followers, "mass": mass,
            "estimate_error_percent": float(100.0 * (np.mean(m_hat) - share) / share),
            "funnel_violations": int(leader.violations), "ended_by": result.reason}


def height_change(law: str, dz: float) -> dict:
    z = 0.4 + dz
    ball = f"(norm(p - [0,0,{z:g}]) <= 0.05)"
    formula = parse(f"F[0,20]{ball} & G[20,30]{ball}")
    sim = _team(LAWS[law], 2, 0.05)
    leader = PrescribedPerformanceLeader(compile_funnels(formula, (0.0, 0.0, 0.4)), default_leader_config(False, 16.0))
    n = int(round(30.0 / sim.dt))
    trace = np.full((n + 1, TRACE_SIZE), np.nan)
    result = sim.rollout(n, leader=leader, trace=trace)
    m_hat = sim.mass_estimates
    sim.close()
    heights = trace[:, 3]
    at = {s: float(heights[min(int(round(s / sim.dt)), result.steps)] - 0.4) for s in (20.0, 30.0)}
    return {"law": law, "commanded_m": dz, "reached_at_20s_m": at[20.0], "reached_at_30s_m": at[30.0],
            "estimate_error_percent": float(100.0 * (np.mean(m_hat) - 0.025) / 0.025),
            "funnel_violations": int(leader.violations), "ended_by": result.reason}


def _job(args):
    kind, *rest = args
    return paper_run(*rest) if kind == "paper" else height_change(*rest)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="estimate accuracy against vertical reach, per follower law")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--replot", action="store_true", help="redraw the figure from the saved JSON")
    args = ap.parse_args(argv)
    if args.replot:
        saved = json.loads((ROOT / "docs" / "vertical_compliance.json").read_text())
        plot(saved, ROOT / "docs" / "vertical_compliance.png")
        return 0
    jobs = [("paper", law, nf, m) for law in LAWS for nf in TEAMS for m in payloads(nf)]
    jobs += [("height", law, dz) for law in LAWS for dz in (0.1, -0.1)]
    rows = map_jobs(_job, jobs, args.jobs)
    out = {"paper_run": [r for r in rows if "mass" in r], "height": [r for r in rows if "commanded_m" in r]}
    for r in rows:
        print(json.dumps(r))
    (ROOT / "docs" / "vertical_compliance.json").write_text(json.dumps(out, indent=2) + "\n")
    plot(out, ROOT / "docs" / "vertical_compliance.png")
    return 0


def plot(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9.6, 4.0), dpi=100, gridspec_kw={"width_ratios": [3, 2]})
    for i, law in enumerate(LAWS):
        for nf, style in zip(TEAMS, ("-", "--", ":")):
            rows = [r for r in out["paper_run"] if r["law"] == law and r["followers"] == nf]
            ax.plot([r["mass"] for r in rows], [abs(r["estimate_error_percent"]) for r in rows], style,
                    marker="o", color=f"C{i}", label=f"{law}, {nf} followers")
        heights = {r["commanded_m"]: r["reached_at_30s_m"] * 100 for r in out["height"] if r["law"] == law}
        bx.bar([i - 0.18, i + 0.18], [heights[0.1], -heights[-0.1]], width=0.34, color=f"C{i}",
               hatch=None, edgecolor="k")
    ax.axhline(10.0, color="grey", lw=0.8, ls=":")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_ylim(0, 2e4)
    ax.set_xlabel("payload (kg)")
    ax.set_ylabel("|estimate error| at 350 s (% of m_o / N_f)")
    ax.set_title("The paper's run: weight estimate", fontsize=9)
    ax.legend(fontsize=6, ncol=1, loc="upper right")
    bx.axhline(10.0, color="grey", lw=0.8, ls="--")
    bx.set_xticks(range(len(LAWS)), ["paper's law", "fixed projection", "band 0.2", "band (default)"], fontsize=7)
    bx.set_ylabel("height change at 30 s (cm; left lift, right lowering)")
    bx.set_ylim(0, 11)
    bx.set_title("10 cm commanded", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())

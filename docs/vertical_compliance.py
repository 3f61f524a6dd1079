"""The README's finding about the paper's adaptive law (13): weight estimate against vertical reach.

    python docs/vertical_compliance.py

For the paper's law at a few adaptation gains Gamma, and for our projected variant (the default
followers), it runs

* the paper's Section VI simulation (350 s, paper funnels): the weight estimate's error against
  m_o / N_f at the end, funnel violations, how the run ended;
* a commanded lift and a commanded lowering of 10 cm (PPC on compiled funnels, within the
  leader's vertical force limit): the height change the team reached after 20 s and after 30 s.

Writes docs/vertical_compliance.json and docs/vertical_compliance.png.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from coopenv.control import AdaptiveStiffnessFollower, FollowerConfig, PrescribedPerformanceLeader
from coopenv.control.leader import default_leader_config
from coopenv.stl import compile_funnels, paper_funnel_schedule, parse
from coopenv.team import TRACE_SIZE, CoopSimulation, SimulationConfig

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = {
    "paper law, Gamma 0.1": FollowerConfig.paper_law(adaptation_gain=0.1),
    "paper law, Gamma 1": FollowerConfig.paper_law(adaptation_gain=1.0),
    "paper law, Gamma 10": FollowerConfig.paper_law(adaptation_gain=10.0),
    "projected (ours), Gamma 1": FollowerConfig(adaptation_gain=1.0),
    "projected (ours), Gamma 10 (default)": FollowerConfig(),
}
SHARE = 0.05 / 2  # the default slab's m_o / N_f


def paper_run(cfg: FollowerConfig) -> dict:
    sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower(cfg) for _ in range(2)])
    leader = PrescribedPerformanceLeader(paper_funnel_schedule())
    result = sim.rollout(int(round(350.0 / sim.dt)), leader=leader)
    m_hat = sim.mass_estimates
    sim.close()
    return {
        "estimate_error_percent": float(100.0 * (np.mean(m_hat) - SHARE) / SHARE),
        "funnel_violations": int(leader.violations),
        "ended_by": result.reason,
    }


def height_change(cfg: FollowerConfig, dz: float) -> dict:
    z = 0.4 + dz
    formula = parse(f"F[0,20](norm(p - [0,0,{z:g}]) <= 0.05) & G[20,30](norm(p - [0,0,{z:g}]) <= 0.05)")
    sim = CoopSimulation(SimulationConfig(), followers=[AdaptiveStiffnessFollower(cfg) for _ in range(2)])
    leader = PrescribedPerformanceLeader(compile_funnels(formula, (0.0, 0.0, 0.4)), default_leader_config(False, 16.0))
    n = int(round(30.0 / sim.dt))
    trace = np.full((n + 1, TRACE_SIZE), np.nan)
    result = sim.rollout(n, leader=leader, trace=trace)
    sim.close()
    heights = trace[:, 3]
    at = {s: float(heights[min(int(round(s / sim.dt)), result.steps)] - 0.4) for s in (20.0, 30.0)}
    return {"reached_at_20s_m": at[20.0], "reached_at_30s_m": at[30.0], "ended_by": result.reason}


def main() -> int:
    rows = {}
    for name, cfg in VARIANTS.items():
        row = {"adaptation_gain": cfg.adaptation_gain, "estimate_bounds": cfg.estimate_bounds,
               "paper_run": paper_run(cfg), "lift_10cm": height_change(cfg, 0.1),
               "lower_10cm": height_change(cfg, -0.1)}
        rows[name] = row
        print(name, json.dumps(row), flush=True)
    (ROOT / "docs" / "vertical_compliance.json").write_text(json.dumps(rows, indent=2) + "\n")
    plot(rows, ROOT / "docs" / "vertical_compliance.png")
    return 0


def plot(rows: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    for i, (name, row) in enumerate(rows.items()):
        err = abs(row["paper_run"]["estimate_error_percent"])
        up, down = row["lift_10cm"]["reached_at_30s_m"] * 100, -row["lower_10cm"]["reached_at_30s_m"] * 100
        color = f"C{i}"
        ax.scatter([err], [up], marker="^", color=color, s=60)
        ax.scatter([err], [down], marker="v", color=color, s=60)
        ax.annotate(name, (err, max(up, down)), textcoords="offset points",
                    xytext=(6, 4 if i % 2 == 0 else -14), fontsize=7, color=color)
    ax.axhline(10.0, color="grey", lw=0.8, ls="--")
    ax.set_xlim(-5, 120)
    ax.set_ylim(0, 12.5)
    ax.set_xlabel("|weight estimate error| at the end of the paper run (% of m_o / N_f)")
    ax.set_ylabel("height change held at 30 s (cm; ^ lift, v lower)")
    ax.set_title("The paper's law (13): estimate accuracy against vertical reach (10 cm asked)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())

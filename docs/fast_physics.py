"""The fast physics mode's fidelity: 120 Hz against the default 240 Hz, on what matters.

    python docs/fast_physics.py [--jobs 2] [--episodes 100] [--model RUN_DIR ...]

At each rate of :data:`coopenv.sim.PHYSICS_RATES` it runs

* the paper's Section VI simulation (``baselines/ppc_leader.py``, 350 s): STL robustness, funnel
  violations, the followers' weight estimate against m_o / N_f, the largest grasp position error,
  the real-time factor;
* PPC on the held-out reach and sequence tasks (seeds 10000 and up, ``train/evaluate.py``'s
  episodes, 16 N / 2 N m): satisfaction with its Wilson interval, robustness, failures (a torn
  grasp is one), wall seconds per episode;
* with ``--model``, each trained leader on the held-out reach tasks at both rates (a leader
  trained at 120 Hz evaluated at 240 Hz: does it transfer?).

Writes docs/fast_physics.json and prints the table docs/speed.md shows.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from coopenv.cli import positive_int
from coopenv.sim import PHYSICS_RATES

ROOT = Path(__file__).resolve().parents[1]

TASKS = {"reach": "CoopManipReach-v0", "sequence": "CoopManipSequence-v0"}


def paper_run(physics_hz: int) -> dict:
    from coopenv.lab import ppc_leader

    with tempfile.TemporaryDirectory() as out:
        args = ppc_leader.parse_args(["--no-plots", "--physics-hz", str(physics_hz), "--out", out])
        s = ppc_leader.run(args)
    share = s["mass_share"]
    return {
        "physics_hz": physics_hz, "robustness": s["stl_robustness"], "funnel_violations": s["funnel_violations"],
        "max_funnel_ratio": s["max_funnel_ratio"],
        "estimate_error_percent": 100.0 * (sum(s["mass_estimates"]) / len(s["mass_estimates"]) - share) / share,
        "max_grasp_error_mm": 1e3 * s["max_grasp_error"], "terminated": s["terminated"],
        "real_time_factor": s["real_time_factor"],
    }


def held_out(task: str, physics_hz: int, episodes: int, jobs: int, model: str | None = None) -> dict:
    from coopenv.lab.evaluate import model_source, run_episodes, summarise

    env_id, kwargs, source = TASKS[task], {"physics_hz": physics_hz}, None
    if model is not None:
        source = model_source(model)
        env_id = source[0]["env_id"]
        kwargs = {**(source[0].get("env_kwargs") or {}), "physics_hz": physics_hz}
    name = "ppc" if model is None else Path(model).name
    requests = [(env_id, seed, "ppc" if model is None else name, source, kwargs)
                for seed in range(10_000, 10_000 + episodes)]
    eps = run_episodes(requests, jobs=jobs)
    row = summarise(name, eps, None)
    row.update({"task": task, "physics_hz": physics_hz,
                "terminations": sorted({e["termination"] for e in eps if e["termination"] is not None})})
    return row


def table(result: dict) -> str:
    lines = ["| physics | paper run: robustness | violations | estimate error | largest grasp error "
             "| real-time factor |", "|---|---|---|---|---|---|"]
    for r in result["paper"]:
        lines.append(f"| {r['physics_hz']} Hz | {r['robustness']:.5f} | {r['funnel_violations']} | "
                     f"{r['estimate_error_percent']:+.1f} % | {r['max_grasp_error_mm']:.2f} mm | "
                     f"{r['real_time_factor']:.1f}x |")
    lines += ["", "| leader | task | physics | satisfied (95 % CI) | mean robustness | min | failures "
              "| wall s / episode |", "|---|---|---|---|---|---|---|---|"]
    for r in result["held_out"]:
        lo, hi = r["satisfaction_ci95"]
        fails = f"{r['failures']}" + (f" ({', '.join(r['terminations'])})" if r["terminations"] else "")
        lines.append(f"| {r['leader']} | {r['task']} | {r['physics_hz']} Hz | {100 * r['satisfaction_rate']:.0f} % "
                     f"({100 * lo:.0f}-{100 * hi:.0f} %) | {r['robustness_mean']:.3f} | {r['robustness_min']:.3f} | "
                     f"{fails} | {r['wall_seconds_per_episode']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=positive_int, default=2, help="episodes in parallel processes (default 2)")
    ap.add_argument("--episodes", type=positive_int, default=100, help="held-out tasks per family (default 100)")
    ap.add_argument("--model", nargs="*", default=[], help="trained leaders (reach) to evaluate at both rates")
    ap.add_argument("--out", default=str(ROOT / "docs" / "fast_physics.json"))
    args = ap.parse_args(argv)
    result = {"paper": [paper_run(hz) for hz in PHYSICS_RATES], "held_out": []}
    for task in TASKS:
        for hz in PHYSICS_RATES:
            result["held_out"].append(held_out(task, hz, args.episodes, args.jobs))
    for model in args.model:
        for hz in PHYSICS_RATES:
            result["held_out"].append(held_out("reach", hz, args.episodes, args.jobs, model))
    Path(args.out).write_text(json.dumps(result, indent=2))
    print(table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The planner's coverage: how much of the formula language PPC serves, and soundly.

    coopenv coverage --formulas 100 --seed-start 10000 --jobs 2 --out results/coverage.json
    coopenv coverage --formulas 300 --no-closed-loop        # acceptance only (seconds)
    coopenv coverage --table results/coverage.json          # the markdown tables

Each formula is :func:`coopenv.stl.generator.witnessed_formula` of one seed: a random formula of
the families' grammar with a witness, a trajectory the team can follow that satisfies it with
margin. The formula runs on the formula env (``gymnasium.make("CoopManip-v1", task=TEXT)``) with the
families' leader (:data:`FAMILY_LEADER`: 16 N, the paper's followers): the env compiles it
(:func:`coopenv.stl.planning.compile_plan`); a refusal is recorded with its reason
(:attr:`NoSoundPlanError.reason`), an accepted formula runs one PPC episode. The result
(schema ``coopenv.coverage/1``): per formula its seed, text, ingredients, whether it was accepted,
the refusal's reason and message, and for the accepted PPC's satisfaction, robustness and failure
reason; the summary: the accepted fraction, the satisfied fraction of the accepted (with its Wilson
interval), the refusals by reason and the acceptance by ingredient. Training seeds are below
10000; the reported numbers use held-out seeds from 10000.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

from coopenv.cli import nonnegative_int, positive_int

__all__ = ["COVERAGE_SCHEMA", "FAMILY_LEADER", "formula_row", "run_coverage", "summarise", "coverage_tables", "main"]

COVERAGE_SCHEMA = "coopenv.coverage/1"
#: the leader limits and follower law the families run with (registration's short-task variants)
FAMILY_LEADER = {"leader_force_limit": 16.0, "leader_moment_limit": 2.0, "follower_law": "paper"}


def formula_row(seed: int, closed_loop: bool = True) -> dict:
    """One seed's row: the formula, whether the env's compiler accepts it and why not, and where
    accepted (and ``closed_loop``) PPC's episode on it."""
    from coopenv.stl import make_task
    from coopenv.stl.funnels import FragmentError
    from coopenv.stl.generator import witnessed_formula
    from coopenv.stl.planning import NoSoundPlanError, PlanConfig, compile_plan

    drawn = witnessed_formula(seed)
    row: dict = {"seed": seed, "text": drawn.text, "ingredients": list(drawn.ingredients),
                 "witness_robustness": drawn.robustness, "horizon": drawn.formula.horizon}
    if not closed_loop:
        task = make_task(drawn.text)
        try:
            plan = compile_plan(task.formula, task.start, PlanConfig())
        except FragmentError as err:
            reason = err.reason if isinstance(err, NoSoundPlanError) else "shape"
            return {**row, "accepted": False, "reason": reason, "message": str(err)}
        return {**row, "accepted": True, "via_points": plan.via_points, "demand": plan.demand}
    from coopenv.registration import FORMULA_ENV_ID
    from coopenv.stl.planning import refusal_reason

    from .benchmark import parse_policy, run_leader_episode

    episode = run_leader_episode(FORMULA_ENV_ID, seed, parse_policy("ppc"), {"task": drawn.text, **FAMILY_LEADER})
    if "no_baseline" in episode:
        message = episode["no_baseline"]
        return {**row, "accepted": False, "reason": refusal_reason(message), "message": message}
    keep = ("satisfied", "robustness", "termination", "failure_reason", "violation_rate", "saturation_rate",
            "constraint_margin", "wall_seconds")
    return {**row, "accepted": True, **{k: episode[k] for k in keep}}


def _row_request(request: tuple) -> dict:
    return formula_row(*request)


def run_coverage(seeds: list[int], jobs: int = 1, closed_loop: bool = True) -> list[dict]:
    """:func:`formula_row` of every seed, in order, in ``jobs`` processes."""
    from .jobs import map_jobs

    return map_jobs(_row_request, [(s, closed_loop) for s in seeds], jobs=jobs)


def summarise(rows: list[dict]) -> dict:
    """The accepted fraction, PPC's satisfaction on the accepted (Wilson 95 % interval), the
    refusals by reason and the acceptance by ingredient."""
    from .statistics import wilson

    n = len(rows)
    accepted = [r for r in rows if r["accepted"]]
    out: dict = {"formulas": n, "accepted": len(accepted), "accepted_rate": len(accepted) / n if n else float("nan"),
                 "refused_by_reason": dict(Counter(r["reason"] for r in rows if not r["accepted"]).most_common())}
    ran = [r for r in accepted if "satisfied" in r]
    if ran:
        k = sum(bool(r["satisfied"]) for r in ran)
        out.update({"satisfied": k, "satisfied_rate": k / len(ran), "satisfied_ci95": list(wilson(k, len(ran))),
                    "failures_by_reason": dict(Counter(r["failure_reason"] for r in ran if not r["satisfied"]))})
    by: dict = {}
    for r in rows:
        for name in r["ingredients"]:
            entry = by.setdefault(name, [0, 0])
            entry[0] += bool(r["accepted"])
            entry[1] += 1
    out["accepted_by_ingredient"] = {k: {"accepted": a, "formulas": m} for k, (a, m) in sorted(by.items())}
    return out


def coverage_tables(document: dict) -> str:
    """Markdown: the summary line, the refusals by reason, acceptance by ingredient."""
    s = document["summary"]
    lines = ["| formulas | accepted | PPC satisfied (of accepted) | 95 % interval |", "|---|---|---|---|"]
    sat = f"{s['satisfied']}/{s['accepted']} ({s['satisfied_rate']:.0%})" if "satisfied" in s else "not run"
    ci = "{:.0%}-{:.0%}".format(*s["satisfied_ci95"]) if "satisfied_ci95" in s else ""
    lines.append(f"| {s['formulas']} | {s['accepted']} ({s['accepted_rate']:.0%}) | {sat} | {ci} |")
    lines += ["", "| refused because | formulas |", "|---|---|"]
    lines += [f"| {reason} | {count} |" for reason, count in s["refused_by_reason"].items()] or ["| (none) | 0 |"]
    lines += ["", "| ingredient | accepted | formulas |", "|---|---|---|"]
    lines += [f"| {k} | {v['accepted']} | {v['formulas']} |" for k, v in s["accepted_by_ingredient"].items()]
    return "\n".join(lines)


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="coopenv coverage", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--formulas", type=positive_int, default=100, help="how many seeds (default 100)")
    ap.add_argument("--seed-start", type=nonnegative_int, default=10_000,
                    help="the first seed (default 10000: held out; tune below it)")
    ap.add_argument("--jobs", type=positive_int, default=1, help="worker processes (default 1)")
    ap.add_argument("--no-closed-loop", action="store_true", help="acceptance only: no PPC episodes")
    ap.add_argument("--out", type=Path, help="write the JSON result here")
    ap.add_argument("--table", type=Path, nargs="+", metavar="FILE", help="print the tables of result files")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.table:
        for path in args.table:
            document = json.loads(path.read_text())
            if document.get("schema") != COVERAGE_SCHEMA:
                print(f"coopenv coverage: error: {path} is not a {COVERAGE_SCHEMA} file", file=sys.stderr)
                return 2
            print(coverage_tables(document))
        return 0
    seeds = list(range(args.seed_start, args.seed_start + args.formulas))
    t0 = time.perf_counter()
    rows = run_coverage(seeds, jobs=args.jobs, closed_loop=not args.no_closed_loop)
    document = {"schema": COVERAGE_SCHEMA, "seeds": [seeds[0], seeds[-1]], "closed_loop": not args.no_closed_loop,
                "wall_seconds": time.perf_counter() - t0, "summary": summarise(rows), "rows": rows}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(document, indent=1) + "\n")
    print(coverage_tables(document))
    return 0


if __name__ == "__main__":
    sys.exit(main())

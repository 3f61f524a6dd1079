"""Robustness curves: one perturbation over a range of levels, a benchmark suite at each.

    coopenv sweep --suite reach --policy ppc --perturb slab_force --levels 0.5,1,2,4,8 --episodes 20 \\
        --jobs 2 --out results/sweep_reach_ppc_slab_force.json
    coopenv sweep --suite reach --policy ppc --perturb obs_delay --levels 1,2,4 --set slab_force_shape=impulse
    coopenv sweep --plot results/sweep_*.json --figure docs/robustness_curves.png
    coopenv sweep --table results/sweep_*.json             # the breaking levels, a markdown table

At each level the suite's episodes run as ``coopenv benchmark --perturb NAME=LEVEL`` would (the
``--set`` fields fixed beside it; ``mass_range`` is swept as a known range of one mass, LEVEL:LEVEL).
The result is one JSON file of schema ``coopenv.sweep/1``: the suite, the policy, the perturbation,
and per level the benchmark's summary, the count of each failure reason
(:func:`coopenv.lab.benchmark.failure_reason`) and the episode rows. The **breaking level** is the
lowest level at which satisfaction falls below :data:`BREAKING_SATISFACTION` (95 %), given with the
reasons of its failed episodes; none when every level holds. Reports read the files
(``<!-- coopenv report: GLOB by=sweep -->`` in a document for the breaking levels, ``by=levels`` for
the policies side by side at the levels they share; ``coopenv report --update``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

from coopenv.cli import nonnegative_int, positive_int

from . import benchmark
from .benchmark import parse_perturbation, perturbation_value, resolve_suite

__all__ = ["SWEEP_SCHEMA", "BREAKING_SATISFACTION", "run_sweep", "breaking_level", "load_sweeps", "sweep_table",
           "levels_table", "curves_figure", "main"]

SWEEP_SCHEMA = "coopenv.sweep/1"
#: satisfaction below this at a level breaks the policy there
BREAKING_SATISFACTION = 0.95


def level_perturbation(name: str, level: float, fixed: dict) -> dict:
    """The PerturbationConfig fields of one level (validated)."""
    value = (float(level), float(level)) if name == "mass_range" else level
    return parse_perturbation([f"{k}={_text(v)}" for k, v in {**fixed, name: value}.items()])


def check_perturbation(suite, perturbation: dict) -> None:
    """ValueError naming the field if ``perturbation`` does not fit the suite's env (say, a mass more
    than its team holds)."""
    import gymnasium as gym

    import coopenv  # noqa: F401  (registers the environments)
    from coopenv.envs.config import EnvConfig

    registered = dict(gym.spec(suite.env_id).kwargs) if suite.env_id else {}
    EnvConfig(**{**registered, **suite.env_kwargs, "perturbation": perturbation})


def _text(value) -> str:
    """A field's value as ``--perturb``/``--set`` takes it (a pair, a tuple or a JSON list, as LOW:HIGH)."""
    return ":".join(f"{v:g}" for v in value) if isinstance(value, (tuple, list)) else str(value)


def run_sweep(suite, specs: dict, name: str, levels: list, fixed: dict, seeds: list[int], jobs: int = 1,
              progress=None) -> dict:
    """The ``coopenv.sweep/1`` document of ``name`` at each of ``levels`` (ascending) on ``seeds``."""
    import coopenv

    rows_by_level = []
    t0 = time.perf_counter()
    for level in levels:
        perturbation = level_perturbation(name, level, fixed)
        rows = benchmark.run_suite(suite, specs, seeds, jobs, None, perturbation)
        summary = benchmark.summarise(rows)
        reasons = Counter(r["failure_reason"] for r in rows if r.get("failure_reason"))
        rows_by_level.append({"level": level, "perturbation": perturbation, "summary": summary,
                              "reasons": dict(sorted(reasons.items())), "episodes": rows})
        if progress is not None:
            progress(level, summary, reasons)
    document = {
        "schema": SWEEP_SCHEMA, "suite": suite.id, "in_suite": seeds == suite.seeds,
        "policy": {(role or "all"): {"spec": spec.text, "resolved": spec.describe()} for role, spec in specs.items()},
        "perturbation": name, "fixed": fixed, "levels": rows_by_level, "seeds": seeds,
        "coopenv_version": coopenv.__version__, "commit": benchmark._commit(),
        "run": {"wall_seconds": time.perf_counter() - t0, "jobs": jobs},
    }
    document["breaking"] = breaking_level(document)
    return document


def breaking_level(document: dict, threshold: float = BREAKING_SATISFACTION) -> dict | None:
    """{level, satisfaction, reasons} at the lowest level whose satisfaction is below ``threshold``
    (None: every level holds)."""
    for entry in document["levels"]:
        rate = entry["summary"].get("satisfaction_rate")
        if rate is not None and rate < threshold:
            return {"level": entry["level"], "satisfaction": rate, "reasons": entry["reasons"]}
    return None


def load_sweeps(paths) -> list[dict]:
    """The sweep documents of ``paths`` (ValueError naming a file of another schema), by suite,
    perturbation and policy."""
    out = benchmark.read_documents(paths, SWEEP_SCHEMA)
    order = list(benchmark.SUITES)
    return sorted(out, key=lambda d: (order.index(d["suite"]) if d["suite"] in order else len(order),
                                      d["perturbation"], _policy(d)))


def _policy(document: dict) -> str:
    return ", ".join(f"{k}={v['spec']}" if k != "all" else Path(v["spec"]).name for k, v in document["policy"].items())


def _level(value) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def sweep_table(documents: list[dict]) -> str:
    """A markdown table, one row a sweep: satisfaction at each level, the breaking level and its reasons."""
    lines = ["| suite | perturbation | policy | episodes | satisfied at each level | breaks at | why (episodes) |",
             "|---|---|---|---|---|---|---|"]
    for d in documents:
        cells = ", ".join(f"{_level(e['level'])}: {e['summary'].get('satisfaction_rate', float('nan')):.0%}"
                          for e in d["levels"])
        fixed = "".join(f", {k}={_text(v)}" for k, v in d["fixed"].items())
        b = d["breaking"]
        why = "; ".join(f"{k.replace('_', ' ')} {n}" for k, n in b["reasons"].items()) if b else "-"
        lines.append(f"| `{d['suite']}` | {d['perturbation']}{fixed} | {_policy(d)} | "
                     f"{d['levels'][0]['summary']['episodes']} | {cells} | "
                     f"{_level(b['level']) if b else 'holds'} | {why} |")
    return "\n".join(lines) + "\n"


def levels_table(documents: list[dict]) -> str:
    """A markdown table, one row a (suite, perturbation, level) that more than one policy was run at,
    one column a policy: its satisfaction and robustness mean there (policies side by side)."""
    policies = list(dict.fromkeys(_policy(d) for d in documents))
    cells: dict = {}
    for d in documents:
        for e in d["levels"]:
            s = e["summary"]
            cells.setdefault((d["suite"], d["perturbation"], e["level"]), {})[_policy(d)] = (
                f"{s.get('satisfaction_rate', float('nan')):.0%}, {s.get('robustness_mean', float('nan')):.3f}")
    lines = ["| suite | perturbation | level | " + " | ".join(f"{p}: satisfied, robustness" for p in policies) + " |",
             "|---|---|---|" + "---|" * len(policies)]
    for (suite, name, level), row in cells.items():
        if len(row) > 1:
            lines.append(f"| `{suite}` | {name} | {_level(level)} | " + " | ".join(row.get(p, "-") for p in policies)
                         + " |")
    return "\n".join(lines) + "\n"


def curves_figure(documents: list[dict], path: Path, columns: int = 4) -> Path:
    """Robustness curves: one panel a (suite, perturbation), ``columns`` a row; in each, satisfaction
    with its Wilson interval (above) and the robustness mean with its bootstrap interval (below)
    against the level, one line a policy, each policy in one colour in every panel (PPC first) and
    named in the first panel of each row. Saved as a 64-colour palette PNG (a quarter of the size)."""
    from coopenv.extras import require

    require("matplotlib", purpose="the figures of coopenv sweep")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = list(dict.fromkeys((d["suite"], d["perturbation"]) for d in documents))
    policies = sorted(dict.fromkeys(_policy(d) for d in documents), key=lambda name: (name != "ppc", name))
    colours = {name: f"C{i % 10}" for i, name in enumerate(policies)}
    cols = min(columns, len(panels))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(2 * rows, cols, figsize=(2.7 * cols, 3.6 * rows), squeeze=False)
    for k, (suite, name) in enumerate(panels):
        top, bottom = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        for d in (d for d in documents if (d["suite"], d["perturbation"]) == (suite, name)):
            x = [e["level"] for e in d["levels"]]
            s = [e["summary"] for e in d["levels"]]
            line, = top.plot(x, [v.get("satisfaction_rate", float("nan")) for v in s], marker="o", ms=3,
                             label=_policy(d), color=colours[_policy(d)])
            top.fill_between(x, [v["satisfaction_ci95"][0] for v in s], [v["satisfaction_ci95"][1] for v in s],
                             color=line.get_color(), alpha=0.15)
            bottom.plot(x, [v["robustness_mean"] for v in s], marker="o", ms=3, color=line.get_color())
            bottom.fill_between(x, [v["robustness_ci95"][0] for v in s], [v["robustness_ci95"][1] for v in s],
                                color=line.get_color(), alpha=0.15)
        top.axhline(BREAKING_SATISFACTION, color="k", lw=0.6, ls=":")
        top.set_ylim(-0.03, 1.03)
        top.set_title(f"{suite.split('/')[0]}: {name}", fontsize=8)
        top.set_xticklabels([])
        bottom.axhline(0.0, color="k", lw=0.6, ls="--")
        bottom.set_xlabel(name, fontsize=7)
        for ax in (top, bottom):
            ax.tick_params(labelsize=6)
        if k % cols == 0:
            top.set_ylabel("satisfied", fontsize=7)
            bottom.set_ylabel("robustness", fontsize=7)
        if k % cols == 0:
            top.legend(fontsize=5)
    for k in range(len(panels), rows * cols):
        axes[2 * (k // cols), k % cols].axis("off")
        axes[2 * (k // cols) + 1, k % cols].axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=72)
    plt.close(fig)
    from PIL import Image  # matplotlib's own dependency

    with Image.open(path) as image:
        palette = image.convert("RGB").quantize(colors=64)
    palette.save(path, optimize=True)
    return path


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="coopenv sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", help="suite id or name (a leader or team suite)")
    ap.add_argument("--policy", action="append", default=[],
                    help="SPEC, as coopenv benchmark's (repeatable on team suites)")
    ap.add_argument("--perturb", help="the perturbation swept (a PerturbationConfig field)")
    ap.add_argument("--levels", help="its levels, comma-separated (ascending)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a field fixed at every level")
    ap.add_argument("--episodes", type=positive_int, default=None, help="episodes a level (default the suite's)")
    ap.add_argument("--seed-start", type=nonnegative_int, default=None, help="override the suite's first seed")
    ap.add_argument("--jobs", type=positive_int, default=1)
    ap.add_argument("--out", default=None, help="the sweep file (default results/sweep_SUITE_POLICY_NAME.json)")
    ap.add_argument("--plot", nargs="*", default=None, help="sweep files to draw (with --figure)")
    ap.add_argument("--figure", default=None, help="the figure's path (with --plot)")
    ap.add_argument("--table", nargs="*", default=None, help="sweep files: print their breaking levels")
    args = ap.parse_args(argv)
    if args.plot is not None or args.table is not None:
        if args.plot is not None and not args.figure:
            ap.error("--plot needs --figure PATH")
        return args
    try:
        if not (args.suite and args.policy and args.perturb and args.levels):
            raise ValueError("give --suite, --policy, --perturb and --levels (or --plot/--table FILES)")
        args.suite = resolve_suite(args.suite)
        team = args.suite.kind == "team"
        specs = [benchmark.parse_policy(p, team) for p in args.policy]
        args.specs = {s.role: s for s in specs}
        if args.perturb == "randomize_levels" or args.perturb == "slab_force_shape":
            raise ValueError(f"--perturb {args.perturb}: not a level; fix it with --set")
        numbers = [perturbation_value(args.perturb, text)[0] if args.perturb == "mass_range"
                   else perturbation_value(args.perturb, text) for text in args.levels.split(",")]
        if numbers != sorted(numbers) or len(set(numbers)) != len(numbers):
            raise ValueError(f"--levels {args.levels}: give distinct levels in ascending order")
        args.level_values = numbers
        args.fixed = parse_perturbation(args.set)
        for level in numbers:  # every level valid for the suite's env before any episode
            check_perturbation(args.suite, level_perturbation(args.perturb, level, args.fixed))
    except (ValueError, TypeError) as err:
        ap.error(str(err))
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.plot is not None or args.table is not None:
        try:
            if args.table is not None:
                print(sweep_table(load_sweeps(args.table)), end="")
            if args.plot is not None:
                print(f"wrote {curves_figure(load_sweeps(args.plot), Path(args.figure))}", file=sys.stderr)
        except ValueError as err:
            print(f"coopenv sweep: {err}", file=sys.stderr)
            return 2
        return 0
    suite = args.suite
    start = suite.seed_start if args.seed_start is None else args.seed_start
    seeds = list(range(start, start + (suite.episodes if args.episodes is None else args.episodes)))
    try:
        benchmark._check_first_action(suite, args.specs, level_perturbation(args.perturb, args.level_values[0],
                                                                             args.fixed))
    except (ValueError, TypeError) as err:
        print(f"coopenv sweep: {err}", file=sys.stderr)
        return 2

    def progress(level, summary, reasons):
        print(f"{suite.id} {args.perturb}={_level(level)}: satisfied {summary.get('satisfaction_rate', 0):.0%} of "
              f"{summary['episodes']}, robustness mean {summary.get('robustness_mean', float('nan')):.4f}"
              f"{' ' + str(dict(reasons)) if reasons else ''}", flush=True)

    document = run_sweep(suite, args.specs, args.perturb, args.level_values, args.fixed, seeds, args.jobs, progress)
    label = "+".join(f"{r}={s.text}" if r else Path(s.text).name for r, s in args.specs.items()).replace(":", "_")
    out = Path(args.out or f"results/sweep_{suite.name}_{label}_{args.perturb}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(benchmark._finite(document), indent=1, allow_nan=False) + "\n")
    b = document["breaking"]
    print(f"breaks at {args.perturb}={_level(b['level'])} ({b['reasons']})" if b else "holds at every level", "->", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

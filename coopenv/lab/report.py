"""Tables and figures from benchmark results (``coopenv.benchmark/1`` files).

    coopenv report results/*.json                         # a markdown table on stdout
    coopenv report results/*.json --figures docs/         # and benchmark_robustness.png, benchmark_profiles.png
    coopenv report --update README.md docs/benchmark.md   # regenerate the tables those files mark
    coopenv report --check README.md docs/benchmark.md    # exit 1 if one differs from its results

A document marks a generated table with two comments; the first names the result files, as a
glob relative to the repository root (the folder holding ``pyproject.toml`` above the document),
and optionally ``columns=a,b`` (the flat table's, :data:`COLUMNS`) or ``by=suite`` (one row a
suite, PPC beside the learned policies; ``suites=a/v1,b/v1`` to choose them) or ``by=sweep`` (the
files are ``coopenv sweep``'s: one row a sweep, its breaking level and why,
:func:`coopenv.lab.sweep.sweep_table`) or ``by=levels`` (sweep files' policies side by side at the
levels they share, :func:`coopenv.lab.sweep.levels_table`):

    <!-- coopenv report: docs/results/*.json -->
    ...the table...
    <!-- end coopenv report -->

One row per result file (suite and policy), ordered by suite as :data:`coopenv.lab.benchmark.SUITES`
lists them, then by policy. Numbers are printed to the precision the table shows, so a rerun that
changes a result changes the table, and ``--check`` (run by the test suite) fails until the document
is regenerated.
"""

from __future__ import annotations

import argparse
import glob
import re
import sys
from pathlib import Path

from .benchmark import SCHEMA, SUITES, read_documents

__all__ = ["load_results", "table", "table_by_suite", "COLUMNS", "update_document", "main"]

#: the columns a table may have: header, and how a result renders in it
COLUMNS = {
    "suite": ("suite", lambda r: f"`{r['suite']}`" + ("" if r["in_suite"] else " (seeds overridden)")),
    "policy": ("policy", lambda r: ", ".join(f"{k}={v['spec']}" if k != "all" else v["spec"]
                                              for k, v in r["policy"].items())),
    "episodes": ("episodes", lambda r: str(r["summary"]["episodes"])),
    "satisfied": ("satisfied (95 % Wilson)", lambda r: _rate(r["summary"])),
    "robustness": ("robustness mean (95 % CI)",
                   lambda r: _interval(r["summary"], "robustness_mean", "robustness_ci95")),
    "iqm": ("robustness IQM (95 % CI)", lambda r: _interval(r["summary"], "robustness_iqm", "robustness_iqm_ci95")),
    "effort": ("effort (N; team: of the limit)", lambda r: _number(r["summary"].get("effort_mean"), 2)),
    "failures": ("failures", lambda r: str(r["summary"].get("failures", "-"))),
    "constraints": ("constraint violations", lambda r: str(r["summary"].get("constraint_violations", "-"))),
    "cost": ("episode cost (mean)", lambda r: _number(r["summary"].get("episode_cost_mean"), 2)),
    "load_share": ("load share", lambda r: _number(r["summary"].get("load_share_mean"), 2)),
    "release_speed": ("release speed (m/s)", lambda r: _sig(r["summary"].get("release_speed_mean"))),
    "release_drift": ("release drift (m)", lambda r: _sig(r["summary"].get("release_drift_m_mean"))),
}
DEFAULT_COLUMNS = ("suite", "policy", "episodes", "satisfied", "robustness", "iqm", "effort", "failures",
                   "constraints")


def _number(value, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _sig(value) -> str:
    return "-" if value is None else f"{value:.2g}"


def _rate(summary: dict) -> str:
    if "satisfaction_rate" not in summary:
        return "no baseline"
    low, high = summary["satisfaction_ci95"]
    return f"{summary['satisfaction_rate']:.0%} ({low:.0%}-{high:.0%})"


def _digits(summary: dict) -> int:
    """Four decimals for the short tasks' robustness (~0.1), as many significant for the paper's (~3)."""
    return 4 if abs(summary.get("robustness_mean", 0.0)) < 1 else 5


def _interval(summary: dict, key: str, ci: str) -> str:
    if key not in summary:
        return "-"
    d = _digits(summary)
    low, high = summary[ci]
    return f"{summary[key]:.{d}f} ({low:.{d}f} to {high:.{d}f})"


def load_results(paths) -> list[dict]:
    """The result documents of ``paths``, checked for the schema tag; ValueError naming a file that is not one."""
    results = read_documents(paths, SCHEMA)
    order = list(SUITES)
    return sorted(results, key=lambda r: (order.index(r["suite"]) if r["suite"] in order else len(order),
                                          r["suite"], COLUMNS["policy"][1](r)))


def table(results: list[dict], columns=DEFAULT_COLUMNS) -> str:
    """A markdown table, one row per result."""
    for c in columns:
        if c not in COLUMNS:
            raise ValueError(f"column {c!r}: expected one of {sorted(COLUMNS)}")
    lines = ["| " + " | ".join(COLUMNS[c][0] for c in columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(COLUMNS[c][1](r) for c in columns) + " |" for r in results]
    return "\n".join(lines) + "\n"


def table_by_suite(results: list[dict], suites=None) -> str:
    """A markdown table with one row per suite: PPC's satisfaction and robustness IQM beside the learned
    policies' (every result whose SPEC is not a builtin, in one cell each, ``;``-separated)."""
    order = [s for s in (suites or SUITES) if any(r["suite"] == s for r in results)]
    lines = ["| suite | episodes | PPC: satisfied (95 % Wilson) | PPC: robustness IQM | learned | satisfied | IQM |",
             "|---|---|---|---|---|---|---|"]
    for suite in order:
        mine = [r for r in results if r["suite"] == suite]
        ppc = next((r for r in mine if _spec_text(r) == "ppc"), None)
        learned = [r for r in mine if not _is_builtin(r)]
        cells = [f"`{suite}`", str((ppc or mine[0])["summary"]["episodes"]),
                 _rate(ppc["summary"]) if ppc else "-",
                 _interval(ppc["summary"], "robustness_iqm", "robustness_iqm_ci95").split(" (")[0] if ppc else "-",
                 "; ".join(Path(_spec_text(r)).name for r in learned) or "-",
                 "; ".join(_rate(r["summary"]).split(" (")[0] for r in learned) or "-",
                 "; ".join(_interval(r["summary"], "robustness_iqm", "robustness_iqm_ci95").split(" (")[0]
                           for r in learned) or "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _spec_text(result: dict) -> str:
    return COLUMNS["policy"][1](result)


def _is_builtin(result: dict) -> bool:
    from .benchmark import BUILTIN_POLICIES

    return all(v["spec"] in BUILTIN_POLICIES for v in result["policy"].values())


_BLOCK = re.compile(r"(<!-- coopenv report: (?P<glob>[^ ]+)(?P<options>(?: \w+=[\w,/.-]+)*) -->\n)"
                    r"(?P<body>.*?)(<!-- end coopenv report -->)", re.S)
#: what a marker may set: columns=a,b (the flat table's), by=suite (one row a suite), by=sweep or
#: by=levels (sweep files' breaking levels, or policies side by side), suites=a/v1,b/v1
MARKER_OPTIONS = ("columns", "by", "suites")


def _root(document: Path) -> Path:
    for folder in [document.resolve().parent, *document.resolve().parents]:
        if (folder / "pyproject.toml").is_file():
            return folder
    return document.resolve().parent


def update_document(path: str | Path) -> tuple[str, str]:
    """(the document's text, the text with every marked table regenerated); ValueError for a marker
    whose glob matches no file."""
    path = Path(path)
    text = path.read_text()
    root = _root(path)

    def regenerate(match: re.Match) -> str:
        files = sorted(glob.glob(str(root / match["glob"])))
        if not files:
            raise ValueError(f"{path}: the report marker's {match['glob']!r} matches no result file")
        options = dict(item.split("=", 1) for item in match["options"].split())
        unknown = sorted(set(options) - set(MARKER_OPTIONS))
        if unknown:
            raise ValueError(f"{path}: report marker options {unknown}: expected some of {MARKER_OPTIONS}")
        if options.get("by") in ("sweep", "levels"):
            from .sweep import levels_table, load_sweeps, sweep_table

            make = sweep_table if options["by"] == "sweep" else levels_table
            return match.group(1) + make(load_sweeps(files)) + match.group(5)
        results = load_results(files)
        if options.get("by") == "suite":
            suites = options["suites"].split(",") if "suites" in options else None
            body = table_by_suite(results, suites)
        else:
            body = table(results, tuple(options["columns"].split(",")) if "columns" in options else DEFAULT_COLUMNS)
        return match.group(1) + body + match.group(5)

    return text, _BLOCK.sub(regenerate, text)


def figures(results: list[dict], folder: Path) -> list[Path]:
    """benchmark_robustness.png (each result's robustness distribution, one panel a suite) and
    benchmark_profiles.png (performance profiles: the fraction of episodes whose robustness exceeds
    tau, per policy, one panel a suite)."""
    from coopenv.extras import require

    require("matplotlib", purpose="the figures of coopenv report")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    suites = list(dict.fromkeys(r["suite"] for r in results))
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    cols = min(4, len(suites))
    rows = -(-len(suites) // cols)
    for name, draw in (("benchmark_robustness.png", "box"), ("benchmark_profiles.png", "profile")):
        fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
        for ax, suite in zip(axes.flat, suites):
            mine = [r for r in results if r["suite"] == suite]
            labels = [COLUMNS["policy"][1](r) for r in mine]
            values = [np.array([e["robustness"] for e in r["episodes"] if "robustness" in e]) for r in mine]
            if draw == "box":
                ax.boxplot(values, tick_labels=labels, showmeans=True)
                ax.axhline(0.0, color="k", lw=0.8, ls="--")
                ax.tick_params(axis="x", labelrotation=30, labelsize=7)
            else:
                finite = np.concatenate([v for v in values if v.size]) if any(v.size for v in values) else np.zeros(1)
                taus = np.linspace(min(finite.min(), 0.0), finite.max(), 200)
                for label, v in zip(labels, values):
                    ax.plot(taus, [(v > tau).mean() if v.size else np.nan for tau in taus], label=label)
                ax.set_xlabel("robustness tau", fontsize=8)
                ax.set_ylabel("fraction > tau", fontsize=8)
                ax.set_ylim(-0.02, 1.02)
                ax.legend(fontsize=6)
            ax.set_title(suite, fontsize=9)
        for ax in list(axes.flat)[len(suites):]:
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(folder / name, dpi=72)
        plt.close(fig)
        out.append(folder / name)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="coopenv report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="*", help="coopenv.benchmark/1 result files")
    ap.add_argument("--columns", default=",".join(DEFAULT_COLUMNS), help=f"of {sorted(COLUMNS)}")
    ap.add_argument("--figures", default=None, help="a folder for the figures")
    ap.add_argument("--update", nargs="*", default=[], help="documents whose marked tables are regenerated")
    ap.add_argument("--check", nargs="*", default=[], help="documents whose marked tables must match their results")
    args = ap.parse_args(argv)
    if not (args.results or args.update or args.check):
        ap.error("give result files, --update DOCUMENTS or --check DOCUMENTS")
    try:
        if args.results:
            results = load_results(args.results)
            print(table(results, tuple(args.columns.split(","))), end="")
            if args.figures:
                for path in figures(results, Path(args.figures)):
                    print(f"wrote {path}", file=sys.stderr)
        stale = []
        for document in args.update + args.check:
            text, fresh = update_document(document)
            if document in args.update and fresh != text:
                Path(document).write_text(fresh)
                print(f"updated {document}", file=sys.stderr)
            elif document in args.check and fresh != text:
                stale.append(document)
    except ValueError as err:
        ap.error(str(err))
    if stale:
        print(f"coopenv report: stale tables in {stale}: run coopenv report --update {' '.join(stale)}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

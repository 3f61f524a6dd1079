"""Reports from benchmark results: the tables of the README and the docs are what the committed results make."""

import json
from pathlib import Path

import pytest

from coopenv.lab import benchmark, report
from coopenv.lab.benchmark import SUITES, parse_policy

ROOT = Path(__file__).resolve().parents[2]
RESULTS = sorted((ROOT / "docs" / "results").glob("*.json"))
#: the reference policies and the suite each belongs to (train/reference, docs/training.md)
REFERENCES = {"ppo_reach": "reach", "ppo_sequence": "sequence", "dagger_avoid": "avoid", "ppo_either": "either",
              "dagger_until": "until", "dagger_mix": "mix"}


def _result(suite_id, spec, robustness, satisfied, seeds=None):
    suite = SUITES[suite_id]
    seeds = seeds or suite.seeds[: len(robustness)]
    rows = [{"seed": s, "robustness": r, "satisfied": ok, "termination": None, "effort_N": 2.0,
             "constraint_cost": None, "constraint_margin": None} for s, r, ok in zip(seeds, robustness, satisfied)]
    return benchmark.result_document(suite, {None: parse_policy(spec)}, seeds, rows, 1.0, 1, None)


def test_the_table_has_one_row_per_result_in_the_suites_order(tmp_path):
    files = []
    for name, doc in (("b", _result("sequence/v1", "zeros", [-0.5, -0.4], [False, False])),
                      ("a", _result("reach/v1", "ppc", [0.1, 0.09, 0.11, 0.1], [True, True, True, True]))):
        files.append(tmp_path / f"{name}.json")
        files[-1].write_text(json.dumps(doc))
    text = report.table(report.load_results(files))
    lines = text.strip().splitlines()
    assert len(lines) == 4 and lines[2].startswith("| `reach/v1` (seeds overridden) | ppc | 4 | 100% (51%-100%)")
    assert lines[3].startswith("| `sequence/v1` (seeds overridden) | zeros | 2 | 0% (0%-66%)")
    assert "0.1000 (" in lines[2]  # the IQM of 0.09, 0.1, 0.1, 0.11


def test_a_file_that_is_not_a_result_is_refused_by_name(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "something/else"}))
    with pytest.raises(ValueError, match="bad.json: schema 'something/else'"):
        report.load_results([bad])
    with pytest.raises(SystemExit):
        report.main([str(bad)])


def test_check_fails_on_a_stale_table_and_update_regenerates_it(tmp_path):
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "results").mkdir()
    result = _result("reach/v1", "ppc", [0.1, 0.2], [True, True])
    (tmp_path / "results" / "r.json").write_text(json.dumps(result))
    doc = tmp_path / "doc.md"
    doc.write_text("before\n<!-- coopenv report: results/*.json columns=suite,policy,satisfied -->\n"
                   "| old |\n<!-- end coopenv report -->\nafter\n")
    assert report.main(["--check", str(doc)]) == 1
    assert report.main(["--update", str(doc)]) == 0
    assert report.main(["--check", str(doc)]) == 0
    text = doc.read_text()
    assert text.startswith("before\n") and text.endswith("after\n")
    assert "| `reach/v1` (seeds overridden) | ppc |" in text
    # a changed result makes the document stale again
    result["summary"]["satisfaction_rate"] = 0.5
    (tmp_path / "results" / "r.json").write_text(json.dumps(result))
    assert report.main(["--check", str(doc)]) == 1


def test_the_readme_and_the_docs_tables_are_what_the_committed_results_make():
    assert report.main(["--check", str(ROOT / "README.md"), str(ROOT / "docs" / "benchmark.md"),
                        str(ROOT / "docs" / "robustness.md")]) == 0
    for page in (ROOT / "README.md", ROOT / "docs" / "benchmark.md"):
        assert "<!-- coopenv report: docs/results/*.json" in page.read_text(), page


def test_the_committed_results_cover_ppc_on_every_suite_and_each_reference_on_its_own():
    docs = report.load_results(RESULTS)
    by = {(d["suite"], next(iter(d["policy"].values()))["spec"]) for d in docs}
    for suite in SUITES:
        assert (suite, "ppc") in by, suite
    for reference, family in REFERENCES.items():
        assert (f"{family}/v1", f"train/reference/{reference}") in by, reference
    for d in docs:
        assert d["in_suite"] and d["schema"] == benchmark.SCHEMA and len(d["episodes"]) == d["summary"]["episodes"]
        assert d["suite_definition"] == {**json.loads(json.dumps(benchmark.asdict(SUITES[d["suite"]]))),
                                         "metrics": list(SUITES[d["suite"]].metrics)}, d["suite"]


def test_the_figures_are_drawn(tmp_path):
    pytest.importorskip("matplotlib")
    paths = report.figures(report.load_results(RESULTS[:3]), tmp_path)
    assert [p.name for p in paths] == ["benchmark_robustness.png", "benchmark_profiles.png"]
    assert all(p.stat().st_size > 5000 for p in paths)

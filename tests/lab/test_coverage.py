"""coopenv coverage (coopenv.lab.coverage): the rows, the summary's arithmetic, the tables, and PPC
on the formula the corridor case of the issue names."""

import json

import pytest

from coopenv.lab.coverage import COVERAGE_SCHEMA, FAMILY_LEADER, coverage_tables, formula_row, main, summarise
from coopenv.lab.statistics import wilson


def _row(accepted, reason=None, satisfied=None, ingredients=("reach",)):
    row = {"seed": 0, "text": "", "ingredients": list(ingredients), "accepted": accepted}
    if not accepted:
        row.update(reason=reason, message="...")
    elif satisfied is not None:
        row.update(satisfied=satisfied, failure_reason=None if satisfied else "funnel violated")
    return row


def test_the_summary_counts_acceptance_satisfaction_and_refusals():
    rows = [_row(True, satisfied=True, ingredients=("reach", "obstacle")), _row(True, satisfied=False),
            _row(False, "force"), _row(False, "obstacle", ingredients=("reach", "obstacle")), _row(False, "force")]
    s = summarise(rows)
    assert (s["formulas"], s["accepted"], s["accepted_rate"]) == (5, 2, 0.4)
    assert (s["satisfied"], s["satisfied_rate"]) == (1, 0.5)
    assert s["satisfied_ci95"] == list(wilson(1, 2))
    assert s["refused_by_reason"] == {"force": 2, "obstacle": 1}
    assert s["failures_by_reason"] == {"funnel violated": 1}
    assert s["accepted_by_ingredient"]["obstacle"] == {"accepted": 1, "formulas": 2}
    table = coverage_tables({"summary": s})
    assert "| 5 | 2 (40%) | 1/2 (50%) |" in table and "| force | 2 |" in table


def test_a_row_without_the_closed_loop_says_what_the_compiler_did():
    rows = [formula_row(seed, closed_loop=False) for seed in range(10)]
    assert all(r["accepted"] or r["reason"] in ("shape", "obstacle", "corridor", "force", "timing") for r in rows)
    assert any(r["accepted"] for r in rows)
    accepted = next(r for r in rows if r["accepted"])
    assert accepted["via_points"] >= 0 and 0 <= accepted["demand"] <= 1


def test_ppc_satisfies_the_corridor_case_the_compiler_used_to_refuse():
    from coopenv.lab.benchmark import parse_policy, run_leader_episode
    from coopenv.registration import FORMULA_ENV_ID

    text = "((p[1] <= 0.3) U[0,15] (norm(p - [0.8,0.2,0.4]) <= 0.1)) & G[15,20](norm(p - [0.8,0.2,0.4]) <= 0.1)"
    row = run_leader_episode(FORMULA_ENV_ID, 0, parse_policy("ppc"), {"task": text, **FAMILY_LEADER})
    assert "no_baseline" not in row
    assert row["satisfied"] and row["robustness"] >= 0.01 and row["constraint_margin"] > 0


def test_the_command_writes_a_result_and_prints_its_tables(tmp_path, capsys):
    out = tmp_path / "coverage.json"
    assert main(["--formulas", "4", "--seed-start", "0", "--no-closed-loop", "--out", str(out)]) == 0
    document = json.loads(out.read_text())
    assert document["schema"] == COVERAGE_SCHEMA and len(document["rows"]) == 4
    assert main(["--table", str(out)]) == 0
    assert "| formulas | accepted |" in capsys.readouterr().out
    bad = tmp_path / "other.json"
    bad.write_text(json.dumps({"schema": "something else"}))
    assert main(["--table", str(bad)]) == 2


@pytest.mark.parametrize("argv", [["--formulas", "0"], ["--jobs", "0"], ["--seed-start", "-1"]])
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        main(argv)

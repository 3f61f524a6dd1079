"""The benchmark: suites, any policy, one results format, the same rows however the episodes run."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from coopenv.lab import benchmark
from coopenv.lab.benchmark import SCHEMA, SUITES, parse_policy, resolve_suite

ROOT = Path(__file__).resolve().parents[2]
BEFORE = json.loads((Path(__file__).parent / "ppc_before_benchmark.json").read_text())
#: the fields of a row that must not depend on how or where the episode ran
SAME = ("seed", "task", "robustness", "final", "satisfied", "termination", "violation_rate", "effort_N",
        "reach_times", "constraint_margin")


def _cli(*args, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "coopenv", "benchmark", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, env={**os.environ, **(env or {})}, timeout=900)


def test_every_family_and_the_paper_has_a_versioned_suite_on_held_out_seeds():
    families = {"reach", "sequence", "lift", "avoid", "either", "until", "mix", "patrol", "slalom", "narrow", "dwell",
                "paper"}
    assert families <= {s.name for s in SUITES.values()}
    for suite in SUITES.values():
        assert suite.id == f"{suite.name}/v{int(suite.id.split('/v')[1])}"
        assert suite.seed_start >= 10_000 and suite.episodes >= 1 and suite.physics_hz in (120, 240)
        assert suite.kind in ("leader", "team") and (suite.env_id is None) == (suite.kind == "team")
    assert resolve_suite("reach") is SUITES["reach/v1"] and resolve_suite("reach/v1") is SUITES["reach/v1"]
    assert any(s.kind == "team" for s in SUITES.values())


def test_ppc_through_the_benchmark_gives_the_old_evaluations_rows_to_the_last_digit():
    """tests/lab/ppc_before_benchmark.json: coopenv evaluate's rows before its episode loop became
    the benchmark's (reach and avoid, seeds 10000-10003)."""
    for family, old_rows in BEFORE["episodes"].items():
        suite = SUITES[f"{family}/v1"]
        assert suite.env_id == BEFORE["env_ids"][family]
        rows = benchmark.run_suite(suite, {None: parse_policy("ppc")}, [r["seed"] for r in old_rows], jobs=2)
        for old, new in zip(old_rows, rows):
            assert {k: old[k] for k in SAME} == {k: new[k] for k in SAME}, (family, old["seed"])


def test_a_factory_in_a_module_outside_the_repository_scores_through_the_command_line(tmp_path):
    (tmp_path / "my_leaders.py").write_text(
        "from coopenv.envs import baseline_leader\n\n"
        "def make_ppc(env):\n    return baseline_leader(env)\n\n"
        "def make_still(env):\n    return lambda obs: [0.0] * 6\n")
    out = tmp_path / "ppc.json"
    done = _cli("--suite", "reach", "--policy", "my_leaders:make_ppc", "--episodes", "2", "--jobs", "2",
                "--out", str(out), cwd=tmp_path, env={"PYTHONPATH": str(tmp_path)})
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    assert result["schema"] == SCHEMA and result["suite"] == "reach/v1" and result["in_suite"] is False
    assert result["policy"] == {"all": {"spec": "my_leaders:make_ppc", "resolved": "factory my_leaders:make_ppc"}}
    assert result["seeds"] == [10_000, 10_001] and [r["seed"] for r in result["episodes"]] == [10_000, 10_001]
    assert result["summary"]["satisfaction_rate"] == 1.0
    # the same by file path, from another folder; a leader that outputs zeros meets no reach task
    other = tmp_path / "elsewhere"
    other.mkdir()
    done = _cli("--suite", "reach", "--policy", f"{tmp_path / 'my_leaders.py'}:make_still", "--episodes", "1",
                "--out", str(tmp_path / "still.json"), cwd=other)
    assert done.returncode == 0, done.stderr
    still = json.loads((tmp_path / "still.json").read_text())["summary"]
    assert still["satisfaction_rate"] == 0.0 and still["robustness_mean"] < 0 and still["effort_mean"] == 0.0


def test_the_zeros_leader_scores_nothing_on_reach():
    rows = benchmark.run_suite(SUITES["reach/v1"], {None: parse_policy("zeros")}, [10_000, 10_001, 10_002])
    summary = benchmark.summarise(rows)
    assert summary["satisfaction_rate"] == 0.0 and summary["satisfaction_ci95"][0] == 0.0
    assert all(r["robustness"] < 0 for r in rows)


def _lines(stderr: str) -> list[str]:
    """stderr's lines without the banner pybullet's C library prints on import."""
    return [line for line in stderr.strip().splitlines() if not line.startswith("pybullet build time")]


def _refused(capsys, *args) -> str:
    """The one line a refused command ends with (argparse's usage may come before it), run in this
    process (the command line's own path is the subprocess check below)."""
    with pytest.raises(SystemExit) as exit_:
        benchmark.main(list(args))
    assert exit_.value.code == 2, args
    last = _lines(capsys.readouterr().err)[-1]
    assert last.startswith("coopenv benchmark: "), last
    return last


def test_every_bad_suite_spec_or_override_is_refused_in_one_line_before_any_episode(tmp_path, capsys):
    (tmp_path / "wrong.py").write_text("def short(env):\n    return lambda obs: [0.0] * 3\n"
                                       "def nothing(env):\n    return 3\n")
    (tmp_path / "empty").mkdir()
    refused = lambda *args: _refused(capsys, *args)  # noqa: E731
    assert "no suite 'rech'" in refused("--suite", "rech", "--policy", "ppc")
    assert "--policy is required" in refused("--suite", "reach")
    assert "cannot import 'no_such_module'" in refused("--suite", "reach", "--policy", "no_such_module:f")
    assert "has no callable 'absent'" in refused("--suite", "reach", "--policy", f"{tmp_path / 'wrong.py'}:absent")
    assert "neither an SB3 run" in refused("--suite", "reach", "--policy", str(tmp_path / "empty"))
    assert "not one of" in refused("--suite", "reach", "--policy", "pcc")
    assert "ROLE=SPEC is for team suites" in refused("--suite", "reach", "--policy", "follower=ppc")
    assert "an SB3 leader run" in refused("--suite", "team-reach", "--policy", str(ROOT / "train/reference/ppo_reach"))
    assert "an RLlib team run" in refused("--suite", "reach", "--policy", str(ROOT / "train/reference/rllib_team"))
    assert "the role must be follower or leader" in refused("--suite", "team-reach", "--policy", "robot=ppc")
    assert "below 10000, the training seeds" in refused("--suite", "reach", "--policy", "ppc", "--seed-start", "5")
    assert "must be a positive integer" in refused("--suite", "reach", "--policy", "ppc", "--episodes", "0")
    assert "give one" in refused("--suite", "reach", "--policy", "ppc", "--jobs", "2", "--address", "auto")
    assert "a leader suite takes one" in refused("--suite", "reach", "--policy", "ppc", "--policy", "zeros")
    # resolved on the first task, before any episode runs (no result file); through the command line, one line
    out = tmp_path / "never.json"
    for factory, message in (("short", "its action has shape (3,)"), ("nothing", "returned int, not a callable")):
        done = _cli("--suite", "reach", "--policy", f"{tmp_path / 'wrong.py'}:{factory}", "--out", str(out))
        assert done.returncode == 2 and message in done.stderr and len(_lines(done.stderr)) == 1, done.stderr
        assert not out.exists()
    done = _cli("--suite", "rech", "--policy", "ppc")
    assert done.returncode == 2 and _lines(done.stderr)[-1].startswith("coopenv benchmark: error: --suite: no suite")


def test_the_result_document_has_every_field_of_the_schema(tmp_path):
    out = tmp_path / "r.json"
    assert benchmark.main(["--suite", "avoid", "--policy", "ppc", "--episodes", "1", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    for key in ("schema", "suite", "in_suite", "suite_definition", "policy", "coopenv_version", "commit",
                "physics_hz", "seeds", "episodes", "summary", "run"):
        assert key in doc, key
    assert doc["physics_hz"] == 240 and doc["suite_definition"]["env_id"] == "CoopManipAvoid-v0"
    row = doc["episodes"][0]
    for key in ("seed", "satisfied", "robustness", "effort_N", "termination", "constraint_cost", "constraint_margin"):
        assert key in row, key
    assert row["constraint_cost"] == 0.0 and row["constraint_margin"] > 0
    for key in ("satisfaction_rate", "satisfaction_ci95", "robustness_mean", "robustness_ci95", "robustness_iqm",
                "robustness_iqm_ci95", "effort_mean", "failures", "constraint_violations"):
        assert key in doc["summary"], key
    assert doc["run"]["episodes_per_second"] > 0


@pytest.mark.slow
def test_the_ray_path_gives_the_same_rows_as_jobs(tmp_path):
    pytest.importorskip("ray")
    port = "6391"
    started = subprocess.run(["ray", "start", "--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                              "--disable-usage-stats"], capture_output=True, text=True, timeout=180)
    assert started.returncode == 0, started.stderr
    try:
        out_ray = tmp_path / "ray.json"
        done = _cli("--suite", "reach", "--policy", "ppc", "--episodes", "2", "--address", f"127.0.0.1:{port}",
                    "--out", str(out_ray))
        assert done.returncode == 0, done.stderr
    finally:
        subprocess.run(["ray", "stop", "--force"], capture_output=True, timeout=120)
    ray_rows = json.loads(out_ray.read_text())["episodes"]
    job_rows = benchmark.run_suite(SUITES["reach/v1"], {None: parse_policy("ppc")}, [10_000, 10_001], jobs=2)
    assert [{k: r[k] for k in SAME} for r in ray_rows] == [{k: r[k] for k in SAME} for r in job_rows]
    assert json.loads(out_ray.read_text())["run"]["ray_address"] == f"127.0.0.1:{port}"


@pytest.mark.slow
def test_a_team_suite_scores_the_paper_team_and_a_learned_role(tmp_path):
    pytest.importorskip("ray")
    rows = benchmark.run_suite(SUITES["team-reach/v1"], {None: parse_policy("ppc", team=True)}, [10_000])
    assert rows[0]["satisfied"] and 0.8 <= rows[0]["load_share"] <= 1.2 and rows[0]["release_speed"] < 0.01
    learned = {"follower": parse_policy("follower=train/reference/rllib_followers", team=True)}
    rows = benchmark.run_suite(SUITES["team-reach/v1"], learned, [10_000])
    assert rows[0]["satisfied"] and rows[0]["release_drift_m"] < 0.05
    doc = benchmark.result_document(SUITES["team-reach/v1"], learned, [10_000], rows, 1.0, 1, None)
    assert doc["policy"]["follower"]["resolved"].startswith("RLlib run, roles ['follower']")


def test_a_team_factory_plays_its_role_with_the_reset_parallel_env(tmp_path):
    (tmp_path / "team_leader.py").write_text(
        "from coopenv.envs import baseline_policies\n\n"
        "def make(penv):\n    policies = baseline_policies(penv)\n    return policies['leader_0']\n")
    spec = parse_policy(f"leader={tmp_path / 'team_leader.py'}:make", team=True)
    rows = benchmark.run_suite(SUITES["team-reach/v1"], {"leader": spec}, [10_000])
    assert rows[0]["satisfied"]


def test_the_docs_example_factory_scores_through_the_command_line(tmp_path):
    text = (ROOT / "docs" / "benchmark.md").read_text()
    block = text.split("# my_leader.py:", 1)[1].split("```", 1)[0]
    (tmp_path / "my_leader.py").write_text("# my_leader.py:" + block)
    out = tmp_path / "mine.json"
    done = _cli("--suite", "reach", "--policy", "my_leader.py:make", "--episodes", "1", "--out", str(out),
                cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads(out.read_text())["summary"]
    assert summary["episodes"] == 1 and summary["failures"] == 0 and summary["effort_mean"] > 0
    # a spring and a damper toward the funnel's target meets reach seed 10000 (measured: robustness 0.068;
    # 4 of 4 seeds from 10000; the zeros leader: about -0.66)
    assert summary["satisfaction_rate"] == 1.0 and summary["robustness_mean"] > 0.03, summary


def test_list_prints_every_suite_with_its_env_seeds_and_rate(capsys):
    assert benchmark.main(["--list"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert [line.split()[0] for line in lines] == list(SUITES)
    assert "CoopManipReach-v0" in lines[0] and "seeds 10000-10099" in lines[0] and "240 Hz" in lines[0]

"""The command-line scripts refuse bad arguments in one argparse line with exit status 2."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CASES = [
    ("baselines/ppc_leader.py", ["--mass", "-1"], "--mass"),
    ("baselines/ppc_leader.py", ["--duration", "0"], "--duration"),
    ("baselines/ppc_leader.py", ["--seed", "-1"], "--seed"),
    ("baselines/ppc_leader.py", ["--task", "reach", "--margin", "5"], "margin 5.0 is not below the radius"),
    ("baselines/ppc_leader.py", ["--followers", "9"], "largest team that fits is 5 robots"),
    ("baselines/ppc_leader.py", ["--followers", "10", "--object", "1x1x0.02"], "largest team that fits is 10 robots"),
    ("baselines/ppc_leader.py", ["--object", "1.5x0.5"], "--object: expected three positive lengths"),
    ("baselines/ppc_leader.py", ["--task", "reech"], "unknown task 'reech'"),
    ("baselines/ppc_leader.py", ["--task", "F[0,20](norm(p - [0,0,0.7]) <= 0.1)"], "outside the team's vertical"),
    ("train/train_leader.py", ["--timesteps", "0"], "--timesteps"),
    ("train/train_leader.py", ["--seed", "-3"], "--seed"),
    ("train/train_leader.py", ["--task", "nope"], "no hyperparameter file"),
    ("train/train_leader.py", ["--resume", "/nonexistent/run"], "--resume"),
    ("train/evaluate.py", ["--episodes", "0"], "--episodes"),
    ("train/evaluate.py", ["--seed-start", "-1"], "--seed-start"),
    ("train/evaluate.py", ["--models", "/nonexistent/model"], "--models"),
    ("baselines/teleop_leader.py", ["--task", "reech"], "unknown task 'reech'"),
    ("baselines/teleop_leader.py", ["--no-gui"], "--no-gui needs --script"),
]


@pytest.mark.parametrize("script,argv,message", CASES, ids=[f"{c[0].split('/')[-1]} {' '.join(c[1])}" for c in CASES])
def test_bad_arguments_get_one_line_and_exit_status_2(script, argv, message):
    out = subprocess.run([sys.executable, script, *argv], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert "error:" in last and message in last, out.stderr
    assert "Traceback" not in out.stderr

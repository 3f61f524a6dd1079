"""The package's front door: light imports and the Gymnasium registration (fresh interpreters)."""

import subprocess
import sys
from pathlib import Path

import pytest


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_importing_the_stl_layer_loads_no_simulator_or_environment_api():
    heavy = "('pybullet', 'pettingzoo', 'gymnasium')"
    code = f"import sys, coopenv.stl; print(sorted(m for m in {heavy} if m in sys.modules))"
    assert _run(code) == "[]"


@pytest.mark.parametrize("order", ["coopenv, gymnasium", "gymnasium, coopenv"])
def test_ids_are_registered_by_string_entry_points_in_either_import_order(order):
    code = (
        f"import sys; import {order}; import gymnasium as gym\n"
        "print('CoopManipReach-v0' in gym.registry, gym.spec('CoopManip-v0').entry_point,\n"
        "      'coopenv.envs.leader_env' in sys.modules, 'pybullet' in sys.modules)\n"
        "env = gym.make('CoopManipReach-v0'); print(type(env.unwrapped).__name__); env.close()"
    )
    lines = _run(code).splitlines()
    assert lines[0] == "True coopenv.envs.leader_env:CoopManipEnv False False"
    assert lines[-1] == "CoopManipEnv"


def test_pettingzoo_factories_load_on_first_use():
    code = "import sys, coopenv; print('coopenv.envs' in sys.modules); print(coopenv.parallel_env().possible_agents)"
    lines = _run(code).splitlines()
    assert lines[0] == "False" and "leader_0" in lines[-1]


def test_every_subpackage_is_installed():
    """pyproject's explicit package list names every package folder (a missing one installs
    nothing of it outside an editable checkout)."""
    from pathlib import Path

    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

    root = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(root).parts) for p in (root / "coopenv").rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)


def test_no_function_in_the_package_or_the_scripts_is_longer_than_80_lines():
    """Long functions hide what they do; the package, train/ and baselines/ keep each under 80 lines."""
    import ast

    root = Path(__file__).resolve().parents[1]
    long = []
    for folder in ("coopenv", "train", "baselines"):
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    length = node.end_lineno - node.lineno + 1
                    if length > 80:
                        long.append(f"{path.relative_to(root)}:{node.name} ({length} lines)")
    assert not long, long

"""The layers of the README import only the layers below them (read from the source)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: layer rank of each part of the package; a module may import its own rank or lower.
RANKS = {
    "__init__": 0,  # the package root: the registration only (environments load lazily)
    "cli": 0,
    "registration": 0,
    "jit": 0,
    "validation": 0,
    "resources": 0,
    "extras": 0,
    "spatial": 1,
    "sim": 2,
    "actuation": 3,
    "stl": 3,
    "control": 4,
    "team": 5,
    "teleop": 6,
    "envs": 7,
    "datasets": 8,
    "multiagent_data": 8,
    "lab": 8,  # the learning and benchmark layer: training, evaluation, imitation, the scripts' logic
    "bench": 9,
    "soak": 9,
    "__main__": 10,  # the coopenv command line, over every job
}


def _part(module: str) -> str:
    return module.split(".")[1] if module.count(".") else "__init__"


def imported_from(node: ast.ImportFrom, package: str) -> str:
    """The module a ``from ... import`` names, a relative one resolved inside ``package``."""
    if not node.level:
        return node.module or ""
    base = package.split(".")[: len(package.split(".")) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(path: Path, package: str):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield imported_from(node, package)
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def _modules():
    """(path, dotted name, the package its relative imports start from); a package's
    __init__ counts as one level deeper, so that ``from .x`` resolves inside it."""
    for path in sorted((ROOT / "coopenv").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        package = ".".join(parts) if parts[-1] == "__init__" else ".".join(parts[:-1])
        yield path, ".".join(parts), package


@pytest.mark.parametrize("path,name,package", list(_modules()), ids=lambda v: str(v) if isinstance(v, str) else "")
def test_lower_layers_never_import_higher_ones(path, name, package):
    own = _part(name)
    if own == "__init__":
        return
    for mod in _imports(path, package):
        if mod.startswith("coopenv.") or mod == "coopenv":
            target = _part(mod)
            assert target in RANKS, f"{name} imports {mod}"
            assert RANKS[target] <= RANKS[own], f"{name} (layer {own}) imports {mod} (layer {target})"


@pytest.mark.parametrize("script", ["coopenv/lab/ppc_leader.py", "coopenv/lab/hold_demo.py"])
def test_scripts_use_the_team_loop_not_the_environments(script):
    mods = list(_imports(ROOT / script, "coopenv.lab"))
    assert not any(m.startswith("coopenv.envs") for m in mods), mods

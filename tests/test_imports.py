"""The repository's import graph: no module edits ``sys.path``, no import cycle among the
package's modules (imports inside functions included), and the scripts are thin callers of the
installed package, never of each other."""

import ast
from pathlib import Path

import pytest

from tests.test_layers import imported_from

ROOT = Path(__file__).resolve().parents[1]
SCRIPT_DIRS = ("train", "baselines", "docs")


def _python_files():
    for folder in ("coopenv", "tests", *SCRIPT_DIRS):
        yield from sorted((ROOT / folder).rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def sys_path_edits(tree: ast.AST) -> list[int]:
    """Lines that change ``sys.path``: a method call on it (insert, append, extend, remove, ...),
    an assignment to it or to a slice of it, or an augmented assignment."""
    def is_sys_path(node):
        return (isinstance(node, ast.Attribute) and node.attr == "path" and isinstance(node.value, ast.Name)
                and node.value.id == "sys")

    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and is_sys_path(node.func.value):
            lines.append(node.lineno)
        elif isinstance(node, (ast.Assign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if is_sys_path(t) or (isinstance(t, ast.Subscript) and is_sys_path(t.value)):
                    lines.append(node.lineno)
    return lines


def imported_modules(path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that the file at ``path`` imports (anywhere in it), relative imports
    resolved; ``from package import name`` counts as the submodule where ``name`` is one."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = imported_from(node, package)
            targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in known else module for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known and "." in target:
                target = target.rpartition(".")[0]
            if target in known and target != name:
                out.add(target)
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan): each an import cycle."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def package_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in sorted((ROOT / "coopenv").rglob("*.py"))}
    return {name: imported_modules(path, set(files)) for name, path in files.items()}


@pytest.mark.parametrize("path", list(_python_files()), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_file_edits_sys_path(path):
    assert sys_path_edits(ast.parse(path.read_text())) == [], f"{path.relative_to(ROOT)} edits sys.path"


def test_the_sys_path_check_sees_each_kind_of_edit():
    for code in ("import sys\nsys.path.insert(0, 'x')", "import sys\nsys.path[:0] = ['x']",
                 "import sys\nsys.path += ['x']", "import sys\nsys.path = ['x']", "import sys\nsys.path.append('x')"):
        assert sys_path_edits(ast.parse(code)) == [2], code
    assert sys_path_edits(ast.parse("import sys\nprint(sys.path[0])")) == []


def test_the_package_has_no_import_cycle():
    graph = package_graph()
    assert len(graph) > 50 and "coopenv.lab.train_multiagent" in graph
    assert "coopenv.lab.rllib_policies" in graph["coopenv.lab.evaluate_multiagent"]  # lazy and top-level seen
    assert cycles(graph) == []


def test_the_cycle_check_finds_a_cycle_through_a_lazy_import(tmp_path):
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("path", [p for d in SCRIPT_DIRS for p in sorted((ROOT / d).rglob("*.py"))
                                  if p.name != "__init__.py"], ids=lambda p: str(p.relative_to(ROOT)))
def test_scripts_import_the_installed_package_and_no_other_script(path):
    scripts = {p.stem for d in SCRIPT_DIRS for p in (ROOT / d).glob("*.py")}
    first_party = {"train", "baselines", "docs", "tests", *scripts}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            pytest.fail(f"{path.relative_to(ROOT)}:{node.lineno}: a relative import in a script")
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module] if isinstance(node, ast.ImportFrom) else [])
        for name in names:
            assert name.split(".")[0] not in first_party, f"{path.relative_to(ROOT)}:{node.lineno} imports {name}"


@pytest.mark.parametrize("path", sorted([*(ROOT / "train").glob("*.py"), *(ROOT / "baselines").glob("*.py")]),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_training_and_baseline_scripts_are_thin_callers_of_the_package(path):
    tree = ast.parse(path.read_text())
    assert not [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef))], path.name
    calls = [n.module for n in tree.body if isinstance(n, ast.ImportFrom) and n.module]
    assert any(m.startswith("coopenv.lab.") for m in calls), f"{path.name} does not call the package's library"
    assert len([n for n in tree.body if not isinstance(n, ast.Expr)]) <= 4, f"{path.name} does more than call"


def test_the_package_never_imports_the_scripts():
    for path in sorted((ROOT / "coopenv").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module] if isinstance(node, ast.ImportFrom) and not node.level else [])
            for name in names:
                assert (name or "").split(".")[0] not in {"train", "baselines", "docs", "tests"}, (path, name)

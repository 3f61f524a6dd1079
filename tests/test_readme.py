"""The README and docs/ stay true: every Python block of the README runs, and every relative link
of the README and of docs/*.md resolves to a file (and, with an anchor, to one of its headings)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _blocks(text, language):
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def _outside_code(text):
    return re.sub(r"```.*?```", "", text, flags=re.S)


def _anchor(heading):
    slug = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return slug.replace(" ", "-")


@pytest.mark.parametrize("index", range(len(_blocks((ROOT / "README.md").read_text(), "python"))))
def test_readme_python_block_runs(index, monkeypatch):
    monkeypatch.chdir(ROOT)
    code = _blocks((ROOT / "README.md").read_text(), "python")[index]
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "__readme__"})


def test_readme_has_python_quick_starts_and_stays_a_front_door():
    text = (ROOT / "README.md").read_text()
    assert len(_blocks(text, "python")) >= 2
    assert len(text.splitlines()) <= 220
    assert len(text.splitlines()) <= 150
    assert max(len(line) for line in text.splitlines()) <= 160


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    text = _outside_code(page.read_text())
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    assert links or page.name != "README.md"
    for link in links:
        if re.match(r"^[a-z]+:", link):
            continue
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        assert target.exists(), f"{page.name}: {link} does not resolve"
        if anchor and target.suffix == ".md":
            headings = [_anchor(h) for h in re.findall(r"^#+ (.*)$", target.read_text(), flags=re.M)]
            assert anchor in headings, f"{page.name}: {link}: no heading #{anchor}"

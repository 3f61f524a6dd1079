"""Every documented command stays true: each command line of the README and of the docs' pages names
a subcommand or script that exists and only options its parser knows, every subcommand's ``--help``
runs, and the subcommands no other test runs run here on a short budget."""

import argparse
import importlib
import json
import re
import shlex
import sys
from pathlib import Path
from unittest import mock

import pytest

from coopenv.__main__ import SUBCOMMANDS, main

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]  # the pages that teach (not the record)
#: how a documented command line names its module: a script path or ``python -m``
SCRIPTS = {**{f"baselines/{m}.py": f"coopenv.lab.{m}" for m in ("ppc_leader", "teleop_leader", "hold_demo")},
           **{f"train/{m}.py": f"coopenv.lab.{m}" for m in (
               "train_leader", "train_multiagent", "evaluate", "evaluate_multiagent", "imitate", "clone_followers",
               "compare_followers", "curves", "plot_curves", "throughput")}}


def documented_commands():
    """``(page, module, argv)`` of every ``coopenv ...``, ``python baselines|train/...`` and
    ``python -m coopenv...`` command in the pages' shell blocks (continuations joined, chains split)."""
    for page in PAGES:
        for block in re.findall(r"```bash\n(.*?)```", page.read_text(), flags=re.S):
            text = block.replace("\\\n", " ")
            for line in text.splitlines():
                lexer = shlex.shlex(line, posix=True, punctuation_chars="&;|")
                lexer.whitespace_split = True  # words as the shell splits them; # starts a comment
                tokens, parts = list(lexer), [[]]
                for token in tokens:
                    parts.append([]) if set(token) <= set("&;|") else parts[-1].append(token)
                for words in parts:
                    if not words:
                        continue
                    if words[0] == "coopenv" and len(words) > 1 and not words[1].startswith("-"):
                        yield page.name, SUBCOMMANDS[words[1]].module, words[2:]
                    elif words[:1] == ["python"] and len(words) > 1 and words[1] in SCRIPTS:
                        yield page.name, SCRIPTS[words[1]], words[2:]
                    elif words[:2] == ["python", "-m"] and words[2].startswith("coopenv"):
                        module = {"coopenv": "coopenv.__main__"}.get(words[2], words[2])
                        if module == "coopenv.__main__":
                            yield page.name, SUBCOMMANDS[words[3]].module, words[4:]
                        else:
                            yield page.name, module, words[3:]


class _Parser(Exception):
    def __init__(self, parser):
        self.parser = parser


def parser_of(module: str, argv: list[str]) -> argparse.ArgumentParser:
    """The parser ``module.main(argv)`` parses with (caught before it parses), and for a command with
    subcommands (``datasets collect``) the subcommand's own."""
    def capture(self, args=None, namespace=None):
        raise _Parser(self)

    with mock.patch.object(argparse.ArgumentParser, "parse_args", capture):
        try:
            importlib.import_module(module).main(list(argv))
        except _Parser as found:
            parser = found.parser
        else:
            raise AssertionError(f"{module}.main parsed no arguments")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and argv and argv[0] in action.choices:
            return action.choices[argv[0]]
    return parser


COMMANDS = sorted(set((page, module, tuple(argv)) for page, module, argv in documented_commands()))


def test_the_pages_document_commands_of_each_kind():
    modules = {module for _, module, _ in COMMANDS}
    assert {"coopenv.lab.ppc_leader", "coopenv.lab.train_leader", "coopenv.lab.train_multiagent",
            "coopenv.lab.evaluate", "coopenv.datasets"} <= modules
    assert len(COMMANDS) >= 15


@pytest.mark.parametrize("page, module, argv", COMMANDS, ids=lambda v: v if isinstance(v, str) else " ".join(v))
def test_a_documented_command_uses_only_options_its_parser_knows(page, module, argv):
    parser = parser_of(module, list(argv))
    known = set(parser._option_string_actions)
    for word in argv:
        if word.startswith("--"):
            assert word.split("=")[0] in known, f"{page}: {module} has no option {word}"


def test_the_option_check_sees_a_misspelt_option():
    parser = parser_of("coopenv.lab.ppc_leader", [])
    assert "--duration" in parser._option_string_actions and "--durations" not in parser._option_string_actions


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_subcommand_answers_help(name, capsys):
    with pytest.raises(SystemExit) as stop:
        main([name, "--help"])
    assert stop.value.code == 0
    assert f"coopenv {name}" in capsys.readouterr().out or name in ("datasets", "team-datasets", "bench", "soak")


@pytest.mark.parametrize("script", sorted((ROOT / "docs").glob("*.py")), ids=lambda p: p.name)
def test_every_docs_script_answers_help(script, monkeypatch, capsys):
    import runpy

    monkeypatch.setattr(sys, "argv", [str(script), "--help"])
    with pytest.raises(SystemExit) as stop:
        runpy.run_path(str(script), run_name="__main__")
    assert stop.value.code == 0 and "usage" in capsys.readouterr().out.lower()


def _run(*argv: str, capsys) -> str:
    """``coopenv ARGV`` in this process (its kernels compiled once for the whole suite); its output."""
    assert main(list(argv)) == 0
    return capsys.readouterr().out


@pytest.mark.slow
def test_the_subcommands_no_other_test_runs_run_on_a_short_budget(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    monkeypatch.chdir(tmp_path)
    bench = _run("bench", "--json", "--only", "raw_step_us", capsys=capsys)
    assert json.loads(bench.strip().splitlines()[-1])["raw_step_us"] > 0
    capacity = _run("capacity", "--followers", "2", "--duration", "1.5", "--resolution", "0.1", capsys=capsys)
    assert json.loads(capacity.strip().splitlines()[-1])["PAYLOAD_CAPACITY_KG"]["2"] > 0
    soak = _run("soak", "--steps", "30", "--json", capsys=capsys)
    assert json.loads(soak.strip().splitlines()[-1])["ok"]
    assert "max_grasp_error_m" in _run("hold-demo", "--seconds", "0.5", capsys=capsys)
    _run("team-datasets", "--episodes", "1", "--out", str(tmp_path / "team.h5"), capsys=capsys)
    assert (tmp_path / "team.h5").is_file()
    _run("datasets", "list", capsys=capsys)

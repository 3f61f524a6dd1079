"""A missing optional dependency is named in one line with the extra that brings it, for every
extra and every subcommand that needs one (the modules are hidden from the import system)."""

import sys

import pytest

from coopenv import extras
from coopenv.__main__ import SUBCOMMANDS, main

NEEDING = {name: sub for name, sub in SUBCOMMANDS.items() if sub.needs}


def _hide(monkeypatch, *modules):
    for module in modules:
        monkeypatch.setitem(sys.modules, module, None)  # find_spec and import both see it absent


def test_every_extra_has_a_subcommand_or_entry_point_that_names_it():
    assert set(extras.EXTRAS.values()) == {"train", "rllib", "datasets", "plot", "marl"}
    needed = {extras.EXTRAS[m] for sub in NEEDING.values() for m in sub.needs}
    assert needed == {"train", "rllib", "datasets", "plot", "marl"}


@pytest.mark.parametrize("name", sorted(NEEDING))
def test_a_subcommand_without_its_extra_is_refused_in_one_line(name, monkeypatch, capsys):
    module = NEEDING[name].needs[0]
    _hide(monkeypatch, module)
    assert main([name, "--help"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"coopenv {name} needs {module}" in err and f'pip install "coopenv[{extras.EXTRAS[module]}]"' in err


def test_the_datasets_command_without_minari_names_the_extra(monkeypatch, capsys):
    from coopenv import datasets

    _hide(monkeypatch, "minari")
    with pytest.raises(SystemExit) as stop:
        datasets.main(["list"])
    assert stop.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert 'pip install "coopenv[datasets]"' in last and "Traceback" not in last


def test_library_entry_points_raise_the_named_error(monkeypatch):
    from coopenv.envs.learned import algo_class
    from coopenv.lab.rllib_policies import load_policies

    _hide(monkeypatch, "stable_baselines3", "ray")
    with pytest.raises(extras.MissingExtra, match=r'coopenv\[train\]'):
        algo_class("ppo")
    with pytest.raises(extras.MissingExtra, match=r'coopenv\[rllib\]'):
        load_policies("anywhere")
    assert issubclass(extras.MissingExtra, ImportError)


def test_require_refuses_a_module_that_is_no_extra():
    with pytest.raises(ValueError, match="not an optional dependency"):
        extras.require("numpyy")
    extras.require("yaml")  # installed here: no error


def test_the_command_line_lists_its_subcommands_and_refuses_an_unknown_one(capsys):
    assert main(["--help"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in SUBCOMMANDS)
    assert main(["trian-leader"]) == 2
    assert "unknown subcommand 'trian-leader'" in capsys.readouterr().err
    assert main([]) == 2

"""Optional dependencies: which extra brings each, and a one-line refusal when one is missing.

coopenv's core (the simulation, the controllers, the environments) needs only its base
dependencies; training, datasets and plots need an extra (``pip install "coopenv[train]"``).
:func:`require` turns a missing one into :class:`MissingExtra`, an ImportError whose message names
the module and the install command, instead of a bare ``ModuleNotFoundError`` deep in a call.
"""

from __future__ import annotations

import importlib.util

__all__ = ["EXTRAS", "MissingExtra", "require", "missing"]

#: the importable module of each optional dependency -> the extra that installs it
EXTRAS = {
    "stable_baselines3": "train",
    "yaml": "train",
    "tensorboard": "train",
    "threadpoolctl": "train",
    "ray": "rllib",
    "torch": "rllib",
    "minari": "datasets",
    "h5py": "datasets",
    "matplotlib": "plot",
    "torchrl": "marl",
    "tensordict": "marl",
    "benchmarl": "marl",
    "supersuit": "marl",
}


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message says which extra brings it."""


def missing(*modules: str) -> list[str]:
    """The modules of ``modules`` that cannot be imported here."""
    return [m for m in modules if importlib.util.find_spec(m) is None]


def require(*modules: str, purpose: str = "this") -> None:
    """Raise :class:`MissingExtra` naming the first of ``modules`` that is not installed and the
    extra that brings it; a module with no extra in :data:`EXTRAS` is a ValueError (a typo)."""
    for module in modules:
        if module not in EXTRAS:
            raise ValueError(f"require: {module!r} is not an optional dependency of coopenv ({sorted(EXTRAS)})")
    absent = missing(*modules)
    if absent:
        extra = EXTRAS[absent[0]]
        raise MissingExtra(f"{purpose} needs {absent[0]}, which is not installed: pip install \"coopenv[{extra}]\"")

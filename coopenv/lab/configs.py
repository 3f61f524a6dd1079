"""Hyperparameter files: where they ship and how they compose.

The files live in the repository's ``train/configs/`` and are installed as the package
``coopenv._configs``, so that an installed coopenv trains with them from any folder. A file may
name a ``base:`` (another file, looked up beside it, then among the packaged ones): the base is
read first (its own base before it) and the file's keys laid over it, mappings merged key by key
and every other value replaced; ``unset:`` lists the base's keys (dotted paths, ``env_kwargs.damping_range``)
that the file removes. A file therefore states only how it differs from its base.
"""

from __future__ import annotations

import copy
from importlib.resources import files
from pathlib import Path

import yaml

from ..resources import packaged_file

__all__ = ["CONFIG_PACKAGE", "CONFIG_DIR", "config_file", "read_config", "compose"]

CONFIG_PACKAGE = "coopenv._configs"
#: the folder of the packaged hyperparameter files
CONFIG_DIR = Path(str(files(CONFIG_PACKAGE)))
_MAX_DEPTH = 8


def config_file(name: str) -> Path:
    """The packaged hyperparameter file ``name`` (``ppo_reach.yml``, ``rllib_reach_team.yml``)."""
    return packaged_file(CONFIG_PACKAGE, name)


def compose(base: dict, over: dict) -> dict:
    """``over`` laid on ``base``: mappings merged key by key (recursively), other values replaced;
    a new mapping, sharing nothing with either."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = compose(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _unset(cfg: dict, paths, file: Path) -> dict:
    """``cfg`` without the dotted ``paths``; a path that names no key of the base is refused."""
    if not isinstance(paths, list) or not all(isinstance(p, str) and p for p in paths):
        raise ValueError(f"{file}: unset must list dotted key paths, got {paths!r}")
    out = copy.deepcopy(cfg)
    for path in paths:
        *parents, leaf = path.split(".")
        node: object = out
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, dict) or leaf not in node:
            raise ValueError(f"{file}: unset {path!r}: its base has no such key")
        del node[leaf]
    return out


def _base_file(file: Path, name) -> Path:
    if not isinstance(name, str) or not name:
        raise ValueError(f"{file}: base must name a hyperparameter file, got {name!r}")
    beside = file.parent / name
    if beside.is_file():
        return beside
    try:
        return config_file(name)
    except FileNotFoundError:
        raise ValueError(f"{file}: base {name!r} is neither beside it nor a packaged config") from None


def _load(file: Path, depth: int = 0) -> dict:
    if depth > _MAX_DEPTH:
        raise ValueError(f"{file}: bases nested deeper than {_MAX_DEPTH} (a cycle?)")
    with open(file) as fh:
        cfg = yaml.safe_load(fh)
    if not isinstance(cfg, dict):
        raise ValueError(f"{file} must be a mapping, got {type(cfg).__name__}")
    if "base" not in cfg:
        if "unset" in cfg:
            raise ValueError(f"{file}: unset needs a base")
        return cfg
    cfg = dict(cfg)
    base = _load(_base_file(file, cfg.pop("base")), depth + 1)
    if "unset" in cfg:
        base = _unset(base, cfg.pop("unset"), file)
    return compose(base, cfg)


def read_config(file: Path | str, required: str | None = None, hint: str = "") -> dict:
    """A YAML hyperparameter file, its bases composed (module docstring), as a mapping that holds
    ``required`` when one is named (ValueError otherwise)."""
    file = Path(file)
    if not file.is_file():
        raise ValueError(f"no hyperparameter file {file}{hint}")
    cfg = _load(file)
    if required is not None and required not in cfg:
        raise ValueError(f"{file} must be a mapping with {required!r}")
    return cfg

"""Files that ship inside the package (models, configs) and the writable cache folder.

Both work from any installation: a checkout installed in editable mode, a wheel in a read-only
``site-packages``, or a zip. Packaged files are found through :mod:`importlib.resources`; one that
does not lie on the file system (a zipped install) is copied once into :func:`cache_dir`, since
pybullet and YAML readers want a real path.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

__all__ = ["packaged_file", "cache_dir"]


def cache_dir(*parts: str) -> Path:
    """A writable folder for coopenv's caches: ``$COOPENV_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/coopenv``, else ``~/.cache/coopenv`` (``parts`` below it; not created)."""
    root = os.environ.get("COOPENV_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "coopenv"
    return base.joinpath(*parts)


def packaged_file(package: str, name: str) -> Path:
    """The absolute path of the data file ``name`` shipped in ``package`` (``coopenv._urdf``,
    ``coopenv._configs``). FileNotFoundError names both when the installation lacks it."""
    resource = files(package).joinpath(name)
    if not resource.is_file():
        raise FileNotFoundError(f"{package} has no file {name!r} in this installation")
    if isinstance(resource, Path):
        return resource.resolve()
    target = cache_dir("resources", package, name)
    data = resource.read_bytes()
    if not target.is_file() or target.read_bytes() != data:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    return target

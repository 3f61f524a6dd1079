"""Where the bundled models live: the repository's urdf/ folder, installed as ``coopenv._urdf``
and found through :mod:`importlib.resources` (:func:`coopenv.resources.packaged_file`), so that a
wheel installed anywhere finds them as a checkout does."""

from __future__ import annotations

from pathlib import Path

from ..resources import packaged_file

__all__ = ["urdf_path", "ROBOT_URDF", "OBJECT_URDF"]

ROBOT_URDF = "youbot.urdf"
OBJECT_URDF = "slab.urdf"
URDF_PACKAGE = "coopenv._urdf"


def urdf_path(name: str) -> Path:
    """Absolute path of a bundled URDF (``youbot.urdf`` or ``slab.urdf``)."""
    return packaged_file(URDF_PACKAGE, name)

"""Where the bundled models live (the repository's urdf/ folder, installed as coopenv._urdf)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["urdf_path", "ROBOT_URDF", "OBJECT_URDF"]

ROBOT_URDF = "youbot.urdf"
OBJECT_URDF = "slab.urdf"


def _urdf_dir() -> Path:
    try:
        from importlib.resources import files

        d = Path(str(files("coopenv._urdf")))
        if (d / ROBOT_URDF).is_file():
            return d
    except (ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parents[2] / "urdf"


def urdf_path(name: str) -> Path:
    """Absolute path of a bundled URDF (``youbot.urdf`` or ``slab.urdf``)."""
    return _urdf_dir() / name

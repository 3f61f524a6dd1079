"""Whether a task's targets lie where the team can take the object (its vertical workspace)."""

from __future__ import annotations

from ..sim import SceneConfig
from ..sim.workspace import team_workspace
from ..stl import Formula
from ..stl.funnels import FragmentError, fragment_tasks

__all__ = ["targets_outside_workspace"]


def targets_outside_workspace(formula: Formula, scene: SceneConfig | None = None) -> list[str]:
    """One line for each target of ``formula`` (the centres of the paper's fragment) whose
    height lies outside the vertical workspace of the team in ``scene``; empty when all are
    inside, or when the formula is outside the fragment (no targets to check)."""
    try:
        targets = fragment_tasks(formula)
    except FragmentError:
        return []
    ws = team_workspace(scene)
    lines = []
    for _, _, centre, _, text in targets:
        z = float(centre[2])
        if not ws.contains(z):
            side = ws.limit_above if z > ws.z_max else ws.limit_below
            lines.append(
                f"{text}: its centre's height {z:.3f} m lies outside the team's vertical workspace "
                f"[{ws.z_min:.3f}, {ws.z_max:.3f}] m (beyond it: {side})"
            )
    return lines

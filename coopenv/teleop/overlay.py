"""What a person leading the team sees in pybullet's GUI: the task and how well it is going.

:class:`TaskOverlay` draws each target region of the task's formula (every ``norm(p - c) <= r``
predicate) as a translucent sphere, the active one highlighted, and keeps live text above the
object: the task, the active deadline and the time left, the online monitor's robustness interval
and the key help. It moves the GUI camera to frame the team and follow the object. Every pybullet
call goes through the world's own client. The spheres are visual-only bodies (no collision, no
mass): they show in ``rgb_array`` frames too; the text and the camera exist only in a GUI window.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from ..stl.formula import Formula, NormBall

__all__ = ["TaskOverlay", "target_regions", "overlay_lines"]


def target_regions(formula: Formula) -> list[tuple[np.ndarray, float]]:
    """(centre, radius) of every ``norm(p - c) <= r`` predicate in the formula, each once."""
    found, stack = [], [formula]
    while stack:
        node = stack.pop()
        if isinstance(node, NormBall):
            if node.signal == "p" and node.inside:
                region = (np.array(node.center, dtype=float), float(node.radius))
                if not any(np.allclose(region[0], c) and region[1] == r for c, r in found):
                    found.append(region)
            continue
        for attr in ("operand", "left", "right"):
            child = getattr(node, attr, None)
            if isinstance(child, Formula):
                stack.append(child)
        stack.extend(getattr(node, "operands", ()))
    return found


def overlay_lines(task_text: str, t: float, deadline: float, interval, help_text: str = "") -> list[str]:
    """The overlay's text lines (pure: tested without a display)."""
    lo, hi = interval
    fmt = lambda v: "-inf" if v == -math.inf else ("+inf" if v == math.inf else f"{v:+.3f}")  # noqa: E731
    lines = [
        task_text if len(task_text) <= 90 else task_text[:87] + "...",
        f"t = {t:5.1f} s   active deadline {deadline:5.1f} s   left {max(deadline - t, 0.0):5.1f} s",
        f"robustness in [{fmt(lo)}, {fmt(hi)}]",
    ]
    if help_text:
        lines.append(help_text)
    return lines


class TaskOverlay:
    """Target spheres, live text and a following camera for one episode's world."""

    ACTIVE, OTHER = (0.1, 0.8, 0.2, 0.35), (0.3, 0.5, 1.0, 0.18)

    def __init__(self, world, formula: Formula, help_text: str = "", camera_distance: float = 1.8):
        self.world, self.cid = world, world.client_id
        self.help_text = help_text
        self.camera_distance = camera_distance
        self.regions = target_regions(formula)
        self.bodies = []
        for centre, radius in self.regions:
            shape = pb.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=self.OTHER, physicsClientId=self.cid)
            body = pb.createMultiBody(baseMass=0.0, baseVisualShapeIndex=shape, basePosition=list(centre),
                                      physicsClientId=self.cid)
            self.bodies.append(body)
        self._text_ids: list[int] = []
        self._active = None

    def update(self, t: float, object_position, active_target, deadline: float, interval, task_text: str) -> None:
        """Refresh the highlight, the text and the camera (call at the control rate)."""
        active = None
        if active_target is not None:
            for k, (centre, _) in enumerate(self.regions):
                if np.allclose(centre, active_target, atol=1e-6):
                    active = k
        if active != self._active:
            for k, body in enumerate(self.bodies):
                pb.changeVisualShape(body, -1, rgbaColor=self.ACTIVE if k == active else self.OTHER,
                                     physicsClientId=self.cid)
            self._active = active
        if not self.world.config.gui:
            return
        p = np.asarray(object_position, dtype=float)
        lines = overlay_lines(task_text, t, deadline, interval, self.help_text)
        for k, line in enumerate(lines):
            position = [p[0], p[1], p[2] + 0.95 - 0.09 * k]
            kwargs = {"replaceItemUniqueId": self._text_ids[k]} if k < len(self._text_ids) else {}
            item = pb.addUserDebugText(line, position, textColorRGB=[0.05, 0.05, 0.05], textSize=1.2,
                                       physicsClientId=self.cid, **kwargs)
            if k >= len(self._text_ids):
                self._text_ids.append(item)
        pb.resetDebugVisualizerCamera(self.camera_distance, 35.0, -32.0, list(p), physicsClientId=self.cid)

    def remove(self) -> None:
        for body in self.bodies:
            pb.removeBody(body, physicsClientId=self.cid)
        for item in self._text_ids:
            pb.removeUserDebugItem(item, physicsClientId=self.cid)
        self.bodies, self._text_ids = [], []

"""What a person leading the team sees in pybullet's GUI: the task and how well it is going.

:class:`TaskOverlay` draws each target region of the task's formula (every ``norm(p - c) <= r``
predicate) as a translucent sphere, the active one highlighted, each obstacle (``norm(p - c) >= r``)
as a red sphere and each corridor box of an until as a yellow plate, and keeps live text above the
object: the task, the active deadline and the time left, the online monitor's robustness interval
and the key help. It moves the GUI camera to frame the team and follow the object. Every pybullet
call goes through the world's own client. The spheres are visual-only bodies (no collision, no
mass): they show in ``rgb_array`` frames too; the text and the camera exist only in a GUI window.
A region wider than :attr:`TaskOverlay.SOLID_RADIUS` (the paper's 3 m target spheres) would
enclose the camera, and pybullet's software renderer draws no translucency: it is drawn as a ring
of beads on its equator around a marker at its centre, so the scene stays visible.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pybullet as pb

from ..stl.formula import Always, Formula, NormBall, Or, Until
from ..stl.planning import box_of
from ..validation import check_non_negative

__all__ = ["TaskOverlay", "target_regions", "keep_out_regions", "corridor_boxes", "region_boxes", "overlay_lines"]


def _nodes(formula: Formula):
    stack = [formula]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(node.children)


def _balls(formula: Formula, inside: bool) -> list[tuple[np.ndarray, float]]:
    found = []
    for node in formula.predicates():
        if isinstance(node, NormBall) and node.signal == "p" and node.inside == inside:
            region = (np.array(node.center, dtype=float), float(node.radius))
            if not any(np.allclose(region[0], c) and region[1] == r for c, r in found):
                found.append(region)
    return found


def target_regions(formula: Formula) -> list[tuple[np.ndarray, float]]:
    """(centre, radius) of every ``norm(p - c) <= r`` predicate in the formula, each once."""
    return _balls(formula, inside=True)


def keep_out_regions(formula: Formula) -> list[tuple[np.ndarray, float]]:
    """(centre, radius) of every ``norm(p - c) >= r`` predicate (the obstacles), each once."""
    return _balls(formula, inside=False)


def corridor_boxes(formula: Formula) -> list[tuple[np.ndarray, np.ndarray]]:
    """(lo, hi) of every box on the left of an until (a box, or each box of a union)."""
    boxes = []
    for node in _nodes(formula):
        if isinstance(node, Until):
            options = node.left.operands if isinstance(node.left, Or) else (node.left,)
            boxes += [b for b in (box_of(o) for o in options) if b is not None]
    return boxes


def region_boxes(formula: Formula) -> list[tuple[np.ndarray, np.ndarray]]:
    """(lo, hi) of every box of a region ``G[a,b](box | ...)`` (a lane the object keeps)."""
    boxes = []
    for node in _nodes(formula):
        if isinstance(node, Always):
            options = node.operand.operands if isinstance(node.operand, Or) else (node.operand,)
            found = [box_of(o) for o in options]
            if all(b is not None for b in found):
                boxes += found
    return boxes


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
    OBSTACLE, CORRIDOR = (0.9, 0.15, 0.1, 0.45), (1.0, 0.8, 0.2, 0.2)
    #: height (m) and half-thickness of the plate that shows a corridor box free in z
    CORRIDOR_PLATE = (0.33, 0.005)
    #: a region's plate lies on the floor (height and half-thickness, m): a lane about the start
    #: would otherwise cover the robots from above
    REGION_PLATE = (0.003, 0.002)
    #: the largest region (radius, m) drawn as a solid sphere; a wider one is a ring and a centre
    #: marker (the renderers' cameras sit 1.8-2.6 m from the object, inside a 3 m sphere)
    SOLID_RADIUS = 0.6
    #: beads on a wide region's ring, their radius and the centre marker's (m)
    RING_BEADS, BEAD_RADIUS, CENTRE_RADIUS = 72, 0.03, 0.05

    def __init__(self, world, formula: Formula, help_text: str = "", camera_distance: float = 1.8,
                 text_period: float = 0.25):
        """``text_period``: the least wall time (s) between two refreshes of the text. Each GUI
        text call waits on the renderer (73 ms under a virtual display, ~a frame on a GPU): sent at
        the control rate, the text alone held a PPC run to a fifth of real time."""
        check_non_negative("text_period", text_period)
        self.world, self.cid = world, world.client_id
        self.help_text = help_text
        self.camera_distance = camera_distance
        self.text_period = float(text_period)
        self._text_at = -math.inf  # the wall time (perf_counter) of the last text refresh
        self.regions = target_regions(formula)
        with world.drawing_paused():
            self.bodies = [self._sphere(c, r, self.OTHER) for c, r in self.regions]
            # obstacles and corridors after the targets: the highlight indexes the targets' bodies
            self.obstacles = [self._sphere(c, r, self.OBSTACLE) for c, r in keep_out_regions(formula)]
            self.corridors = [self._box(lo, hi) for lo, hi in corridor_boxes(formula)]
            self.corridors += [self._box(lo, hi, self.REGION_PLATE) for lo, hi in region_boxes(formula)]
        self._texts: list[tuple[int, str, tuple[float, ...]]] = []  # each text item: id, line and position drawn
        self._active = None

    def _sphere(self, centre, radius: float, rgba) -> int:
        if radius <= self.SOLID_RADIUS:
            shape = pb.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=rgba, physicsClientId=self.cid)
        else:  # a ring on the equator and a centre marker: a solid one would enclose the camera
            angles = np.linspace(0.0, 2.0 * math.pi, self.RING_BEADS, endpoint=False)
            beads = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros_like(angles)], axis=1)
            positions = [[0.0, 0.0, 0.0], *beads.tolist()]
            radii = [self.CENTRE_RADIUS] + [self.BEAD_RADIUS] * self.RING_BEADS
            shape = pb.createVisualShapeArray(shapeTypes=[pb.GEOM_SPHERE] * len(radii), radii=radii,
                                              visualFramePositions=positions, physicsClientId=self.cid)
        body = pb.createMultiBody(baseMass=0.0, baseVisualShapeIndex=shape, basePosition=list(centre),
                                  physicsClientId=self.cid)
        if radius > self.SOLID_RADIUS:  # a shape array takes its colour afterwards (every bead)
            pb.changeVisualShape(body, -1, rgbaColor=rgba, physicsClientId=self.cid)
        return body

    def _box(self, lo, hi, plate=None) -> int:
        z, half_z = self.CORRIDOR_PLATE if plate is None else plate
        lo, hi = np.asarray(lo, dtype=float).copy(), np.asarray(hi, dtype=float).copy()
        if plate is not None:  # a region drawn on the floor whatever its height bounds
            lo[2], hi[2] = -np.inf, np.inf
        lo, hi = np.where(np.isfinite(lo), lo, z - half_z), np.where(np.isfinite(hi), hi, z + half_z)
        shape = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(0.5 * (hi - lo)), rgbaColor=self.CORRIDOR,
                                     physicsClientId=self.cid)
        return pb.createMultiBody(baseMass=0.0, baseVisualShapeIndex=shape, basePosition=list(0.5 * (lo + hi)),
                                  physicsClientId=self.cid)

    def highlight(self, active_target) -> None:
        """Show the target region at ``active_target`` (None: none) as the active one."""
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

    def update(self, t: float, object_position, active_target, deadline: float, interval, task_text: str) -> None:
        """Refresh the highlight and the camera (call at the control rate) and, at most once a
        ``text_period`` of wall time, the text lines that changed."""
        self.highlight(active_target)
        if not self.world.config.gui:
            return
        p = np.asarray(object_position, dtype=float)
        pb.resetDebugVisualizerCamera(self.camera_distance, 35.0, -32.0, list(p), physicsClientId=self.cid)
        now = time.perf_counter()
        if now - self._text_at < self.text_period:
            return
        self._text_at = now
        lines = overlay_lines(task_text, t, deadline, interval, self.help_text)
        for k, line in enumerate(lines):
            position = (round(p[0], 3), round(p[1], 3), round(p[2] + 0.95 - 0.09 * k, 3))  # to the millimetre
            if k < len(self._texts) and self._texts[k][1:] == (line, position):
                continue  # a GUI text call waits on the renderer (17-33 ms): an unchanged line is not sent again
            kwargs = {"replaceItemUniqueId": self._texts[k][0]} if k < len(self._texts) else {}
            item = pb.addUserDebugText(line, list(position), textColorRGB=[0.05, 0.05, 0.05], textSize=1.2,
                                       physicsClientId=self.cid, **kwargs)
            if k < len(self._texts):
                self._texts[k] = (self._texts[k][0], line, position)
            else:
                self._texts.append((item, line, position))

    def remove(self) -> None:
        """Take every marker and text item out of the world, the last made first (the engine
        removes a body by moving the last one into its place: this way no other body moves)."""
        for body in reversed(self.bodies + self.obstacles + self.corridors):
            pb.removeBody(body, physicsClientId=self.cid)
        for item, _, _ in self._texts:
            pb.removeUserDebugItem(item, physicsClientId=self.cid)
        self.bodies, self.obstacles, self.corridors, self._texts = [], [], [], []

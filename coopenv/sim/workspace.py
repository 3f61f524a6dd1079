"""The team's vertical workspace: the object heights at which every arm holds its grasp, and the
vertical force each arm can add there.

The bases are planar (x, y, yaw at a fixed height) and the actuation layer holds each end-effector's
planar position in its base frame at its value at the grasp (:mod:`coopenv.actuation`). A height
change of the object is therefore made by the arms alone: at height z each arm must put its
end-effector at its grasp point, raised by z - z_o(0), with the grasp's orientation, within its
joint limits. :func:`vertical_workspace` follows that pose up and down from the start by
continuation (damped least squares over the arm joints, warm-started from the last height) and
stops where an arm no longer reaches it (the elbow straightens above; the elbow and wrist reach
their limits below) or comes within ``joint_margin`` of a limit.

At each reachable height it also reports the statics of the weakest arm: the largest upward and
downward force on the object's centre that one robot can add through its grasp, with its joint
torques g(q) + J^T u inside the effort limits. Through an edge grasp such a force comes with the
moment -p_i/o x f, and both load the wrist pitch joint, whose 2 N m is mostly spent holding the
distal links: the vertical capacity of one arm is a few newtons, far below the 60 N a leader may
command horizontally (the bases carry those).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from ..validation import check_non_negative, check_number
from .robot import Robot
from .scene import SceneConfig, build_scene, solve_configuration
from .world import WorldConfig

__all__ = ["VerticalWorkspace", "vertical_workspace", "vertical_force_capacity", "team_workspace"]


@dataclass(frozen=True)
class VerticalWorkspace:
    """Reachable object heights around the start and the vertical force capacity at each.

    Attributes:
        start_height: z_o(0) (m).
        heights: the probed object heights (m, ascending), every one reachable by every arm.
        lift_capacity, press_capacity: (H,) the largest upward / downward force (N) on the object
            that the weakest robot can add at each height.
        z_min, z_max: the lowest and highest reachable heights (m).
        limit_below, limit_above: what ends the range (for example ``"arm_joint_3 limit"``).
        n_robots: robots in the team.
    """

    start_height: float
    heights: np.ndarray
    lift_capacity: np.ndarray
    press_capacity: np.ndarray
    limit_below: str
    limit_above: str
    n_robots: int

    @property
    def z_min(self) -> float:
        return float(self.heights[0])

    @property
    def z_max(self) -> float:
        return float(self.heights[-1])

    def contains(self, z: float) -> bool:
        return self.z_min <= float(z) <= self.z_max

    def outside(self, heights) -> list[float]:
        """The heights (m) of ``heights`` that lie outside [z_min, z_max]."""
        return [float(z) for z in np.atleast_1d(np.asarray(heights, dtype=float)) if not self.contains(z)]

    def capacity(self, z: float) -> tuple[float, float]:
        """(lift, press) capacity in N at height z, interpolated (ValueError outside the range)."""
        if not self.contains(z):
            raise ValueError(f"height {z!r} m lies outside the workspace [{self.z_min:.3f}, {self.z_max:.3f}] m")
        return (float(np.interp(z, self.heights, self.lift_capacity)),
                float(np.interp(z, self.heights, self.press_capacity)))

    def summary(self) -> str:
        return (
            f"{self.n_robots} robots, start {self.start_height:.3f} m: object heights "
            f"{self.z_min:.3f} .. {self.z_max:.3f} m (below: {self.limit_below}; above: {self.limit_above}); "
            f"vertical force one robot can add: up {self.lift_capacity.min():.2f} .. {self.lift_capacity.max():.2f} N, "
            f"down {self.press_capacity.min():.2f} .. {self.press_capacity.max():.2f} N"
        )


def vertical_force_capacity(robot: Robot, grasp_offset_world: np.ndarray) -> tuple[float, float]:
    """(up, down): the largest vertical force (N) on the object's centre that ``robot`` can add
    through its grasp at its current configuration, with |g(q) + J^T u| inside the effort limits.

    u = [f e_z; -r x f e_z] is the grasp wrench of an object force f e_z (r = p_i - p_o, world)."""
    st = robot.state
    r = np.asarray(grasp_offset_world, dtype=float)
    unit = np.concatenate(([0.0, 0.0, 1.0], -np.cross(r, [0.0, 0.0, 1.0])))
    a = st.jacobian.T @ unit
    g = st.gravity
    eff = robot.effort_limits
    arm = slice(robot.n_base, robot.n)

    def largest(direction: float) -> float:
        best = math.inf
        for aj, gj, ej in zip(direction * a[arm], g[arm], eff[arm]):
            if aj > 1e-12:
                best = min(best, (ej - gj) / aj)
            elif aj < -1e-12:
                best = min(best, (ej + gj) / -aj)
        return max(best, 0.0)

    return largest(1.0), largest(-1.0)


def vertical_workspace(
    config: SceneConfig | None = None,
    step: float = 0.005,
    joint_margin: float = 0.05,
    max_change: float = 0.4,
    tol: float = 1e-6,
) -> VerticalWorkspace:
    """Probe the object heights z_o(0) +- k ``step`` (up to ``max_change``) for the team of ``config``.

    A height is reachable when every arm reaches its raised grasp pose (residual below ``tol``)
    with every arm joint at least ``joint_margin`` rad inside its limits. Builds the scene in its
    own headless world (about 0.5 s for three robots).
    """
    config = config if config is not None else SceneConfig()
    check_number("step", step, low=0.0, high=0.1, low_open=True)
    check_non_negative("joint_margin", joint_margin)
    scene = build_scene(config, replace(WorldConfig(), gui=False))
    try:
        robots = scene.robots
        z0 = float(scene.payload.state.p[2])
        starts = [(r.state.q.copy(), r.state.ee_pos.copy(), r.state.ee_rot.copy()) for r in robots]
        offsets = [r.state.ee_pos - scene.payload.state.p for r in robots]
        samples: dict[float, tuple[float, float]] = {}
        limits = {}
        for sign in (1.0, -1.0):
            qs = [s[0] for s in starts]
            limits[sign] = f"max_change {max_change} m"
            for k in range(0 if sign > 0 else 1, int(round(max_change / step)) + 1):
                dz = sign * k * step
                caps, reason = [], None
                for i, (robot, (_, p0, R0)) in enumerate(zip(robots, starts)):
                    q, err = solve_configuration(robot, p0 + np.array([0.0, 0.0, dz]), R0, qs[i], tol=tol,
                                                 max_iter=200, joints=slice(robot.n_base, robot.n))
                    if err > tol:
                        reason = f"{robot.name} cannot reach its grasp (residual {err:.2g})"
                        break
                    arm = slice(robot.n_base, robot.n)
                    room = np.minimum(q[arm] - robot.lower_limits[arm], robot.upper_limits[arm] - q[arm])
                    if room.min() < joint_margin:
                        reason = f"{robot.joint_names[robot.n_base + int(np.argmin(room))]} limit"
                        break
                    qs[i] = q
                    caps.append(vertical_force_capacity(robot, offsets[i]))
                if reason is not None:
                    limits[sign] = reason
                    break
                samples[z0 + dz] = (min(c[0] for c in caps), min(c[1] for c in caps))
        heights = np.array(sorted(samples))
        if heights.size == 0:
            raise ValueError(f"the team of {config!r} cannot hold its grasps even at the start height")
        lift = np.array([samples[z][0] for z in heights])
        press = np.array([samples[z][1] for z in heights])
        return VerticalWorkspace(z0, heights, lift, press, limits[-1.0], limits[1.0], len(robots))
    finally:
        scene.close()


@functools.lru_cache(maxsize=32)
def _cached_workspace(geometry: SceneConfig) -> VerticalWorkspace:
    return vertical_workspace(geometry)


def team_workspace(config: SceneConfig | None = None) -> VerticalWorkspace:
    """:func:`vertical_workspace` of the team's geometry (robots, their angles, grasps, start
    pose), computed once per geometry in a process; the object's mass does not change it."""
    config = config if config is not None else SceneConfig()
    return _cached_workspace(replace(config, object_mass=SceneConfig().object_mass))

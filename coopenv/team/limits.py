"""What a team can do, as the STL planner asks it (:class:`coopenv.stl.planning.TeamLimits`): the
masses the leader moves, from the robot's URDF and the scene; the leader's force; the followers'
damping. The planner refuses a plan whose legs ask more of these than it may use."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..control.leader import COMPILED_FUNNEL_LEADER
from ..sim import SceneConfig
from ..sim.assets import ROBOT_URDF, urdf_path
from ..sim.kinematics import JOINT_FIXED, ChainModel
from ..stl.planning import TeamLimits

__all__ = ["robot_masses", "team_limits"]

#: the movable joints of the planar base (virtual x, y, yaw): the links up to the last of them move
#: only horizontally
BASE_JOINTS = 3


@functools.cache
def robot_masses(robot_urdf: str | None = None) -> tuple[float, float]:
    """``(robot, arm)``: one robot's mass and the part of it above the planar base (kg), read from
    its URDF (the bundled youBot when None)."""
    path = Path(robot_urdf) if robot_urdf else urdf_path(ROBOT_URDF)
    model = ChainModel.from_urdf(path, "ee_link")
    masses = model.table[:, 6]
    movable = np.flatnonzero(model.kinds != JOINT_FIXED)
    base_link = int(movable[BASE_JOINTS - 1])  # the row of the base yaw joint, whose child is the base
    return float(masses.sum()), float(masses[base_link + 1:].sum())


def team_limits(scene: SceneConfig, leader_force: float, follower_damping: float = 1.0,
                lift_force: float | None = None, press_force: float | None = None) -> TeamLimits:
    """The :class:`TeamLimits` of a scene's team: every robot and the object moved horizontally,
    the arms and the object vertically; ``leader_force`` (N) the PPC leader's horizontal force,
    its vertical clips those of the compiled-funnel leader unless given; ``follower_damping``
    (N s/m) each follower's linear K_v."""
    robot, arm = robot_masses(scene.robot_urdf)
    n = scene.n_followers + scene.n_leaders
    cfg = COMPILED_FUNNEL_LEADER
    lift = lift_force if lift_force is not None else cfg.max_lift_force  # None: no tighter clip than the force
    press = press_force if press_force is not None else cfg.max_press_force
    return TeamLimits(
        mass=n * robot + scene.object_mass,
        vertical_mass=n * arm + scene.object_mass,
        force=float(leader_force),
        lift_force=float(leader_force if lift is None else min(leader_force, lift)),
        press_force=float(leader_force if press is None else min(leader_force, press)),
        damping=scene.n_followers * float(follower_damping),
    )

"""Configuration of the team loop: what is simulated and when an episode has failed."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..actuation import ActuationConfig
from ..sim import SceneConfig, WorldConfig

__all__ = ["TerminationConfig", "SimulationConfig", "TERMINATION_REASONS"]

#: Why an episode ended early (``info["termination_reason"]`` in the environments).
TERMINATION_REASONS = ("object_dropped", "grasp_broken", "orientation_singular", "physics_failed", "jacobian_singular")


@dataclass(frozen=True)
class TerminationConfig:
    """When an episode has failed.

    Attributes:
        drop_height: the object counts as dropped when its height leaves z_o(0) +- this (default 0.1 m).
        grasp_tolerance: a grasp counts as broken when an end-effector is this far from its grasp
            point (default 0.02 m).
        max_pitch: the object's |pitch| at which J_or is taken as singular (default 1.3 rad; the
            singularity is at pi/2, Assumption 1).
        max_joint_speed: any joint faster than this (m/s or rad/s) means the solver blew up
            (default 100: the bases move at < 1 m/s, the arm joints at a few rad/s).
    """

    drop_height: float = 0.1
    grasp_tolerance: float = 0.02
    max_pitch: float = 1.3
    max_joint_speed: float = 100.0

    def __post_init__(self):
        for name in ("drop_height", "grasp_tolerance", "max_joint_speed"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0):
                raise ValueError(f"{name} must be positive, got {v!r}")
        if not (0 < self.max_pitch < math.pi / 2):
            raise ValueError(f"max_pitch must be in (0, pi/2), got {self.max_pitch!r}")


@dataclass(frozen=True)
class SimulationConfig:
    """What an episode simulates and when it fails: scene, physics, actuation, termination."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)

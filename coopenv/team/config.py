"""Configuration of the team loop: what is simulated and when an episode has failed."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..actuation import ActuationConfig
from ..sim import SceneConfig, WorldConfig
from ..validation import check_number, check_positive
from .kernel import TERMINATION_REASONS

__all__ = ["TerminationConfig", "SimulationConfig", "TERMINATION_REASONS"]



@dataclass(frozen=True)
class TerminationConfig:
    """When an episode has failed.

    The object is *dropped* when the team has lost it, not when the leader moves it: every
    end-effector is away from its grasp point (all grasps lost), or it falls (downward speed above
    ``fall_speed``), or it is down near the floor (centre below ``min_height``). A commanded lift
    or lowering within the team's workspace is none of these. One grasp lost while others hold is
    ``grasp_broken``.

    Attributes:
        fall_speed: downward speed (m/s) of the object that counts as falling (default 0.5: free
            fall reaches it in 0.05 s; the leader's moves stay below 0.2 m/s).
        min_height: height (m) of the object's centre below which it is on the floor (default 0.1;
            the arms cannot hold it that low, see :mod:`coopenv.sim.workspace`).
        drop_height: an optional band: dropped also when the height leaves z_o(0) +- this (m).
            Default None (off): a height change is the leader's to command.
        grasp_tolerance: a grasp counts as lost when its end-effector is this far from its grasp
            point (default 0.02 m).
        max_pitch: the object's |pitch| at which J_or is taken as singular (default 1.3 rad; the
            singularity is at pi/2, Assumption 1).
        max_joint_speed: any joint faster than this (m/s or rad/s) means the solver blew up
            (default 100: the bases move at < 1 m/s, the arm joints at a few rad/s).
    """

    fall_speed: float = 0.5
    min_height: float = 0.1
    drop_height: float | None = None
    grasp_tolerance: float = 0.02
    max_pitch: float = 1.3
    max_joint_speed: float = 100.0

    def __post_init__(self):
        for name in ("fall_speed", "min_height", "drop_height", "grasp_tolerance", "max_joint_speed"):
            check_positive(name, getattr(self, name), allow_none=name == "drop_height")
        check_number("max_pitch", self.max_pitch, low=0.0, high=math.pi / 2, low_open=True, high_open=True)


@dataclass(frozen=True)
class SimulationConfig:
    """What an episode simulates and when it fails: scene, physics, actuation, termination."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)

"""Simulation layer: pybullet world, robots, payload, rigid grasps and the scene builder."""

from .assets import urdf_path
from .grasp import Grasp
from .kinematics import ChainModel
from .payload import Payload, PayloadState
from .robot import BASE_JOINT_NAMES, Robot, RobotState
from .scene import DEFAULT_ARM_POSTURE, Scene, SceneConfig, TeamState, build_scene
from .world import PHYSICS_RATES, DisplayUnavailableError, World, WorldConfig, display_problem

__all__ = [
    "ChainModel",
    "TeamState",
    "BASE_JOINT_NAMES",
    "DEFAULT_ARM_POSTURE",
    "Grasp",
    "Payload",
    "PayloadState",
    "Robot",
    "RobotState",
    "Scene",
    "SceneConfig",
    "World",
    "WorldConfig",
    "DisplayUnavailableError",
    "display_problem",
    "PHYSICS_RATES",
    "build_scene",
    "urdf_path",
]

"""Simulation layer: pybullet world, robots, payload, rigid grasps and the scene builder."""

from .assets import urdf_path
from .grasp import Grasp
from .payload import Payload, PayloadState
from .robot import BASE_JOINT_NAMES, Robot, RobotState
from .scene import DEFAULT_ARM_POSTURE, Scene, SceneConfig, build_scene
from .world import World, WorldConfig

__all__ = [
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
    "build_scene",
    "urdf_path",
]

"""Environments: the episode core, PettingZoo and Gymnasium environments."""

from .core import TERMINATION_REASONS, CoopSimulation, SimulationConfig

__all__ = ["CoopSimulation", "SimulationConfig", "TERMINATION_REASONS"]

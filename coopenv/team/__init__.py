"""The team loop: the whole team's closed-loop step, below the environments.

One physics step of the team is: read every robot's joints and the object (pybullet), run the
followers' adaptive law (12)-(14) and the leader's law for all robots at once, map the wrenches to
joint torques (Section V.C), check for failures, command the torques and step the physics. The
math is two compiled kernels (:func:`team_sense`, :func:`team_actuate`) over named structures of
arrays with the robots along the first axis;
:class:`CoopSimulation` owns those arrays and runs :meth:`CoopSimulation.rollout`, the one
closed-loop rollout that the paper's script, the benchmarks, the tests and the environments use.
"""

from .capacity import PAYLOAD_CAPACITY_KG, check_payload
from .config import TERMINATION_REASONS, SimulationConfig, TerminationConfig
from .kernel import TRACE_SIZE, team_actuate, team_sense
from .limits import robot_masses, team_limits
from .loop import CoopSimulation, RolloutResult
from .reach import targets_outside_workspace

__all__ = [
    "CoopSimulation",
    "RolloutResult",
    "TRACE_SIZE",
    "SimulationConfig",
    "TerminationConfig",
    "TERMINATION_REASONS",
    "team_sense",
    "team_actuate",
    "targets_outside_workspace",
    "PAYLOAD_CAPACITY_KG",
    "check_payload",
    "robot_masses",
    "team_limits",
]

"""Environments: the episode, the PettingZoo ParallelEnv and the Gymnasium leader env."""

from ..registration import VARIANTS, register_envs
from ..team import TERMINATION_REASONS, TerminationConfig
from .config import EnvConfig, FollowerRoleConfig, LeaderRoleConfig, RandomizationConfig, ReleaseConfig
from .info import INFO_KEYS, termination_code, termination_reason
from .leader_env import CoopManipEnv, ReplanningLeader, baseline_leader
from .parallel import CoopManipParallelEnv, baseline_policies, env, parallel_env

__all__ = [
    "TerminationConfig", "TERMINATION_REASONS", "INFO_KEYS", "termination_code", "termination_reason",
    "EnvConfig", "RandomizationConfig", "FollowerRoleConfig",
    "LeaderRoleConfig", "ReleaseConfig",
    "CoopManipEnv", "CoopManipParallelEnv", "ReplanningLeader", "baseline_leader", "baseline_policies", "env",
    "parallel_env",
    "VARIANTS", "register_envs",
]

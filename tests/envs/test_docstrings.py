"""The environments' docstrings, which the documentation calls the reference, name every
registered id, reward mode and task family."""

import gymnasium as gym
import pytest

import coopenv  # noqa: F401  (registers the ids)
from coopenv.envs import CoopManipEnv, EnvConfig
from coopenv.envs.parallel import CoopManipParallelEnv
from coopenv.stl.monitor import REWARD_MODES
from coopenv.stl.tasks import TASK_FAMILIES


def test_every_registered_id_is_in_the_gymnasium_env_docstring():
    ids = [k for k in gym.registry if k.startswith("CoopManip")]
    assert "CoopManip-v0" in ids and len(ids) >= 5
    for env_id in ids:
        assert f"``{env_id}``" in CoopManipEnv.__doc__ or f"{env_id}" in CoopManipEnv.__doc__, env_id


@pytest.mark.parametrize("cls", [CoopManipEnv, CoopManipParallelEnv], ids=lambda c: c.__name__)
def test_every_reward_mode_and_task_family_is_in_the_env_docstrings(cls):
    for mode in REWARD_MODES:
        assert f"``{mode}``" in cls.__doc__, (cls.__name__, mode)
    for family in TASK_FAMILIES:
        assert f"``{family}``" in cls.__doc__, (cls.__name__, family)


def test_every_task_family_is_in_the_config_docstring():
    for family in TASK_FAMILIES:
        assert f"``{family}``" in EnvConfig.__doc__, family

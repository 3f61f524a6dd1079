"""The physics rate (EnvConfig.physics_hz): 240 Hz by default, 120 Hz the opt-in fast mode."""

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from coopenv.envs import EnvConfig, baseline_leader, termination_reason
from coopenv.sim import PHYSICS_RATES, WorldConfig


def test_the_fast_mode_halves_the_physics_steps_of_a_50_ms_env_step():
    default, fast = EnvConfig(), EnvConfig(physics_hz=120)
    assert PHYSICS_RATES == (240, 120)
    assert (default.world.time_step, default.control_substeps) == (1 / 240, 12)
    assert (fast.world.time_step, fast.control_substeps) == (1 / 120, 6)
    assert default.control_dt == pytest.approx(fast.control_dt) == pytest.approx(0.05)
    # a copy keeps its rate; an explicit substep count is kept
    again = replace(fast, task="reach")
    assert (again.world.time_step, again.control_substeps) == (1 / 120, 6)
    assert EnvConfig(physics_hz=120, control_substeps=3).control_dt == pytest.approx(0.025)


@pytest.mark.parametrize("bad", [100, 480, True, "120", 120.0])
def test_an_unvalidated_rate_is_refused(bad):
    with pytest.raises((ValueError, TypeError), match="physics_hz"):
        EnvConfig(physics_hz=bad)


def test_a_time_step_that_disagrees_with_the_rate_is_refused():
    with pytest.raises(ValueError, match="world.time_step"):
        EnvConfig(physics_hz=120, world=WorldConfig(time_step=1 / 480))


def test_ppc_meets_a_reach_task_at_120_hz_with_the_same_env_clock():
    env = gym.make("CoopManipReach-v0", physics_hz=120, task_seed=10_003)
    try:
        obs, _ = env.reset(seed=10_003)
        assert env.unwrapped.episode.sim.dt == pytest.approx(1 / 120)
        policy = baseline_leader(env)
        times, done = [float(obs[0])], False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            times.append(float(obs[0]))
            done = terminated or truncated
        assert np.allclose(np.diff(times[:-1]), 0.05)
        assert termination_reason(info) is None and info["robustness"] > 0.05
    finally:
        env.close()


def test_each_rate_brings_its_solver_iterations_unless_they_are_set():
    import pybullet as pb

    from coopenv.envs import EnvConfig
    from coopenv.sim import World, WorldConfig
    from coopenv.sim.world import SOLVER_ITERATIONS

    assert EnvConfig().world.iterations == SOLVER_ITERATIONS[240] == 50
    assert EnvConfig(physics_hz=120).world.iterations == SOLVER_ITERATIONS[120] == 60
    assert EnvConfig(physics_hz=120, world=WorldConfig(solver_iterations=50)).world.iterations == 50
    fast = WorldConfig.for_rate(120, gui=False)
    assert fast.time_step == 1.0 / 120 and fast.iterations == 60
    with World(fast) as world:
        params = pb.getPhysicsEngineParameters(physicsClientId=world.client_id)
        assert params["numSolverIterations"] == 60 and params["fixedTimeStep"] == 1.0 / 120
    with pytest.raises(ValueError, match="physics_hz must be one of"):
        WorldConfig.for_rate(100)

"""Faults end episodes with a reason (never the process), and misuse gets a clear error."""

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import coopenv
from coopenv.actuation import ActuationConfig
from coopenv.envs import TERMINATION_REASONS, parallel_env, termination_reason


def _sim(env):
    return env.unwrapped.episode.sim


def _candle(sim, i):
    """Teleport robot i's arm straight up (joint 1 and 5 axes vertical, 2-4 horizontal and parallel:
    no roll about the horizontal axis they share is possible, J J^T is singular) and sense it."""
    robot = sim.scene.robots[i]
    q = robot.state.q.copy()
    q[robot.n_base :] = 0.0
    for j, qi in zip(robot.joint_indices, q):
        pb.resetJointState(robot.body_id, j, float(qi), 0.0, physicsClientId=sim.scene.world.client_id)
    sim.scene.update()


def _grasp_removed(sim):
    sim.scene.grasps[0].remove()


def _object_made_heavy(sim):
    sim.scene.payload.set_mass(40.0)  # far past what the arms can lift: the team sinks with it


def _velocity_nan(sim):
    cid = sim.scene.world.client_id
    pb.resetBaseVelocity(sim.scene.payload.body_id, [np.nan, 0, 0], [0, 0, 0], physicsClientId=cid)


FAULTS = {
    "grasp_broken": (_grasp_removed, {}),
    "object_dropped": (_object_made_heavy, {}),
    "physics_failed": (_velocity_nan, {}),
    "jacobian_singular": (lambda sim: _candle(sim, 2), {"actuation": ActuationConfig(pinv_damping=0.0)}),
}


@pytest.mark.parametrize("reason", sorted(FAULTS))
def test_each_injected_fault_terminates_with_its_reason_and_reset_works(reason):
    inject, kwargs = FAULTS[reason]
    env = gym.make("CoopManipReach-v0", **kwargs)
    env.reset(seed=3)
    for _ in range(3):
        env.step(np.zeros(6))
    inject(_sim(env))
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert termination_reason(info) == reason and reason in TERMINATION_REASONS
    assert info["cost"] == (1.0 if reason == "grasp_broken" else 0.0)  # reach has no constraint: a tear is the cost
    assert np.isfinite(reward) and reward <= -env.unwrapped.config.failure_penalty + 1.0
    obs, _ = env.reset(seed=4)  # the environment is usable again
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))
    assert np.all(np.isfinite(obs)) and not terminated
    env.close()


def test_a_singular_arm_is_harmless_with_the_default_damping():
    env = gym.make("CoopManipReach-v0")
    env.reset(seed=3)
    _candle(_sim(env), 2)
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert termination_reason(info) != "jacobian_singular"
    env.close()


def test_misuse_of_the_gymnasium_env_is_refused_clearly():
    env = gym.make("CoopManipReach-v0", termination=coopenv.envs.TerminationConfig(drop_height=0.001))
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(6))  # before reset
    env.reset(seed=0)
    done = False
    while not done:
        _, _, te, tr, _ = env.step(np.array([0, 0, -1.0, 0, 0, 0]))
        done = te or tr
    with pytest.raises(RuntimeError, match="episode is over"):
        env.unwrapped.step(np.zeros(6))
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.unwrapped.step(np.zeros(6))
    assert env.unwrapped.render() is None  # documented no-op after close
    env.close()  # twice: harmless
    env.reset(seed=1)  # a closed env can start a new episode
    env.close()


def test_misuse_of_the_parallel_env_is_refused_clearly():
    env = parallel_env(task="reach")
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.reset(seed=0)
    good = {a: np.zeros(6) for a in env.agents}
    with pytest.raises(ValueError, match="not alive.*follower_7"):
        env.step({**good, "follower_7": np.zeros(6)})
    env.close()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(good)
    assert env.render() is None
    env.close()

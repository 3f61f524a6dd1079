"""Perturbations (coopenv.team.perturbation, EnvConfig.perturbation): each changes the physics or
the measurement as documented, the default is the unperturbed episode bit for bit, and a seed
fixes the perturbed episode."""

import hashlib
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import coopenv  # (registers the environments)
from coopenv.control.observation import LEADER_LAYOUT
from coopenv.envs import baseline_leader
from coopenv.envs.config import EnvConfig, RandomizationConfig
from coopenv.team.perturbation import PerturbationConfig, _Shape, noise_std

P_O, ETA_O = LEADER_LAYOUT.slice("p_o"), LEADER_LAYOUT.slice("eta_o")
#: CoopManipReach-v0, seed 10003, the PPC leader for 80 env steps: the digest of every observation
#: and reward, recorded on the code before perturbations existed
UNPERTURBED_DIGEST = "fd2f8aec462bfc91"


def ppc_digest(steps: int, seed: int = 10003, **kwargs) -> tuple[str, dict]:
    env = gym.make("CoopManipReach-v0", task_seed=seed, **kwargs)
    obs, info = env.reset(seed=seed)
    policy = baseline_leader(env)
    digest = hashlib.sha256(obs.tobytes())
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        digest.update(obs.tobytes())
        digest.update(np.float64(reward).tobytes())
        if terminated or truncated:
            break
    info = {**info, "task": env.unwrapped.episode.task.text}
    env.close()
    return digest.hexdigest()[:16], info


def test_the_default_and_an_empty_perturbation_are_todays_episode_bit_for_bit():
    assert ppc_digest(80)[0] == UNPERTURBED_DIGEST
    assert ppc_digest(80, perturbation={})[0] == UNPERTURBED_DIGEST
    assert not PerturbationConfig().active and PerturbationConfig(obs_delay=1).active


def test_a_seed_fixes_the_perturbed_episode_and_keeps_the_unperturbed_task():
    everything = {"slab_force": 1.0, "slab_torque": 0.1, "obs_noise": 0.001, "obs_delay": 1, "action_delay": 1,
                  "mass_range": (0.04, 0.08), "com_offset": 0.02, "base_friction": 0.01}
    first, info = ppc_digest(20, perturbation=everything)
    again, info_again = ppc_digest(20, perturbation=everything)
    other, info_other = ppc_digest(20, seed=10004, perturbation=everything)
    assert first == again and first != UNPERTURBED_DIGEST and other != first
    assert info["object_mass"] == info_again["object_mass"] != info_other["object_mass"]
    assert 0.04 <= info["object_mass"] <= 0.08
    _, plain = ppc_digest(1)
    assert info["task"] == plain["task"]


def reach_env(**perturbation):
    env = gym.make("CoopManipReach-v0", task_seed=10003, perturbation=perturbation)
    obs, _ = env.reset(seed=10003)
    return env, obs


def test_a_constant_force_on_the_slab_pushes_it_along_the_force():
    period = 1000.0  # one direction for the whole test
    moved = []
    for force in (0.0, 8.0):
        env, obs = reach_env(slab_force=force, slab_force_period=period)
        for _ in range(10):
            obs, *_ = env.step(np.zeros(6))
        moved.append(obs[P_O].copy())
        if force:
            direction = env.unwrapped.episode.perturbation.force.value(0.0) / force
        env.close()
    shift = moved[1] - moved[0]
    assert np.linalg.norm(shift) > 1e-3
    assert shift @ direction / np.linalg.norm(shift) > 0.9


def test_a_constant_moment_on_the_slab_turns_it_about_the_moment():
    from scipy.spatial.transform import Rotation

    turned, moment = [], None
    for torque in (0.0, 4.0):
        env, obs = reach_env(slab_torque=torque, slab_force_period=1000.0)
        for _ in range(10):
            env.step(np.zeros(6))
        state = env.unwrapped.episode.sim.scene.payload.state
        turned.append(state.R.copy())
        if torque:
            moment = env.unwrapped.episode.perturbation.torque.value(0.0) / torque
        env.close()
    rotation = Rotation.from_matrix(turned[1] @ turned[0].T).as_rotvec()  # world frame, perturbed vs not
    # the team resists turning with a stiffness K (positive definite, not isotropic: the slab rolls
    # more easily than it yaws), so the turn K^-1 tau lies on the moment's side: tau . theta > 0
    assert np.linalg.norm(rotation) > 1e-3
    assert rotation @ moment / np.linalg.norm(rotation) > 0.5


@settings(max_examples=30, deadline=None)
@given(st.floats(0.1, 20.0), st.floats(0.2, 5.0), st.integers(0, 2**32 - 1))
def test_the_shapes_keep_their_magnitude_period_and_pulse(magnitude, period, seed):
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 4 * period, 97)
    step = _Shape(magnitude, PerturbationConfig(slab_force_period=period), rng)
    norms = [np.linalg.norm(step.value(t)) for t in times]
    assert np.allclose(norms, magnitude)
    assert np.allclose(step.value(0.25 * period), step.value(0.75 * period))  # constant within a period
    pulse = 0.1 * period
    impulse = _Shape(magnitude, PerturbationConfig(slab_force_shape="impulse", slab_force_period=period,
                                                   impulse_duration=pulse), rng)
    dense = np.linspace(0.0, period, 2001, endpoint=False)
    on = np.array([np.linalg.norm(impulse.value(t)) > 0 for t in dense])
    assert abs(on.mean() - 0.1) < 0.002  # one pulse of the duration in the period
    periodic = _Shape(magnitude, PerturbationConfig(slab_force_shape="periodic", slab_force_period=period), rng)
    assert np.allclose(periodic.value(0.25 * period), -periodic.value(0.75 * period))
    assert np.linalg.norm(periodic.value(0.25 * period)) == pytest.approx(magnitude)
    up = _Shape(magnitude, PerturbationConfig(slab_force_direction=(0, 0, 2)), rng, (0.0, 0.0, 1.0))
    assert np.allclose(up.value(3 * period), (0, 0, magnitude))
    assert PerturbationConfig(slab_force_direction=(0, 0, 2)).slab_force_direction == (0.0, 0.0, 1.0)
    late = _Shape(magnitude, PerturbationConfig(disturbance_start=1.0), rng)
    assert not late.value(0.99).any() and late.value(1.0).any()


def test_observation_noise_has_the_configured_statistics_on_positions_only():
    sigma = 0.004
    env, obs = reach_env(obs_noise=sigma)
    errors, angle_errors = [], []
    for _ in range(60):
        obs, *_ = env.step(np.zeros(6))
        state = env.unwrapped.episode.sim.scene.payload.state
        errors.append(obs[P_O] - state.p)
        angle_errors.append(obs[ETA_O] - state.eta)
    env.close()
    errors = np.ravel(errors)
    assert np.std(errors) == pytest.approx(sigma, rel=0.15)
    assert abs(np.mean(errors)) < 3 * sigma / math.sqrt(errors.size)
    assert not np.any(angle_errors)  # obs_noise_angle left at 0
    std = noise_std(PerturbationConfig(obs_noise=1.0, obs_noise_angle=2.0))
    assert sorted(set(std)) == [1.0, 2.0] and (std == 1.0).sum() == 12


def test_an_observation_delay_is_a_shift_of_the_true_state_by_that_many_steps():
    delay = 3
    env, obs = reach_env(obs_delay=delay)
    seen, true = [], [env.unwrapped.episode.sim.scene.payload.state.p.copy()]
    policy = baseline_leader(env)
    episode = env.unwrapped.episode
    for _ in range(15):
        obs, *_ = env.step(policy(obs))
        seen.append(obs[P_O].copy())
        true.append(episode.sim.scene.payload.state.p.copy())
        assert np.array_equal(episode.observation(2, true=True)[P_O], true[-1])  # what a privileged expert sees
        assert np.array_equal(episode.observation(2), obs)
    env.close()
    seen, true = np.array(seen), np.array(true)
    assert np.array_equal(seen[delay:], true[1:-delay])
    assert np.array_equal(seen[:delay - 1], np.repeat(true[:1], delay - 1, axis=0))  # before: the first state
    assert not np.array_equal(seen[delay:], true[1 + delay:])


def test_an_action_delay_applies_each_action_that_many_steps_later():
    delay = 2
    env, _ = reach_env(action_delay=delay)
    sim, limits = env.unwrapped.episode.sim, env.unwrapped.episode.leader_limits
    actions = [np.full(6, 0.1 * (k + 1)) for k in range(5)]
    applied = []
    for a in actions:
        env.step(a)
        applied.append(sim.wrenches[-1].copy())
    env.close()
    assert not np.any(applied[:delay])
    for k in range(delay, 5):
        assert np.allclose(applied[k], actions[k - delay] * limits)


def grasp_load_centroid(perturbation: dict) -> tuple[np.ndarray, object]:
    """After 2 s at rest: where the grasps' vertical forces are centred, relative to the slab's
    centre (m, world frame), and the episode."""
    env, _ = reach_env(mass_range=(0.2, 0.2), **perturbation)
    episode = env.unwrapped.episode
    for _ in range(40):
        env.step(np.zeros(6))
    scene = episode.sim.scene
    lift = np.array([g.force_on_object()[2] for g in scene.grasps])
    points = np.array([r.state.ee_pos for r in scene.robots]) - scene.payload.state.p
    env.close()
    assert lift.sum() == pytest.approx(0.2 * 9.81, rel=0.05)  # the grasps carry the weight, offset or not
    return (lift[:, None] * points).sum(axis=0) / lift.sum(), episode


def test_a_centre_of_mass_offset_is_the_weights_moment_and_moves_the_load_towards_it():
    offset = 0.1
    centred, _ = grasp_load_centroid({})
    shifted, episode = grasp_load_centroid({"com_offset": offset})
    pert = episode.perturbation
    force, moment = pert.wrench(episode.sim.time)
    assert not force.any() and abs(moment[2]) < 1e-9
    assert np.linalg.norm(moment) == pytest.approx(0.2 * 9.81 * offset, rel=1e-3)
    towards = episode.sim.scene.payload.state.R @ pert.com_offset / offset
    # the grasps' lift is centred nearer the mass (the rest of the moment is in the grasps' own moments)
    assert abs(centred[:2] @ towards[:2]) < 0.005 and shifted[:2] @ towards[:2] > 0.03


def test_floor_friction_holds_the_bases_against_a_push_below_it():
    travelled = []
    for mu in (0.0, 0.2):
        env, obs = reach_env(base_friction=mu)
        start = obs[P_O].copy()
        push = np.array([0.3, 0, 0, 0, 0, 0])  # 19 N on the leader
        for _ in range(20):
            obs, *_ = env.step(push)
        travelled.append(np.linalg.norm(obs[P_O] - start))
        env.close()
    assert travelled[0] > 0.01 and travelled[1] < 0.2 * travelled[0]


@pytest.mark.parametrize("field, value, message", [
    ("slab_force", -1.0, "perturbation.slab_force"),
    ("obs_noise", math.nan, "perturbation.obs_noise"),
    ("obs_delay", 1.5, "perturbation.obs_delay"),
    ("action_delay", -1, "perturbation.action_delay"),
    ("slab_force_shape", "square", "perturbation.slab_force_shape"),
    ("mass_range", (0.2, 0.1), "perturbation.mass_range"),
    ("com_offset", 0.3, "perturbation.com_offset"),
    ("slab_force_period", 0.0, "perturbation.slab_force_period"),
    ("slab_force_direction", (0, 0, 0), "perturbation.slab_force_direction"),
])
def test_bad_values_are_refused_naming_the_field(field, value, message):
    with pytest.raises((ValueError, TypeError), match=message.replace(".", r"\.")):
        EnvConfig(perturbation={field: value})


def test_a_mass_range_beyond_the_teams_capacity_or_given_twice_is_refused():
    with pytest.raises(ValueError, match=r"perturbation\.mass_range"):
        EnvConfig(perturbation={"mass_range": (0.1, 5.0)})
    with pytest.raises(ValueError, match="give one"):
        EnvConfig(perturbation={"mass_range": (0.05, 0.1)}, randomization=RandomizationConfig(mass_range=(0.05, 0.1)))


def test_one_env_reset_twice_with_one_seed_gives_the_same_perturbed_episode():
    env = gym.make("CoopManipReach-v0", task_seed=10003,
                   perturbation={"slab_force": 2.0, "obs_noise": 0.002, "obs_delay": 1, "slab_force_shape": "impulse"})
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        trajectory = [obs]
        for _ in range(15):
            obs, *_ = env.step(np.full(6, 0.05))
            trajectory.append(obs)
        runs.append(np.array(trajectory))
    env.reset()  # an unseeded reset goes on drawing: another perturbed episode
    for _ in range(15):
        obs, *_ = env.step(np.full(6, 0.05))
    env.close()
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(obs, runs[0][-1])


def test_the_parallel_env_takes_a_perturbation_for_its_agents_and_its_followers_law():
    penv = coopenv.parallel_env(task="reach", n_followers=2, perturbation={"obs_noise": 0.003, "action_delay": 1})
    obs, _ = penv.reset(seed=10003)
    episode = penv.episode
    p_o = LEADER_LAYOUT.slice("p_o")  # where FOLLOWER_LAYOUT has it too
    errors = []
    for _ in range(10):
        obs, *_ = penv.step({a: np.zeros(penv.action_space(a).shape) for a in penv.agents})
        errors.append(obs["follower_0"][p_o] - episode.sim.scene.payload.state.p)
    first = dict(obs)
    penv.close()
    assert 0.5 * 0.003 < np.std(errors) < 2 * 0.003  # the followers' rows (and so their law) are noisy
    again = coopenv.parallel_env(task="reach", n_followers=2, perturbation={"obs_noise": 0.003, "action_delay": 1})
    again.reset(seed=10003)
    for _ in range(10):
        obs, *_ = again.step({a: np.zeros(again.action_space(a).shape) for a in again.agents})
    again.close()
    assert all(np.array_equal(obs[a], first[a]) for a in obs)

import gc
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import coopenv
from coopenv.control.leader import TRACKING_REFERENCE_WIDTH
from coopenv.envs import (
    TERMINATION_REASONS,
    VARIANTS,
    baseline_leader,
    baseline_policies,
    parallel_env,
    termination_reason,
)

SHORT_TASK = "F[0,12](norm(p - [0.5,0.3,0.4]) <= 0.2) & G[12,15](norm(p - [0.5,0.3,0.4]) <= 0.2)"
ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("leader_action", ["wrench", "force"])
def test_pettingzoo_parallel_api(leader_action):
    from pettingzoo.test import parallel_api_test

    env = parallel_env(task="reach", leader_action=leader_action)
    parallel_api_test(env, num_cycles=30)
    env.close()


def test_pettingzoo_parallel_seed():
    from pettingzoo.test import parallel_seed_test

    parallel_seed_test(lambda: parallel_env(task="reach"), num_cycles=10)


def test_pettingzoo_aec_api():
    from pettingzoo.test import api_test

    aec = coopenv.env(task="reach")
    api_test(aec, num_cycles=10)
    aec.close()


@pytest.mark.parametrize("env_id", sorted(VARIANTS))
def test_gymnasium_and_sb3_checkers(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_agents_spaces_and_state():
    env = parallel_env(n_followers=3, n_leaders=1, task="reach")
    obs, infos = env.reset(seed=0)
    assert env.agents == ["follower_0", "follower_1", "follower_2", "leader_0"]
    assert obs["leader_0"].shape == env.observation_space("leader_0").shape == (36,)
    assert obs["follower_0"].shape == (28,)
    assert env.state().shape == env.state_space.shape
    env.close()


def _load_script():
    from coopenv.lab import ppc_leader

    return ppc_leader


@pytest.mark.slow
def test_baselines_through_the_envs_reproduce_the_script(tmp_path):
    script = _load_script()
    args = script.parse_args(["--task", SHORT_TASK, "--out", str(tmp_path), "--no-plots"])
    summary = script.run(args)
    assert summary["stl_satisfied"]

    # ParallelEnv: every agent acts at every physics step
    penv = parallel_env(task=SHORT_TASK, control_substeps=1)
    obs, _ = penv.reset(seed=0)
    policies = baseline_policies(penv)
    while penv.agents:
        obs, rew, term, trunc, info = penv.step({a: policies[a](obs[a]) for a in penv.agents})
    par = info["leader_0"]
    penv.close()
    assert par["robustness_final"] and termination_reason(par) is None
    assert par["robustness"] == pytest.approx(summary["stl_robustness"], abs=1e-6)

    # CoopManip-v0 with the PPC leader, followers inside
    genv = gym.make("CoopManip-v0", task=SHORT_TASK, control_substeps=1)
    o, _ = genv.reset(seed=0)
    leader = baseline_leader(genv)
    done = False
    while not done:
        o, r, te, tr, info = genv.step(leader(o))
        done = te or tr
    genv.close()
    assert info["robustness"] == pytest.approx(summary["stl_robustness"], abs=1e-6)


def test_bad_actions():
    env = parallel_env(task="reach")
    env.reset(seed=0)
    good = {a: np.zeros(6) for a in env.agents}
    with pytest.raises(ValueError, match="follower_1"):
        env.step({**good, "follower_1": np.array([np.nan, 0, 0, 0, 0, 0])})
    with pytest.raises(ValueError, match="leader_0.*shape"):
        env.step({**good, "leader_0": np.zeros(4)})
    with pytest.raises(ValueError, match="missing"):
        env.step({"leader_0": np.zeros(6)})
    env.close()
    g = gym.make("CoopManipReach-v0")
    g.reset(seed=0)
    with pytest.raises(ValueError, match="leader_0"):
        g.step(np.array([0, 0, np.inf, 0, 0, 0]))
    g.close()


def test_out_of_range_actions_are_clipped():
    def run(action):
        g = gym.make("CoopManipReach-v0")
        g.reset(seed=4)
        for _ in range(5):
            o, *_ = g.step(action)
        g.close()
        return o

    np.testing.assert_array_equal(run(np.array([3.0, -7.0, 0, 0, 0, 0])), run(np.array([1.0, -1.0, 0, 0, 0, 0])))


def test_termination_is_reported():
    g = gym.make("CoopManip-v0", termination=coopenv.envs.TerminationConfig(drop_height=0.01))
    g.reset(seed=0)
    push_down = np.array([0, 0, -1.0, 0, 0, 0])
    for _ in range(200):
        o, r, te, tr, info = g.step(push_down)
        if te or tr:
            break
    g.close()
    assert te and not tr
    assert termination_reason(info) in TERMINATION_REASONS


def _rollout(env, seed, steps=8):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(123)
    for _ in range(steps):
        obs, r, te, tr, info = env.step(rng.uniform(-0.3, 0.3, 6))
        out.append(np.append(obs, r))
    return np.concatenate(out), env.unwrapped.episode.task.text


def test_seeding_is_bitwise_reproducible():
    randomization = coopenv.envs.RandomizationConfig(mass_range=(0.03, 0.25), position_noise=0.2, yaw_noise=0.3)
    kw = dict(task="reach", randomization=randomization)
    a, b = gym.make("CoopManipReach-v0", **kw), gym.make("CoopManipReach-v0", **kw)
    ra, ta = _rollout(a, 5)
    rb, tb = _rollout(b, 5)
    np.testing.assert_array_equal(ra, rb)
    assert ta == tb
    # unseeded resets after a seeded one stay reproducible, and differ from the first episode
    ra2, ta2 = _rollout(a, None)
    rb2, tb2 = _rollout(b, None)
    np.testing.assert_array_equal(ra2, rb2)
    assert ta2 != ta
    rc, _ = _rollout(a, 6)
    assert not np.array_equal(rc[:36], ra[:36])
    a.close()
    b.close()


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    import os

    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.slow
def test_create_step_close_cycles_leak_nothing():
    ids = []
    for k in range(200):
        if k == 20:
            gc.collect()
            base = _rss_mb()
        env = gym.make("CoopManipReach-v0")
        env.reset(seed=k)
        env.step(env.action_space.sample())
        ids.append(env.unwrapped.episode.sim.scene.world.client_id)
        env.close()
    gc.collect()
    assert not any(pb.isConnected(physicsClientId=i) for i in set(ids))
    assert _rss_mb() - base < 50.0


def test_rgb_array_frames_show_the_scene_and_change():
    env = gym.make("CoopManipReach-v0", render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.size > 0
    assert f0.std() > 5  # not a blank image
    push = np.array([0.5, 0.5, 0, 0, 0, 0])
    for _ in range(20):
        env.step(push)
    f1 = env.render()
    env.close()
    assert f1.shape == f0.shape
    assert np.mean(np.abs(f1.astype(int) - f0.astype(int))) > 1.0


def test_record_video_wrapper(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("CoopManipReach-v0", render_mode="rgb_array"), str(tmp_path), episode_trigger=lambda e: True
    )
    env.reset(seed=0)
    for _ in range(10):
        env.step(env.action_space.sample())
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_a_formula_beyond_the_vertical_workspace_is_warned_of_before_the_run():
    g = gym.make("CoopManip-v0", task="F[0,5](norm(p - [0,0,0.75]) <= 0.1)")
    with pytest.warns(UserWarning, match="outside the team's vertical workspace"):
        g.reset(seed=0)
    g.close()
    lift = gym.make("CoopManipLift-v0")
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*vertical workspace.*")
        lift.reset(seed=1)  # the lift family lies inside by construction
    lift.close()


def test_a_reset_reuses_the_scene_and_gives_the_episode_a_new_env_gives():
    """Resets rearrange the last episode's scene in place (same client, ~1/7 of a build); every
    episode must still be the one a new env gives for its seed, bit for bit, whatever ran before
    (here a torn grasp under a 64 N push)."""
    randomization = coopenv.envs.RandomizationConfig(mass_range=(0.03, 0.25), position_noise=0.2, yaw_noise=0.3)
    kw = dict(task="reach", randomization=randomization)
    env = gym.make("CoopManip-v0", **kw)
    env.reset(seed=1)
    client = env.unwrapped.episode.sim.scene.world.client_id
    stale = env.unwrapped.episode.sim
    reason = None
    for _ in range(400):
        _, _, te, tr, info = env.step(np.ones(6))
        if te or tr:
            reason = termination_reason(info)
            break
    assert reason == "grasp_broken"
    for seed in (5, 8):
        reused, task = _rollout(env, seed)
        assert env.unwrapped.episode.sim.scene.world.client_id == client
        new = gym.make("CoopManip-v0", **kw)
        expected, expected_task = _rollout(new, seed)
        new.close()
        np.testing.assert_array_equal(reused, expected)
        assert task == expected_task
    with pytest.raises(RuntimeError, match="released its scene"):
        stale.rollout(1)
    env.close()
    assert not pb.isConnected(physicsClientId=client)


def test_parallel_env_resets_reuse_the_scene_and_match_a_new_env():
    def episode(penv, seed):
        obs, _ = penv.reset(seed=seed)
        rows = [penv.state()]
        rng = np.random.default_rng(seed)
        for _ in range(30):
            obs, *_ = penv.step({a: rng.uniform(-0.5, 0.5, 6) for a in penv.agents})
            rows.append(np.concatenate([penv.state(), *obs.values()]))
        return rows

    penv = coopenv.parallel_env(task="reach")
    episode(penv, 2)
    reused = episode(penv, 3)
    new = coopenv.parallel_env(task="reach")
    expected = episode(new, 3)
    for a, b in zip(reused, expected):
        np.testing.assert_array_equal(a, b)
    penv.close()
    new.close()


@pytest.mark.parametrize("family", ["avoid", "either", "until"])
def test_the_new_families_run_with_ppc_and_draw_their_markers(family):
    """Each family beyond the fragment: a registered variant whose PPC baseline (the extended
    compiler's plan) meets a training task, and whose frames show the task's markers."""
    from coopenv.registration import FAMILY_ENV_IDS

    env = gym.make(FAMILY_ENV_IDS[family], render_mode="rgb_array")
    obs, info = env.reset(seed=4)
    ppc = baseline_leader(env)
    # a chain of via-point funnels (detour, corridor) is tracked with the higher-bandwidth gains
    assert env.unwrapped.episode.leader_tracking == (family != "either")
    assert ppc.policy.config.reference_width == (3.0 if family == "either" else TRACKING_REFERENCE_WIDTH)
    frame = env.render()
    markers = env.unwrapped.episode._overlay
    assert len(markers.bodies) == (2 if family == "either" else 1)
    assert len(markers.obstacles) == (family == "avoid") and len(markers.corridors) == (2 if family == "until" else 0)
    if family == "avoid":  # the obstacle's red shows in the frame
        assert np.any((frame[..., 0] > 150) & (frame[..., 1] < 60) & (frame[..., 2] < 60))
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(ppc(obs))
        done = terminated or truncated
    assert termination_reason(info) is None and info["robustness"] > 0.02
    client = env.unwrapped.episode.sim.scene.world.client_id
    n_bodies = pb.getNumBodies(physicsClientId=client)
    n_markers = len(markers.bodies) + len(markers.obstacles) + len(markers.corridors)
    env.reset(seed=5)  # the markers go with their episode
    assert pb.getNumBodies(physicsClientId=client) == n_bodies - n_markers
    env.close()

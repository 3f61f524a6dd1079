"""Rendering that survives real use: no display is a clear exception, not the end of the
process; the frames of every registered id show the robots (the paper's 3 m target spheres
included); RecordVideo writes them."""

import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import coopenv
from coopenv.registration import VARIANTS
from coopenv.sim import DisplayUnavailableError, display_problem


def test_display_problem_reads_the_display_variable():
    assert "DISPLAY is not set" in display_problem({}, "linux")
    assert "/tmp/.X11-unix/X987" in display_problem({"DISPLAY": ":987"}, "linux")
    assert display_problem({"DISPLAY": "somehost:0"}, "linux") is None  # a remote display: not checked
    assert display_problem({}, "darwin") is None


def test_human_rendering_without_a_display_raises_and_check_env_survives(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(DisplayUnavailableError, match="render_mode='human'"):
        gym.make("CoopManipReach-v0", render_mode="human")
    with pytest.raises(DisplayUnavailableError, match="xvfb-run"):
        coopenv.parallel_env(render_mode="human")
    env = gym.make("CoopManipReach-v0")
    with pytest.raises(DisplayUnavailableError):  # gymnasium's checker with its defaults: raised, not exit()
        check_env(env.unwrapped)
    env.close()
    assert os.getpid()  # still here


def _robot_pixels(env) -> tuple[float, int, float]:
    ep = env.unwrapped.episode
    rgb, ids = ep.render_rgb(segmentation=True)
    robots = [r.body_id for r in ep.sim.scene.robots]
    _, counts = np.unique(rgb.reshape(-1, 3), axis=0, return_counts=True)
    seen = [b for b in robots if np.any(ids == b)]
    return float(np.isin(ids, robots).mean()), len(seen), counts.max() / counts.sum()


@pytest.mark.parametrize("env_id", sorted(VARIANTS))
def test_every_registered_id_renders_frames_that_show_the_robots(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=10000)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    robot_fraction, robots_seen, largest_colour = _robot_pixels(env)
    assert robots_seen == 3 and robot_fraction > 0.03, (robot_fraction, robots_seen)
    assert largest_colour < 0.6  # no region fills the frame (the paper's 3 m spheres drew it solid green)
    env.close()


def test_record_video_writes_the_frames(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(gym.make("CoopManip-v1", render_mode="rgb_array"), str(tmp_path),
                                   episode_trigger=lambda k: True, video_length=10, disable_logger=True)
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(6))
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_the_parallel_env_frames_show_the_robots_on_the_paper_task():
    penv = coopenv.parallel_env(render_mode="rgb_array", task="paper")
    penv.reset(seed=0)
    assert penv.render().shape == (240, 320, 3)
    robot_fraction, robots_seen, largest_colour = _robot_pixels(penv)
    assert robots_seen == 3 and robot_fraction > 0.03 and largest_colour < 0.6
    penv.close()

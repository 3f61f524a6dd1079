"""Teleoperation without a display: the keyboard mapping, a scripted person meeting a reach task,
demonstrations that replay exactly, runs that end early and keep what they recorded."""

import json
import shutil
import subprocess
import sys
from argparse import Namespace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import coopenv  # noqa: F401
from coopenv.control import FOLLOWER_LAYOUT
from coopenv.stl import make_task
from coopenv.teleop import (
    KEY_BINDINGS,
    Device,
    DeviceState,
    ScriptedDevice,
    TeleopLeader,
    command_from_events,
    load_demonstration,
)
from coopenv.teleop.devices import B3G_LEFT_ARROW, B3G_RIGHT_ARROW, B3G_UP_ARROW, KEY_IS_DOWN, KEY_WAS_RELEASED
from coopenv.teleop.devices import KEY_WAS_TRIGGERED as TRIGGERED
from coopenv.teleop.overlay import TaskOverlay, overlay_lines, target_regions

ROOT = Path(__file__).resolve().parents[2]


def _script():
    from coopenv.lab import teleop_leader

    return teleop_leader


def test_keys_command_motion_while_held_and_stop_on_release():
    assert np.all(command_from_events({}).velocity == 0)
    press = command_from_events({B3G_RIGHT_ARROW: KEY_IS_DOWN | TRIGGERED})
    np.testing.assert_array_equal(press.velocity, [1, 0, 0, 0, 0, 0])
    held = command_from_events({B3G_RIGHT_ARROW: KEY_IS_DOWN, B3G_UP_ARROW: KEY_IS_DOWN})  # key repeat: still down
    np.testing.assert_array_equal(held.velocity, [1, 1, 0, 0, 0, 0])
    released = command_from_events({B3G_RIGHT_ARROW: KEY_WAS_RELEASED})
    np.testing.assert_array_equal(released.velocity, np.zeros(6))
    both = command_from_events({B3G_RIGHT_ARROW: KEY_IS_DOWN, B3G_LEFT_ARROW: KEY_IS_DOWN})
    np.testing.assert_array_equal(both.velocity, np.zeros(6))  # opposite keys cancel
    up_turn = command_from_events({ord("u"): KEY_IS_DOWN, ord(","): KEY_IS_DOWN})
    np.testing.assert_array_equal(up_turn.velocity, [0, 0, 1, 0, 0, 1])
    assert command_from_events({ord("r"): TRIGGERED | KEY_IS_DOWN}).reset
    assert command_from_events({27: TRIGGERED}).quit and not command_from_events({ord("x"): KEY_IS_DOWN}).quit
    assert set(KEY_BINDINGS) >= {B3G_LEFT_ARROW, B3G_RIGHT_ARROW, B3G_UP_ARROW}
    with pytest.raises(TypeError, match="getKeyboardEvents"):
        command_from_events([(65296, 1)])


def test_teleop_leader_ramps_its_command_and_stays_within_the_limits():
    lead = TeleopLeader(ScriptedDevice([(1.0, [1, -1, 0, 0, 0, 1])]))
    obs = FOLLOWER_LAYOUT.pack(t=0.0, p_o=(0, 0, 0.4), eta_o=(0, 0, 0), v_o=np.zeros(6), ee_pos=(0.2, 0, 0.4),
                               ee_eta=(0, 0, 0), ee_twist=np.zeros(6), grasp_offset=(0.2, 0, 0))
    lead.act(obs)
    obs[0] = 0.4
    u = lead.act(obs)
    np.testing.assert_allclose(lead.command[:2], [0.1, -0.1])  # 0.25 m/s^2 x 0.4 s, not the 0.2 m/s asked
    assert u[0] > 0 > u[1] and np.all(np.abs(u[:3]) <= 16.0 + 1e-12)
    obs[0] = 5.0  # past the script: the command ramps back to rest
    lead.act(obs)
    np.testing.assert_allclose(lead.command, 0.0)
    with pytest.raises(TypeError, match="Device"):
        TeleopLeader("keyboard")
    with pytest.raises(ValueError, match="segments\\[0\\]"):
        ScriptedDevice([(1.0, [2, 0, 0, 0, 0, 0])])


def _reach_script(seed: int):
    """A person's moves for a reach task: straight at the target at a steady speed, then hold."""
    task = make_task("reach", seed=seed)
    center = next(c for c, _ in target_regions(task.formula))
    d = center[:2] - np.asarray(task.start[:2])
    frac = d / np.max(np.abs(d)) * 0.8  # per-axis fractions of the 0.2 m/s limit
    duration = float(np.max(np.abs(d)) / (0.8 * 0.2))
    return [[duration, [frac[0], frac[1], 0, 0, 0, 0]], [60.0, [0, 0, 0, 0, 0, 0]]]


def test_a_scripted_person_meets_a_reach_task_and_the_demonstration_replays(tmp_path, monkeypatch):
    """The run goes into a Minari dataset that replays bit for bit; a second run appends to it."""
    import minari

    from coopenv import datasets

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    script = _script()
    seed = 10_004
    (tmp_path / "moves.json").write_text(json.dumps(_reach_script(seed)))
    argv = ["--task", "reach", "--seed", str(seed), "--script", str(tmp_path / "moves.json"), "--no-gui",
            "--out", str(tmp_path / "run"), "--no-plots"]
    summary = script.run(script.parse_args(argv))
    assert summary["ended_by"] == "horizon" and summary["terminated"] is None
    assert summary["stl_satisfied"] and summary["stl_robustness"] > 0
    ppc_keys = {"task", "formula", "funnels", "stl_robustness", "stl_satisfied", "funnel_violations",
                "max_funnel_ratio", "mass_estimates", "terminated", "sim_seconds", "wall_seconds"}
    assert ppc_keys <= set(summary)
    trace = np.load(tmp_path / "run" / "trace.npz")
    assert {"t", "p_o", "eta_o", "v_o", "x_od", "e", "gamma", "target", "u_leader", "m_hat"} <= set(trace.files)
    assert summary["dataset"] == f"coopenv/teleop-reach-s{seed}-v0" and summary["dataset_episode"] == 0
    ds = minari.load_dataset(summary["dataset"])
    ep = next(ds.iterate_episodes())
    assert len(ep) == summary["demonstration_steps"] > 100 and ep.truncations[-1]
    assert ep.infos["robustness"][-1] == pytest.approx(summary["stl_robustness"])
    assert datasets.episode_seeds(ds) == [seed]
    assert datasets.replay(ds) == 1  # through recover_environment(): every observation identical
    # the same task again: one more episode in the same dataset
    assert script.run(script.parse_args(argv))["dataset_episode"] == 1
    assert minari.load_dataset(summary["dataset"]).total_episodes == 2


def test_an_old_demonstration_file_still_loads_and_fills_a_replay_buffer(tmp_path):
    from stable_baselines3.common.buffers import ReplayBuffer

    from coopenv.teleop import DemonstrationRecorder

    env = gym.make("CoopManipReach-v0")
    obs, info = env.reset(seed=3)
    recorder = DemonstrationRecorder("CoopManipReach-v0", {}, 3, info)
    for _ in range(5):
        nxt, reward, terminated, truncated, info = env.step(np.zeros(6))
        recorder.add(obs, np.zeros(6), reward, nxt, terminated, truncated, info)
        obs = nxt
    env.close()
    demo = recorder.demonstration()
    assert demo.infos["robustness"].shape == (6,)
    loaded = load_demonstration(demo.save(tmp_path / "demonstration.npz"))
    np.testing.assert_array_equal(loaded.next_observations, demo.next_observations)
    assert (loaded.env_id, loaded.seed) == ("CoopManipReach-v0", 3)
    space = gym.spaces.Box(-np.inf, np.inf, (loaded.observations.shape[1],), np.float64)
    buffer = ReplayBuffer(len(loaded), space, gym.spaces.Box(-1, 1, (6,), np.float64), device="cpu")
    loaded.add_to(buffer)
    assert buffer.size() == len(loaded) == 5


class _Failing(Device):
    def __init__(self, after: float, error: Exception):
        self.after, self.error = after, error

    def state(self, t):
        if t >= self.after:
            raise self.error
        return DeviceState(velocity=np.array([0.5, 0, 0, 0, 0, 0]))


@pytest.mark.parametrize(
    "error,ended_by",
    [(RuntimeError("the joystick came unplugged"), "device_error"), (ConnectionError("window gone"), "window_closed")],
)
def test_a_failing_device_ends_the_run_and_keeps_the_recording(tmp_path, monkeypatch, capsys, error, ended_by):
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    script = _script()
    monkeypatch.setattr(script, "ScriptedDevice", lambda segments, quit_at_end: _Failing(2.0, error))
    args = Namespace(task="reach", seed=0, out=str(tmp_path / "run"), script="x", segments=[], no_gui=True,
                     speed=1.0, no_plots=True, dataset="coopenv/teleop-test-v0")
    summary = script.run(args)
    assert str(error) in capsys.readouterr().err
    assert summary["ended_by"] == ended_by and summary["demonstration_steps"] == 40
    ep = next(minari.load_dataset("coopenv/teleop-test-v0").iterate_episodes())
    assert ep.actions.shape == (40, 6) and ep.truncations[-1]  # cut short: marked truncated
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["ended_by"] == ended_by


def test_overlay_shows_the_task():
    task = make_task("sequence", seed=2)
    regions = target_regions(task.formula)
    assert len(regions) == 3 and all(r == 0.15 for _, r in regions)
    lines = overlay_lines(task.text, 3.0, 10.0, (-np.inf, 0.05), "keys")
    assert "left   7.0 s" in lines[1] and "[-inf, +0.050]" in lines[2] and lines[-1] == "keys"


@pytest.mark.parametrize("period", [-0.1, float("nan"), "fast"])
def test_a_bad_text_period_is_refused_naming_it(period):
    from coopenv.sim import World

    with World() as world, pytest.raises(ValueError, match="text_period"):
        TaskOverlay(world, make_task("reach", seed=0).formula, text_period=period)


def _xvfb():
    if shutil.which("xvfb-run") is None:
        subprocess.run(["apt-get", "install", "-y", "-q", "xvfb"], capture_output=True, timeout=600)
    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb could not be installed here")
    return ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24"]


@pytest.mark.slow
def test_the_gui_opens_draws_and_closes_under_a_virtual_display(tmp_path):
    xvfb = _xvfb()
    (tmp_path / "moves.json").write_text(json.dumps([[1.5, [0.5, 0, 0, 0, 0, 0]]]))
    teleop = xvfb + [sys.executable, "baselines/teleop_leader.py", "--task", "reach", "--script",
                     str(tmp_path / "moves.json"), "--speed", "10", "--out", str(tmp_path / "teleop"), "--no-plots"]
    out = subprocess.run(teleop, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert json.loads((tmp_path / "teleop" / "summary.json").read_text())["ended_by"] == "quit"
    ppc = xvfb + [sys.executable, "baselines/ppc_leader.py", "--gui", "--duration", "2", "--speed", "10",
                  "--out", str(tmp_path / "ppc"), "--no-plots"]
    out = subprocess.run(ppc, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    # drawing paused while bodies load, the overlay's text throttled, a closed window's keyboard (gui_checks.py)
    out = subprocess.run(xvfb + [sys.executable, str(Path(__file__).with_name("gui_checks.py"))], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert [line.split()[1].rstrip(":") for line in out.stdout.splitlines() if line.startswith("ok ")] == [
        "drawing_paused", "overlay_text", "closed_window"], out.stdout[-2000:]

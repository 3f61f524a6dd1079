"""A person leads the team from the keyboard; the followers carry the slab with the paper's law.

    python baselines/teleop_leader.py --task reach [--seed 3] [--out runs/teleop]
    python baselines/teleop_leader.py --task reach --script moves.json --no-gui   # a scripted device

Opens pybullet's GUI with the task drawn in it (target regions as translucent spheres, the active
one green) and live text: the task, the active deadline and the time left, the online monitor's
robustness interval, the key help. Keys: arrows move the slab in x / y, u / j up / down, , / . turn
it, r restarts the episode, q or Escape ends the run. The run goes through CoopManip-v0 (the
task's variant: the same 16 N / 2 N m leader limits as the PPC baseline on reach and sequence) at
its 20 Hz control rate, paced to real time (``--speed``).

Writes into --out the same summary.json, trace.npz and figures as ppc_leader.py (same keys), and
adds the episode to a Minari dataset (``--dataset``, default ``coopenv/teleop-{task}-s{seed}-v0``;
a new one, or appended to the one earlier runs of the same task wrote): the leader's view in
CoopManip-v0's own spaces, as ``python -m coopenv.datasets`` collects it (:mod:`coopenv.datasets`;
old ``demonstration.npz`` files still load with :func:`coopenv.teleop.load_demonstration`). An
unknown task is refused
before the window opens; a device error, the window being closed or Ctrl-C end the run with a
message, and what was recorded so far is still written.

--script FILE replays a JSON list of [duration_s, [vx, vy, vz, wx, wy, wz]] segments (fractions
of the speed limits) instead of the keyboard.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from coopenv.cli import nonnegative_int, positive_float
from coopenv.control.observation import LEADER_LAYOUT
from coopenv.envs import CoopManipEnv, termination_reason
from coopenv.extras import MissingExtra, require
from coopenv.registration import FAMILY_ENV_IDS, FORMULA_ENV_ID, VARIANTS
from coopenv.stl import make_task
from coopenv.teleop import KEY_HELP, DemonstrationRecorder, KeyboardDevice, ScriptedDevice, TeleopConfig, TeleopLeader
from coopenv.teleop.overlay import TaskOverlay

#: the env variant of each named task family (its leader limits); formulas use CoopManip-v0's
TASK_VARIANTS = FAMILY_ENV_IDS


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="reach", help="paper, reach, sequence or an STL formula (default reach)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="task draw and episode seed (default 0)")
    ap.add_argument("--out", default="runs/teleop", help="output folder (default runs/teleop)")
    ap.add_argument("--script", default=None, help="a JSON file of [duration, velocity] segments instead of the keys")
    ap.add_argument("--no-gui", action="store_true", help="no window (needs --script)")
    ap.add_argument("--speed", type=positive_float, default=1.0, help="simulated / wall time with the GUI (default 1)")
    ap.add_argument("--no-plots", action="store_true", help="skip the figures")
    ap.add_argument("--dataset", default=None,
                    help="the Minari dataset the episode goes into (default coopenv/teleop-{task}-s{seed}-v0)")
    args = ap.parse_args(argv)
    try:
        require("minari", "h5py", purpose="the teleoperated run's Minari dataset")
    except MissingExtra as exc:
        ap.error(str(exc))
    if args.dataset is None:
        family = args.task if args.task in TASK_VARIANTS else "formula"
        args.dataset = f"coopenv/teleop-{family}-s{args.seed}-v0"
    try:
        make_task(args.task, seed=args.seed)
    except ValueError as exc:
        ap.error(f"--task: {exc}")
    if args.no_gui and args.script is None:
        ap.error("--no-gui needs --script (the keyboard lives in the GUI window)")
    if args.script is not None:
        try:
            args.segments = json.loads(Path(args.script).read_text())
            ScriptedDevice(args.segments)
        except (OSError, ValueError, TypeError) as exc:
            ap.error(f"--script: {exc}")
    return args


def env_for(task: str, seed: int, gui: bool) -> tuple[CoopManipEnv, str, dict]:
    env_id = TASK_VARIANTS.get(task, FORMULA_ENV_ID)
    kwargs = {**VARIANTS[env_id], "task": task, "task_seed": seed}
    return CoopManipEnv(render_mode="human" if gui else None, **kwargs), env_id, kwargs


def run(args) -> dict:
    env, env_id, env_kwargs = env_for(args.task, args.seed, gui=not args.no_gui)
    obs, info = env.reset(seed=args.seed)
    reset_info = info
    ep = env.episode
    world = ep.sim.scene.world
    device = ScriptedDevice(args.segments, quit_at_end=True) if args.script else KeyboardDevice(world)
    limits = TeleopConfig(max_force=float(ep.leader_limits[0]), max_moment=float(ep.leader_limits[3]))
    leader = TeleopLeader(device, limits)
    overlay = TaskOverlay(world, ep.task.formula, KEY_HELP if not args.script else "scripted device")
    recorder = DemonstrationRecorder(env_id, env_kwargs, args.seed, reset_info)
    rec = {k: [] for k in ("t", "p_o", "eta_o", "v_o", "x_od", "e", "gamma", "target", "u_leader", "m_hat")}
    ended_by, message = None, None
    wall0 = time.perf_counter()
    device.start()
    try:
        done = False
        while not done:
            t = float(obs[0])
            u = leader.act(obs)
            state = leader.last_state
            if state.quit:
                ended_by = "quit"
                break
            if state.reset:
                obs, info = env.reset(seed=args.seed)
                leader.reset()
                recorder = DemonstrationRecorder(env_id, env_kwargs, args.seed, info)
                rec = {k: [] for k in rec}
                continue
            action = np.clip(u / ep.leader_limits, -1.0, 1.0)
            target = obs[LEADER_LAYOUT.slice("target")]
            rec["t"].append(t)
            rec["p_o"].append(obs[1:4])
            rec["eta_o"].append(obs[4:7])
            rec["v_o"].append(obs[7:13])
            rec["target"].append(target)
            rec["e"].append(obs[1:4] - target)
            rec["gamma"].append(obs[LEADER_LAYOUT.slice("gamma")][0])
            rec["u_leader"].append(action * ep.leader_limits)
            sp = env.followers[0].set_point
            rec["x_od"].append(sp if sp is not None else np.r_[obs[1:7]])
            rec["m_hat"].append([f.m_hat for f in env.followers])
            next_obs, reward, terminated, truncated, info = env.step(action)
            recorder.add(obs, action, reward, next_obs, terminated, truncated, info)
            obs, done = next_obs, terminated or truncated
            deadline = ep.schedule.deadline(t) if ep.schedule is not None else ep.task.horizon
            overlay.update(float(obs[0]), obs[1:4], target if ep.schedule is not None else None, deadline,
                           info["robustness_interval"], ep.task.text)
            if not args.no_gui:  # pace to real time (x --speed)
                lag = float(obs[0]) / args.speed - (time.perf_counter() - wall0)
                if lag > 0:
                    time.sleep(lag)
        else:
            ended_by = termination_reason(info) or "horizon"
    except KeyboardInterrupt:
        ended_by, message = "interrupted", "stopped by Ctrl-C"
    except ConnectionError as exc:
        ended_by, message = "window_closed", str(exc)
    except Exception as exc:  # a device (or anything it drives) failed: end the run, keep what we have
        ended_by, message = "device_error", f"{type(exc).__name__}: {exc}"
    finally:
        device.stop()
    wall = time.perf_counter() - wall0
    summary = write_outputs(args, env, rec, recorder, info, ended_by, wall)
    env.close()
    if message:
        print(f"teleop_leader.py: run ended early: {message}; what was recorded is in {args.out}", file=sys.stderr)
    return summary


def write_outputs(args, env, rec, recorder, info, ended_by, wall) -> dict:
    """summary.json, trace.npz, figures (ppc_leader.py's keys), and the episode into the Minari dataset."""
    ep = env.episode
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v, dtype=float) for k, v in rec.items()}
    n = arrays["t"].shape[0]
    for k, width in (("p_o", 3), ("eta_o", 3), ("v_o", 6), ("x_od", 6), ("e", 3), ("target", 3), ("u_leader", 6)):
        arrays[k] = arrays[k].reshape(n, width)
    arrays["m_hat"] = arrays["m_hat"].reshape(n, env.config.n_followers)
    gamma = arrays["gamma"]
    ratio = np.abs(arrays["e"]) / np.where(gamma > 0, gamma, np.inf)[:, None] if n else np.zeros((0, 3))
    final = bool(info.get("robustness_final")) and termination_reason(info) is None
    robustness = float(info["robustness"]) if final else None
    sim_seconds = float(arrays["t"][-1]) if n else 0.0
    summary = {
        "task": ep.task.name,
        "formula": ep.task.text,
        "funnels": "compiled" if ep.schedule is not None and not ep.uses_paper_funnels else "paper",
        "stl_robustness": robustness,
        "stl_satisfied": bool(robustness is not None and robustness > 0),
        "funnel_violations": int(np.sum(np.any(ratio >= 1.0, axis=1))) if n else 0,
        "max_funnel_ratio": float(ratio.max()) if n else 0.0,
        "mass_estimates": [float(v) for v in arrays["m_hat"][-1]] if n else [],
        "object_mass": ep.mass,
        "mass_share": ep.mass / env.config.n_followers,
        "n_followers": env.config.n_followers,
        "n_leaders": 1,
        "max_height_error": float(np.max(np.abs(arrays["p_o"][:, 2] - ep.task.start[2]))) if n else 0.0,
        "terminated": termination_reason(info),
        "sim_seconds": sim_seconds,
        "wall_seconds": wall,
        "real_time_factor": sim_seconds / wall if wall > 0 else math.inf,
        "physics_hz": 1.0 / env.config.world.time_step,
        "seed": args.seed,
        "leader": "teleop",
        "ended_by": ended_by,
        "demonstration_steps": len(recorder),
        "dataset": None,
        "dataset_episode": None,
    }
    np.savez_compressed(out / "trace.npz", **arrays)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if len(recorder):
        from coopenv.datasets import demonstration_buffer, write_episodes

        demo = recorder.demonstration()
        dataset = write_episodes(args.dataset, demo.env_id, demo.env_kwargs, [demonstration_buffer(demo)],
                                 algorithm_name="teleop", description="a person leading CoopManip from the keyboard")
        summary["dataset"], summary["dataset_episode"] = args.dataset, int(dataset.total_episodes - 1)
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if not args.no_plots and n > 1:
        from .ppc_leader import plot

        plot(arrays, summary, out)
    return summary


def main(argv=None) -> int:
    args = parse_args(argv)
    summary = run(args)
    keys = ("stl_robustness", "stl_satisfied", "terminated", "ended_by", "sim_seconds", "demonstration_steps")
    print(json.dumps({k: summary[k] for k in keys}, indent=2))
    return 0 if summary["ended_by"] in ("horizon", "quit") else 1


if __name__ == "__main__":
    sys.exit(main())

"""The paper's Section VI simulation: two adaptive stiffness followers and one PPC leader.

    python baselines/ppc_leader.py [--duration 350] [--out runs/ppc_paper] [--task paper]

Writes into --out: summary.json (STL robustness and satisfaction, funnel violations, mass
estimates, timing), trace.npz (the trajectory at --record-hz), and the paper's figures:
funnels.png (Fig. 3a), leader_input.png (Fig. 3b), object_position.png (Fig. 3c) and
mass_estimate.png (Fig. 4). --task takes a named task (paper, reach, sequence; drawn with --seed)
or an STL formula; the paper task uses the paper's own funnels unless --funnels compiled.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from coopenv.actuation import ActuationConfig
from coopenv.cli import box_size, nonnegative_int, positive_float, positive_int
from coopenv.control import (
    AdaptiveStiffnessFollower,
    FollowerConfig,
    PrescribedPerformanceLeader,
    default_leader_config,
)
from coopenv.extras import require
from coopenv.sim import PHYSICS_RATES, SceneConfig, WorldConfig
from coopenv.sim.objects import PAPER_OBJECT_SIZE
from coopenv.stl import OnlineMonitor, make_task, paper_funnel_schedule
from coopenv.stl.planning import PlanConfig
from coopenv.team import (
    TRACE_SIZE,
    CoopSimulation,
    SimulationConfig,
    check_payload,
    targets_outside_workspace,
    team_limits,
)
from coopenv.teleop.overlay import TaskOverlay


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        help="simulated seconds (default: the task's horizon, 350 s for paper)",
    )
    ap.add_argument("--out", default="runs/ppc_paper", help="output folder (default runs/ppc_paper)")
    ap.add_argument("--no-plots", action="store_true", help="skip the figures")
    ap.add_argument("--gui", action="store_true", help="open the pybullet GUI with the task's live overlay")
    ap.add_argument("--speed", type=positive_float, default=1.0, help="with --gui: simulated / wall time (default 1)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the task family draw (default 0)")
    ap.add_argument("--mass", type=positive_float, default=0.05, help="object mass in kg (default 0.05)")
    ap.add_argument("--followers", type=positive_int, default=2, help="number of followers (default 2)")
    ap.add_argument("--object", type=box_size, default=PAPER_OBJECT_SIZE, metavar="LxWxH",
                    help="the carried box in m, e.g. 1.5x0.5x0.02 (default the paper's 0.5x0.5x0.02 slab; any "
                         "other size is grasped along its edges, coopenv.sim.objects)")
    ap.add_argument("--task", default="paper", help="a task family (paper, reach, sequence, lift, avoid, either, "
                    "until, mix) or an STL formula (default paper)")
    ap.add_argument(
        "--funnels",
        choices=("auto", "paper", "compiled"),
        default="auto",
        help="leader funnels: the paper's hand-made ones, or compiled from the formula "
        "(auto: paper for the paper task)",
    )
    ap.add_argument(
        "--margin", type=positive_float, default=0.02, help="robustness margin of compiled funnels (default 0.02 m)"
    )
    ap.add_argument(
        "--effort-scale", type=positive_float, default=1.0, help="multiplies the URDF effort limits (default 1)"
    )
    ap.add_argument(
        "--physics-hz", type=int, choices=PHYSICS_RATES, default=240,
        help="physics (and control) rate: 240 (default) or the fast mode 120 (fidelity: docs/speed.md)",
    )
    ap.add_argument(
        "--record-hz", type=positive_float, default=20.0, help="trace.npz sample rate (default 20 Hz, at least 10)"
    )
    args = ap.parse_args(argv)
    if args.record_hz < 10:
        ap.error("--record-hz must be at least 10")
    try:
        args.setup = setup(args)
    except ValueError as exc:  # the task, its funnels or the scene refused these arguments
        ap.error(str(exc))
    return args


def plan_config(args, scene: SceneConfig) -> PlanConfig:
    """The planner's settings for this run: ``--margin`` and what the team can do (its masses, the
    compiled-funnel PPC leader's force, the followers' damping; :func:`coopenv.team.team_limits`)."""
    leader = default_leader_config(False)
    damping = FollowerConfig().damping
    linear_damping = float(damping[0]) if isinstance(damping, tuple) else float(damping)
    return PlanConfig(margin=args.margin, team=team_limits(scene, leader.max_force, linear_damping))


def setup(args):
    """Task, funnels, configuration and the built team for these arguments (ValueError if refused)."""
    task = make_task(args.task, seed=args.seed)
    use_paper = args.funnels == "paper" or (args.funnels == "auto" and task.name == "paper")
    config = SimulationConfig(
        scene=SceneConfig(
            n_followers=args.followers, n_leaders=1, object_mass=args.mass, object_pose=(*task.start, 0.0, 0.0, 0.0),
            object_size=args.object,
        ),
        world=WorldConfig.for_rate(args.physics_hz, gui=args.gui),
        actuation=ActuationConfig(effort_scale=args.effort_scale),
    )
    plan = None if use_paper else task.plan(plan_config(args, config.scene))
    schedule = paper_funnel_schedule() if use_paper else plan.schedule
    check_payload(args.mass, args.followers, "--mass")
    outside = targets_outside_workspace(task.formula, config.scene)
    if outside:
        raise ValueError("--task: the team cannot take the object there: " + "; ".join(outside))
    followers = [AdaptiveStiffnessFollower(FollowerConfig()) for _ in range(args.followers)]
    sim = CoopSimulation(config, followers=followers)
    return task, use_paper, schedule, config, followers, sim


def record_buffers(m: int, nf: int) -> dict:
    """The trace's arrays at the record rate, ``m`` rows, for ``nf`` followers."""
    return {
        "t": np.empty(m),
        "x_od": np.empty((m, 6)),
        "e": np.zeros((m, 3)),
        "gamma": np.zeros(m),
        "target": np.zeros((m, 3)),
        "u_leader": np.zeros((m, 6)),
        "m_hat": np.zeros((m, nf)),
        "grasp_error": np.zeros(m),  # the largest grasp position error over the robots (m)
    }


def summarise(args, task, use_paper: bool, leader, rec: dict, trace: np.ndarray, reason, wall: float,
              time_step: float) -> dict:
    """summary.json of a run: the STL robustness on the physics-rate trace (None where the run
    did not cover the task's horizon), funnel violations, the followers' estimates, timing."""
    nf = rec["m_hat"].shape[1]
    times = trace[:, 0]
    signals = {"p": trace[:, 1:4], "eta": trace[:, 4:7], "v": trace[:, 7:10], "w": trace[:, 10:13]}
    covered = times[-1] - times[0] >= task.horizon - 1e-9
    robustness = task.formula.robustness(times, signals) if covered else None
    sim_seconds = float(times[-1])
    summary = {
        "task": task.name,
        "formula": task.text,
        "funnels": "paper" if use_paper else "compiled",
        "stl_robustness": robustness,
        "stl_satisfied": bool(robustness is not None and robustness > 0),
        "funnel_violations": leader.violations,
        "max_funnel_ratio": leader.max_ratio,
        "mass_estimates": [float(v) for v in rec["m_hat"][-1]],
        "object_mass": args.mass,
        "mass_share": args.mass / nf,
        "n_followers": nf,
        "n_leaders": 1,
        "object_size": list(args.object),
        "max_height_error": float(np.max(np.abs(trace[:, 2] - task.start[2]))),
        "max_grasp_error": float(np.max(rec["grasp_error"])),
        "terminated": reason,
        "sim_seconds": sim_seconds,
        "wall_seconds": wall,
        "real_time_factor": sim_seconds / wall if wall > 0 else math.inf,
        "physics_hz": 1.0 / time_step,
        "seed": args.seed,
    }
    return summary


def run(args) -> dict:
    task, use_paper, schedule, config, followers, sim = getattr(args, "setup", None) or setup(args)
    args.setup = None  # a built team runs once
    duration = float(args.duration) if args.duration is not None else task.horizon
    tracking = not use_paper and task.plan(plan_config(args, config.scene)).via_points > 0  # via-point funnels
    leader = PrescribedPerformanceLeader(schedule, default_leader_config(use_paper, tracking=tracking))
    nf = sim.n_followers
    n = int(round(duration / sim.dt))
    stride = max(1, int(round(1.0 / (args.record_hz * config.world.time_step))))
    # the object's trace at the physics rate (the STL robustness is computed on it), written by
    # the team kernel itself; the rest at the record rate
    trace = np.empty((n + 1, TRACE_SIZE))
    rec = record_buffers(n // stride + 1, nf)
    bar = tqdm(total=n, desc="ppc_leader", unit="step", unit_scale=True, mininterval=1.0, disable=None)

    def record(s):
        j = s.steps // stride
        rec["t"][j] = s.time
        rec["x_od"][j] = followers[0].set_point
        rec["m_hat"][j] = s.mass_estimates
        rec["u_leader"][j] = s.wrenches[nf]
        last = leader.last
        rec["e"][j], rec["gamma"][j] = last["e"][:3], last["gamma"][0]
        rec["target"][j] = schedule.target(s.time)
        rec["grasp_error"][j] = max(g.position_error() for g in s.scene.grasps)
        bar.update(s.steps - bar.n)
        if overlay is not None:  # the live view: task, deadline, robustness so far, paced to real time
            p = s.scene.payload.state
            monitor.update({"p": p.p, "eta": p.eta, "v": p.v[:3], "w": p.v[3:]})
            t = s.time
            overlay.update(t, p.p, schedule.target(t), schedule.deadline(t), (monitor.lower, monitor.upper), task.text)
            lag = t / args.speed - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)

    overlay = monitor = None
    if args.gui:
        overlay = TaskOverlay(sim.scene.world, task.formula, "PPC leader")
        monitor = OnlineMonitor(task.formula, stride * sim.dt)
    wall0 = time.perf_counter()
    result = sim.rollout(n, leader=leader, record=record, record_every=stride, trace=trace)
    wall = time.perf_counter() - wall0
    reason, steps_done = result.reason, result.steps
    if reason is None and steps_done % stride == 0:
        u_final = leader.act(sim.observation(nf))  # the leader's command at the final state
        record(sim)
        rec["u_leader"][steps_done // stride] = u_final
    bar.update(n - bar.n)
    bar.close()
    sim.close()
    trace = trace[: steps_done + 1]
    rows = steps_done // stride + 1
    for key in rec:
        rec[key] = rec[key][:rows]
    rec["p_o"], rec["eta_o"], rec["v_o"] = trace[::stride, 1:4], trace[::stride, 4:7], trace[::stride, 7:13]
    summary = summarise(args, task, use_paper, leader, rec, trace, reason, wall, config.world.time_step)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "trace.npz", **rec)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if not args.no_plots:
        plot(rec, summary, out)
    return summary


def plot(rec, summary, out: Path) -> None:
    require("matplotlib", purpose="the figures (--no-plots skips them)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = rec["t"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, "xyz")):
        ax.plot(t, rec["e"][:, i], label=f"$e_{name}$")
        ax.plot(t, rec["gamma"], "k--", lw=0.8, label=r"$\pm\gamma$")
        ax.plot(t, -rec["gamma"], "k--", lw=0.8)
        ax.set_ylabel(f"$e_{name}$ [m]")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Position errors inside their funnels (Fig. 3a)")
    fig.tight_layout()
    fig.savefig(out / "funnels.png", dpi=110)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, name in enumerate("xyz"):
        a1.plot(t, rec["u_leader"][:, i], label=f"$f_{name}$")
        a2.plot(t, rec["u_leader"][:, 3 + i], label=f"$m_{name}$")
    a1.set_ylabel("force [N]")
    a2.set_ylabel("moment [N m]")
    a2.set_xlabel("t [s]")
    a1.legend(loc="upper right")
    a2.legend(loc="upper right")
    fig.suptitle("Leader input $u_l$ (Fig. 3b)")
    fig.tight_layout()
    fig.savefig(out / "leader_input.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    for i, name in enumerate("xyz"):
        (line,) = ax.plot(t, rec["p_o"][:, i], label=f"$p_{{o,{name}}}$")
        ax.plot(t, rec["x_od"][:, i], ":", color=line.get_color(), label=f"moving average ({name})")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position [m]")
    ax.legend(ncol=3, fontsize=8)
    ax.set_title("Object position and its moving average $x_{o_d}$ (Fig. 3c)")
    fig.tight_layout()
    fig.savefig(out / "object_position.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for i in range(rec["m_hat"].shape[1]):
        ax.plot(t, rec["m_hat"][:, i], label=f"follower {i}")
    ax.axhline(summary["mass_share"], color="k", ls="--", lw=0.8, label="$m_o / N_f$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\hat m_o$ [kg]")
    ax.legend()
    ax.set_title("Estimated object mass, eq. (13) (Fig. 4)")
    fig.tight_layout()
    fig.savefig(out / "mass_estimate.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    args = parse_args(argv)
    summary = run(args)
    keys = (
        "stl_robustness",
        "stl_satisfied",
        "funnel_violations",
        "max_funnel_ratio",
        "mass_estimates",
        "terminated",
        "sim_seconds",
        "wall_seconds",
        "real_time_factor",
    )
    print(json.dumps({k: summary[k] for k in keys}, indent=2))
    print(f"real-time factor: {summary['real_time_factor']:.1f}x; outputs in {args.out}")
    return 0 if summary["terminated"] is None else 1


if __name__ == "__main__":
    sys.exit(main())

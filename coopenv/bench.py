"""Speed figures of every layer, one registry and one command.

    python -m coopenv.bench            # a table
    python -m coopenv.bench --json     # one JSON object
    python -m coopenv.bench --only closed_loop_step_us raw_step_us
    python -m coopenv.bench --solver-table   # solver iterations vs step cost and grasp accuracy

Each figure is the best of a few repeats on one core (the minimum is the least disturbed by other
load). Keys marked optional (the rtamt oracle; training throughput, which needs stable-baselines3
the [train] extra) run only when named with ``--only``.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import sys
import time

import numpy as np

from .lab.speed import BENCHES, _hold_scene, _raw_step_once, bench

# ------------------------------------------------------------------------------ simulation






@bench("actuation_step_us", "us", "read state + actuate 3 robots one by one (Actuator) + stepSimulation")
def actuation_step_us() -> float:
    scene, acts, wrenches = _hold_scene()
    n = 500

    def once():
        t = time.perf_counter()
        for _ in range(n):
            scene.update()
            for a, w in zip(acts, wrenches):
                a.apply(w)
            scene.world.step()
        return (time.perf_counter() - t) / n * 1e6

    try:
        return min(once() for _ in range(5))
    finally:
        scene.close()


def _paper_team(physics_hz: int = 240):
    from .control import AdaptiveStiffnessFollower, PrescribedPerformanceLeader
    from .sim import WorldConfig
    from .stl import paper_funnel_schedule
    from .team import CoopSimulation, SimulationConfig

    followers = [AdaptiveStiffnessFollower() for _ in range(2)]
    sim = CoopSimulation(SimulationConfig(world=WorldConfig.for_rate(physics_hz)), followers=followers)
    return sim, PrescribedPerformanceLeader(paper_funnel_schedule())


@bench("closed_loop_step_us", "us", "the paper scenario's full step: followers, PPC leader, actuation, physics, checks")
def closed_loop_step_us() -> dict:
    """Measured together with raw_step_us (interleaved repeats in one run): also gives
    closed_loop_overhead = closed_loop_step_us / raw_step_us."""
    step, base = _closed_and_raw_steps(*_paper_team(), _hold_scene(), "the paper run")
    return {"closed_loop_step_us": step, "closed_loop_raw_step_us": base, "closed_loop_overhead": step / base}


def _closed_and_raw_steps(sim, leader, held, what: str, n: int = 1200, raw_n: int = 500) -> tuple[float, float]:
    """``(closed-loop step, raw step)`` in us, the best of five interleaved repeats: ``n`` steps of
    ``sim``'s closed loop under ``leader``, then ``raw_n`` raw steps of the ``held`` scene
    (:func:`~coopenv.lab.speed._hold_scene`'s triple); both closed at the end."""
    scene, acts, wrenches = held
    loop, raw = [], []
    try:
        for _ in range(5):
            t = time.perf_counter()
            result = sim.rollout(n, leader=leader)
            loop.append((time.perf_counter() - t) / n * 1e6)
            if result.reason is not None:
                raise RuntimeError(f"{what} failed: {result.reason}")
            raw.append(_raw_step_once(scene, acts, wrenches, n=raw_n))
    finally:
        sim.close()
        scene.close()
    return min(loop), min(raw)


def _paper_run_rate(duration: float, physics_hz: int) -> float:
    sim, leader = _paper_team(physics_hz)
    n = int(round(duration / sim.dt))
    try:
        t = time.perf_counter()
        result = sim.rollout(n, leader=leader)
        wall = time.perf_counter() - t
    finally:
        sim.close()
    if result.reason is not None:
        raise RuntimeError(f"the paper run at {physics_hz} Hz failed: {result.reason} after {result.steps} steps")
    return duration / wall


@bench("paper_real_time_factor", "x", "the full 350 s paper run, simulated / wall seconds (240 Hz; 120 Hz: _fast)")
def paper_real_time_factor(duration: float = 350.0) -> dict:
    """Also the fast physics mode (120 Hz) in the same run: paper_real_time_factor_fast and
    fast_physics_speedup = its ratio to the 240 Hz run."""
    default = _paper_run_rate(duration, 240)
    fast = _paper_run_rate(duration, 120)
    return {"paper_real_time_factor": default, "paper_real_time_factor_fast": fast,
            "fast_physics_speedup": fast / default}


#: the team sizes of team_size_scaling, every one around the 1 m table
SCALING_FOLLOWERS = (2, 4, 6, 8)


def _linear_fit(n_robots, values) -> tuple[float, float, float]:
    """``(slope, intercept, residual)`` of a least-squares line through ``values`` against the
    robot count; the residual is the largest deviation from the line relative to the value."""
    x, y = np.asarray(n_robots, dtype=float), np.asarray(values, dtype=float)
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept), float(np.max(np.abs(y - (slope * x + intercept)) / y))


def _env_step_us(n_followers: int = 2, size=None, steps: int = 200, repeats: int = 3) -> float:
    """One ParallelEnv step in us (20 Hz control, 240 Hz physics, zero actions: the followers' law and
    a still leader) of ``n_followers`` around ``size`` (None: the paper's slab), the best of
    ``repeats`` runs of ``steps``, the r-th from ``reset(seed=r)``."""
    from .envs import CoopManipParallelEnv

    env = CoopManipParallelEnv(n_followers=n_followers, **({} if size is None else {"object_size": size}))
    try:
        actions = {a: np.zeros(env.action_space(a).shape) for a in env.possible_agents}
        best = np.inf
        for repeat in range(repeats):
            env.reset(seed=repeat)
            t = time.perf_counter()
            for _ in range(steps):
                env.step(actions)
                if not env.agents:
                    env.reset()
            best = min(best, (time.perf_counter() - t) / steps * 1e6)
        return best
    finally:
        env.close()


@bench("team_size_scaling", "us", "closed-loop and raw physics steps, and the ParallelEnv step, at 2, 4, 6 and 8 "
       "followers around the 1 m table; per-robot costs fitted", default=False)
def team_size_scaling() -> dict:
    """For each size in :data:`SCALING_FOLLOWERS` (one leader, the 1 m table,
    :data:`coopenv.sim.objects.TABLE_SIZE`): the closed-loop physics step of the hold test's team
    (:func:`coopenv.team.capacity.hold_team`: the followers' law and PPC each step) and the raw
    ``stepSimulation`` of the same scene held still, interleaved repeats in one run, their ratio
    (``team_N_overhead``), and the ParallelEnv step. The per-robot marginal costs are the slopes of
    lines fitted through them against the robot count (``*_per_robot_us``, with the intercept and
    the largest relative residual)."""
    from .sim import SceneConfig
    from .sim.objects import TABLE_SIZE
    from .team.capacity import hold_team

    out: dict = {}
    loop_us, raw_us, env_us = [], [], []
    for nf in SCALING_FOLLOWERS:
        step, base = _closed_and_raw_steps(*hold_team(nf, 0.05, 60.0, object_size=TABLE_SIZE),
                                           _hold_scene(SceneConfig(n_followers=nf, object_size=TABLE_SIZE)),
                                           f"the hold of {nf} followers", n=600, raw_n=300)
        loop_us.append(step)
        raw_us.append(base)
        env_us.append(_env_step_us(nf, TABLE_SIZE))
        out.update({f"team_{nf}_closed_loop_step_us": loop_us[-1], f"team_{nf}_raw_step_us": raw_us[-1],
                    f"team_{nf}_overhead": loop_us[-1] / raw_us[-1], f"team_{nf}_env_step_us": env_us[-1]})
    robots = [nf + 1 for nf in SCALING_FOLLOWERS]
    for name, values in (("closed_loop", loop_us), ("raw", raw_us), ("env", env_us)):
        slope, intercept, residual = _linear_fit(robots, values)
        out.update({f"team_{name}_per_robot_us": slope, f"team_{name}_intercept_us": intercept,
                    f"team_{name}_fit_residual": residual})
    smallest, largest = SCALING_FOLLOWERS[0], SCALING_FOLLOWERS[-1]
    out["team_size_scaling"] = out[f"team_{largest}_overhead"] / out[f"team_{smallest}_overhead"]
    return out


@bench("planner_coverage", "fraction", "random witnessed formulas (held-out seeds 10000-10039) the compiler "
       "accepts, and the accepted PPC satisfies on the closed loop; refusals by reason", default=False)
def planner_coverage(formulas: int = 40) -> dict:
    """:mod:`coopenv.lab.coverage` on ``formulas`` held-out seeds, one process: the accepted
    fraction (the key), PPC's satisfaction of the accepted, and the count refused for each reason."""
    from .lab.coverage import run_coverage, summarise
    from .stl.planning import REFUSAL_REASONS

    summary = summarise(run_coverage(list(range(10_000, 10_000 + formulas))))
    out = {"planner_coverage": summary["accepted_rate"],
           "planner_coverage_satisfied_rate": summary.get("satisfied_rate", float("nan"))}
    for reason in (*(r for r, _ in REFUSAL_REASONS), "other"):
        out[f"planner_coverage_refused_{reason}"] = float(summary["refused_by_reason"].get(reason, 0))
    return out


# ------------------------------------------------------------------------------ environments


@bench("parallel_env_steps_per_s", "1/s", "ParallelEnv env steps/s (20 Hz control, 240 Hz physics, zero actions)")
def parallel_env_steps_per_s(steps: int = 600) -> float:
    return 1e6 / _env_step_us(steps=steps, repeats=1)


@bench("sb3_training_efficiency", "x", "PPO env steps/s (reach config, 2 workers) / 2 x single-env steps/s; "
       "needs the [train] extra", default=False)
def sb3_training_efficiency() -> dict:
    """:mod:`coopenv.lab.throughput` (``coopenv throughput``): both samplers (the worker pool, and
    SB3's SubprocVecEnv as _subproc)."""
    from .extras import require

    require("stable_baselines3", "yaml", purpose="sb3_training_efficiency")
    from .lab.throughput import training_efficiency

    return training_efficiency()


# ------------------------------------------------------------------------------ STL
def _stl_imports():
    from .stl import OnlineMonitor, parse
    from .stl.tasks import PAPER_FORMULA

    return OnlineMonitor, parse, PAPER_FORMULA


STL_RATE = 240.0
STL_DURATION = 350.0


def _trace():
    times = np.arange(0.0, STL_DURATION + 0.5 / STL_RATE, 1.0 / STL_RATE)
    p = np.zeros((times.shape[0], 3))
    p[:, 0] = np.sin(times / 30.0)
    p[:, 1] = np.cos(times / 45.0)
    p[:, 2] = 0.4
    return times, p


@bench("stl_offline_ms", "ms", "paper formula robustness on a 350 s x 240 Hz trace (84001 samples)")
def stl_offline_ms(repeats: int = 5) -> float:
    OnlineMonitor, parse, PAPER_FORMULA = _stl_imports()
    f = parse(PAPER_FORMULA)
    times, p = _trace()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        f.robustness(times, {"p": p})
        best = min(best, time.perf_counter() - t)
    return best * 1e3


@bench("stl_online_us", "us", "online monitor, per sample, paper formula at 240 Hz")
def stl_online_us(repeats: int = 3) -> float:
    OnlineMonitor, parse, PAPER_FORMULA = _stl_imports()
    f = parse(PAPER_FORMULA)
    times, p = _trace()
    samples = [{"p": row} for row in p]
    best = np.inf
    for _ in range(repeats):
        mon = OnlineMonitor(f, 1.0 / STL_RATE)
        t = time.perf_counter()
        for s in samples:
            mon.update(s)
        best = min(best, (time.perf_counter() - t) / len(samples))
    return best * 1e6


@bench("rtamt_offline_ms", "ms", "rtamt (the test oracle) on the same trace; optional: --only", default=False)
def rtamt_offline_ms() -> float:
    import rtamt

    _, parse, PAPER_FORMULA = _stl_imports()
    times, p = _trace()
    spec = rtamt.StlDiscreteTimeSpecification()
    for name in ("x", "y", "z"):
        spec.declare_var(name, "float")
    # rtamt needs interval bounds that are exact multiples of its sampling period: give it
    # sample indices (period 1) and the bounds in samples.
    spec.set_sampling_period(1, "s", 0.1)
    text = re.sub(
        r"([FG])\[([^,\]]+),([^\]]+)\]",
        lambda m: (
            f"{'eventually' if m.group(1) == 'F' else 'always'}"
            f"[{round(float(m.group(2)) * STL_RATE)},{round(float(m.group(3)) * STL_RATE)}]"
        ),
        PAPER_FORMULA,
    )

    def ball(m):
        c = [float(v) for v in m.group(1).split(",")]
        return f"(sqrt((x - {c[0]})*(x - {c[0]}) + (y - {c[1]})*(y - {c[1]}) + (z - {c[2]})*(z - {c[2]}))"

    text = re.sub(r"\(norm\(p - \[([^\]]+)\]\)", ball, text).replace("&", "and")
    spec.spec = text
    spec.parse()
    data = {"time": list(range(times.shape[0])), "x": p[:, 0].tolist(), "y": p[:, 1].tolist(), "z": p[:, 2].tolist()}
    t = time.perf_counter()
    out = spec.evaluate(data)
    elapsed = time.perf_counter() - t
    ours = parse(PAPER_FORMULA).robustness(times, {"p": p})
    if abs(out[0][1] - ours) > 1e-6:
        raise AssertionError(f"rtamt {out[0][1]} != coopenv {ours}")
    return elapsed * 1e3


# ------------------------------------------------------------------------------ solver iterations
def solver_table(iterations=(50, 20, 10, 5), seconds: float = 70.0) -> list[dict]:
    """For each solver iteration count: raw step cost and the largest grasp error over the
    first ``seconds`` of the paper run (followers + PPC leader)."""
    import pybullet as pb

    from .control import AdaptiveStiffnessFollower, PrescribedPerformanceLeader
    from .sim import WorldConfig
    from .stl import paper_funnel_schedule
    from .team import CoopSimulation, SimulationConfig, TerminationConfig

    rows = []
    for it in iterations:
        cfg = SimulationConfig(
            world=WorldConfig(solver_iterations=it), termination=TerminationConfig(grasp_tolerance=1.0)
        )
        sim = CoopSimulation(cfg, followers=[AdaptiveStiffnessFollower() for _ in range(2)])
        leader = PrescribedPerformanceLeader(paper_funnel_schedule())
        worst = [0.0]

        def grasp_error(s, worst=worst):
            worst[0] = max(worst[0], max(g.position_error() for g in s.scene.grasps))

        n = int(round(seconds / sim.dt))
        result = sim.rollout(n, leader=leader, record=grasp_error, record_every=12)
        cid = sim.scene.world.client_id
        t = time.perf_counter()
        for _ in range(500):
            pb.stepSimulation(physicsClientId=cid)
        raw = (time.perf_counter() - t) / 500 * 1e6
        rows.append(
            {
                "solver_iterations": it,
                "raw_step_us": raw,
                "max_grasp_error_mm": worst[0] * 1e3,
                "terminated": result.reason,
                "violations": leader.violations,
            }
        )
        sim.close()
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m coopenv.bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--only", nargs="+", metavar="KEY", choices=sorted(BENCHES), help="measure these keys only")
    parser.add_argument("--solver-table", action="store_true", help="solver iterations vs raw step and grasp error")
    args = parser.parse_args(argv)
    if args.solver_table:
        rows = solver_table()
        if args.json:
            print(json.dumps(rows))
        else:
            print(f"{'iterations':>10} {'raw step (us)':>14} {'max grasp error (mm)':>21} {'terminated':>12}")
            for r in rows:
                print(
                    f"{r['solver_iterations']:>10} {r['raw_step_us']:>14.1f} "
                    f"{r['max_grasp_error_mm']:>21.2f} {str(r['terminated']):>12}"
                )
        return 0
    keys = args.only or [k for k, v in BENCHES.items() if v[3]]
    results = {}
    for key in keys:
        unit, description, fn, _ = BENCHES[key]
        value = fn()
        values = value if isinstance(value, dict) else {key: value}
        for k, v in values.items():
            results[k] = round(float(v), 3)
            if not args.json:
                print(
                    f"{k:28s} {results[k]:>12.3f} {unit if k == key else '':6s} {description if k == key else ''}",
                    flush=True,
                )
    if args.json:
        results["python"] = platform.python_version()
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())

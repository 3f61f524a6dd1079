"""Evaluate an RLlib multi-agent run on held-out task seeds, beside the paper's controllers.

    python train/evaluate_multiagent.py --run runs/ma_followers --episodes 50

Reads the run's run.json (task, team, roles, env config) and its final checkpoint (``--best``:
the one its validation kept, ``--checkpoint``: any other), and runs each held-out seed twice
through the same ParallelEnv: with the learned roles, and with the paper's controllers in their
place. The table is the single-agent benchmark's (satisfaction with its
Wilson interval, robustness, funnel violations, effort: every agent's force-part action norm,
averaged; ``leader_force``: the leader agents' alone, a fraction of their force limit, from
``leader_start_delay`` on; ``handover_force_N``: the leader agents' force in newtons over the
last ``leader_role.handover_seconds`` (2 s unless the run set it) before the horizon, what the
followers must take up when the leader lets go; failures); for learned followers it adds
what the paper asks of them:

* ``release_speed`` / ``release_drift_m``: after the task's horizon the leader lets go (zero
  wrench) and the followers alone hold the object for 20 s: its speed at the end and how far it
  moved (Theorem 1: it comes to rest); ``release_tilt_deg``: the object's tilt |(roll, pitch)|
  when the leader let go (PPC hands it over level), ``release_turn_deg`` how far it had turned
  in yaw from its start (|Delta psi|), ``release_spin_deg_s`` its angular speed then and
  ``release_base_speed`` the fastest robot base's planar speed then (m/s): the motion the team
  still has when the followers are left alone with it;
* ``load_share``: each follower's vertical force over its share of the weight (m_o g / N_f),
  averaged over the last 5 s of the task (the paper's followers carry ~1 each: the weight is
  theirs); ``load_share`` is the followers' mean, ``load_share_min`` / ``_max`` the extremes over
  followers and episodes (per-episode values in results.json);
* ``internal_force_N``: the internal wrench's force (the part of the grasp wrenches that cancels
  in the object's net wrench, :func:`coopenv.spatial.internal_wrenches`), all robots stacked,
  averaged over the task: how hard the team squeezes the object.

Writes results.json and results.csv into --out (default the run's folder, eval/).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from coopenv.cli import box_size, nonnegative_float, nonnegative_int, positive_int
from coopenv.envs.config import ROLES
from coopenv.envs.info import termination_reason
from coopenv.extras import require
from coopenv.spatial import wrap_angle

from .common import map_episodes, report_table
from .metrics import finite_mean
from .metrics import summarise as summarise_rows
from .rllib_policies import load_policies

RELEASE_SECONDS = 20.0


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a train_multiagent.py output folder (run.json, checkpoints/)")
    ap.add_argument("--checkpoint", default=None, help="checkpoint folder (default the run's final one)")
    ap.add_argument("--best", action="store_true",
                    help="the run's checkpoints/best: the checkpoint its validation kept (train_multiagent.py "
                         "--validate-episodes), chosen on training seeds")
    ap.add_argument("--episodes", type=positive_int, default=50)
    ap.add_argument("--seed-start", type=nonnegative_int, default=10_000, help="first held-out task seed")
    ap.add_argument("--n-followers", type=positive_int, default=None,
                    help="evaluate with this many followers (default the run's; a follower's observation does "
                         "not depend on the team size, so a follower policy runs on any)")
    ap.add_argument("--object", type=box_size, default=None, metavar="LxWxH",
                    help="the carried box in m (default the run's; a larger team needs a larger one, e.g. "
                         "1.5x0.5x0.02 for four followers, coopenv.sim.objects)")
    ap.add_argument("--env", type=env_setting, action="append", default=[], metavar="KEY=VALUE",
                    help="an env config field over the run's (repeatable), e.g. leader_force_limit=16")
    ap.add_argument("--no-baseline", action="store_true", help="leave the paper's controllers' row out")
    ap.add_argument("--learned", nargs="+", choices=ROLES, default=None, metavar="ROLE",
                    help="the checkpoint's roles that act (default all it holds); the rest of the team are the "
                         "paper's controllers as agents at the control rate (the run's env, no law inside)")
    ap.add_argument("--curve", action="store_true",
                    help="a learning curve: every checkpoints/iter_N of the run on the held-out seeds, "
                         "against env steps and wall minutes (curve.json in --out)")
    ap.add_argument("--every", type=positive_int, default=1,
                    help="--curve: every this many saved checkpoints (the last one always)")
    ap.add_argument("--leader-quiet", type=nonnegative_float, default=None, metavar="SECONDS",
                    help="a diagnostic: zero the learned leader's actions over the last SECONDS before the horizon "
                         "(after a 1 s ramp down), to see what the release leaves when no force is handed over")
    ap.add_argument("--leader-forces-only", action="store_true",
                    help="a diagnostic: zero the learned leader's moment actions (it acts with its force alone), to "
                         "see how much of the team's motion at the handover its moments cause")
    ap.add_argument("--jobs", type=positive_int, default=1, help="episodes run in parallel processes (default 1)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    run = Path(args.run)
    if not (run / "run.json").is_file():
        ap.error(f"--run: no run.json in {run}")
    args.meta = json.loads((run / "run.json").read_text())
    args.env = dict(args.env)
    if args.best and args.checkpoint:
        ap.error("--best and --checkpoint: give one")
    if args.best and "best" not in args.meta:
        ap.error(f"--best: {run} was trained without validation (no 'best' in its run.json)")
    default = run / "checkpoints" / ("best" if args.best else "final")
    args.checkpoint = Path(args.checkpoint) if args.checkpoint else default
    if not args.checkpoint.is_dir():
        ap.error(f"--checkpoint: no checkpoint folder {args.checkpoint}")
    return args


def _learned_policies(learned: dict, leader_wrapper, episode, leader_quiet, leader_forces_only) -> dict:
    """``learned`` with the learned leader's policy wrapped as :func:`run_episode` asks: fed the
    features it was trained on (``leader_wrapper``), its moments zeroed (``leader_forces_only``), its
    actions ramped to zero before the horizon (``leader_quiet``)."""
    learned = dict(learned)
    if "leader" not in learned:
        return learned
    sim = episode.sim
    if leader_wrapper is not None:
        from coopenv.envs.wrappers import LeaderFeatures

        features, predict = LeaderFeatures.CHOICES[leader_wrapper].features, learned["leader"]
        learned["leader"] = lambda o: predict(features(o))
    if leader_forces_only:
        act_full = learned["leader"]

        def forces_only(o):  # the moment entries zeroed; a force-only leader's 3 are left as they are
            action = np.asarray(act_full(o))
            return np.concatenate([action[:3], np.zeros(action.size - 3)])

        learned["leader"] = forces_only
    if leader_quiet is not None:
        quiet_from, act = episode.task.horizon - leader_quiet, learned["leader"]
        learned["leader"] = lambda o: np.asarray(act(o)) * min(max(quiet_from - sim.time, 0.0), 1.0)
    return learned


class _EpisodeTally:
    """What :func:`run_episode` measures along one episode: efforts and the leader's force while
    the task runs, funnel ratios, squeeze and the load share, and the team's state when the leader
    lets go (the release's start)."""

    LAST_SECONDS = 5.0  # the load share is averaged over the task's last seconds

    def __init__(self, penv):
        self.penv, self.ep = penv, penv.episode
        self.sim = self.ep.sim
        self.leaders = [a for a in penv.possible_agents if a.startswith("leader")]
        self.ratios, self.shares, self.efforts, self.squeeze, self.leader_force, self.handover = [], [], [], [], [], []
        self.task_info, self.p_release, self.info = None, None, {}
        self.cost = 0.0  # the sum of info["cost"] over the episode (release included)
        self.yaw_start = float(self.sim.scene.payload.state.eta[2])

    def before_step(self, actions: dict, idle: bool) -> None:
        sim, ep = self.sim, self.ep
        if idle and self.p_release is None:
            state = sim.scene.payload.state
            self.p_release = state.p.copy()
            self.tilt_release = math.degrees(math.hypot(*state.eta[:2]))
            self.spin_release = math.degrees(self.info.get("object_spin", math.nan))  # the last task step's
            self.turn = float(wrap_angle(state.eta[2] - self.yaw_start))
            self.base_speed_release = max(float(np.linalg.norm(a.robot.state.qd[:2])) for a in sim.actuators)
        if idle:
            return
        force = {a: np.linalg.norm(np.clip(actions[a], -1, 1)[:3]) for a in self.penv.agents}
        self.efforts.append(np.mean(list(force.values())))
        if self.leaders and sim.time >= ep.config.leader_start_delay:  # a leader agent's force over its limit
            self.leader_force.append(np.mean([force[a] for a in self.leaders]))
            if ep.in_final_seconds(ep.config.leader_role.handover_seconds):
                self.handover.append(np.mean([force[a] for a in self.leaders]) * ep.config.leader_force_limit)

    def after_step(self, info: dict, idle: bool) -> None:
        self.info = info
        self.cost += float(info["cost"])
        if idle:
            return
        self.task_info = info
        sim, ep, t = self.sim, self.ep, self.sim.time
        if ep.schedule is not None:
            err = np.abs(sim.scene.payload.state.p - ep.schedule.target(t))
            gamma = ep.schedule.gamma(t)
            self.ratios.append(float(err.max() / gamma) if gamma > 0 else 0.0)
        if sim.n_followers and "internal_force_N" in info:
            self.squeeze.append(info["internal_force_N"])
            if t > ep.task.horizon - self.LAST_SECONDS:
                self.shares.append(info["load_share"])

    def row(self, seed: int, wall: float) -> dict:
        nf, task_info = self.sim.n_followers, self.task_info
        failed = termination_reason(task_info) is not None
        rho = min(float(task_info["robustness"]), 0.0) if failed else float(task_info["robustness"])
        share = np.mean(self.shares, axis=0) if self.shares else np.full(nf, math.nan)
        row = {
            "seed": seed, "robustness": rho,
            "satisfied": bool(task_info["robustness_final"] and not failed and rho > 0),
            "termination": termination_reason(task_info),
            "violation_rate": float(np.mean(np.array(self.ratios) >= 1.0)),
            "effort": float(np.mean(self.efforts)), "wall_seconds": wall, "episode_cost": self.cost,
            "leader_force": float(np.mean(self.leader_force)) if self.leader_force else math.nan,
            "handover_force_N": float(np.mean(self.handover)) if self.handover else math.nan,
            "load_share": float(np.sum(share) / nf) if nf else math.nan,
            "load_share_per_follower": share.tolist(),
            "internal_force_N": float(np.mean(self.squeeze)) if self.squeeze else math.nan,
        }
        if nf and not failed and self.p_release is not None:
            ps = self.sim.scene.payload.state
            row.update(release_speed=float(np.linalg.norm(ps.v[:3])), release_tilt_deg=self.tilt_release,
                       release_turn_deg=abs(math.degrees(self.turn)), release_spin_deg_s=self.spin_release,
                       release_base_speed=self.base_speed_release,
                       release_drift_m=float(np.linalg.norm(ps.p - self.p_release)),
                       release_failure=termination_reason(self.info))
        return row


def run_episode(env_config: dict, seed: int, learned: dict | None, leader_quiet: float | None = None,
                leader_forces_only: bool = False) -> dict:
    """One held-out episode; ``learned`` maps roles to policies (None: the paper's controllers).
    The env runs on past the task's horizon in a release phase of RELEASE_SECONDS (the leader
    idle), the one the role sets train with (:class:`coopenv.envs.ReleaseConfig`).

    ``leader_quiet`` (a diagnostic, None: off): the last this many seconds before the horizon a
    learned leader's actions are zeroed, after a 1 s linear ramp down: what the release leaves
    when the leader hands the object over with no force held. ``leader_forces_only`` (a
    diagnostic): a learned leader's moment actions are zeroed, it acts with its force alone."""
    import coopenv
    from coopenv.envs import baseline_policies

    config = {**env_config, "release": {"probability": 1.0, "seconds": (RELEASE_SECONDS, RELEASE_SECONDS)}}
    learned = dict(learned or {})
    if "leader" not in learned:  # the paper's leader acts with its wrench (22), whatever a learned one had
        config.pop("leader_action", None)
    leader_wrapper = config.pop("leader_wrapper", None)  # the features a learned leader was trained on
    penv = coopenv.parallel_env(task_seed=seed, **config)
    try:  # the PPC leader is made at reset when it runs inside, else by baseline_policies
        obs, _ = penv.reset(seed=seed)
        base = baseline_policies(penv)
    except ValueError as err:  # the planner refuses the task for this team: no PPC leader, no episode
        episode = getattr(penv, "_episode", None)
        if episode is None or not episode.schedule_error:
            raise
        penv.close()
        return {"seed": seed, "no_baseline": str(err)}
    # a role's policy that needs the episode (a benchmark factory) is made from it now
    learned = {r: (p.for_episode(penv) if hasattr(p, "for_episode") else p) for r, p in learned.items()}
    learned = _learned_policies(learned, leader_wrapper, penv.episode, leader_quiet, leader_forces_only)
    policy = {a: (learned[a.split("_")[0]] if a.split("_")[0] in learned else base[a]) for a in penv.possible_agents}
    tally = _EpisodeTally(penv)
    t0 = time.perf_counter()
    while penv.agents:
        idle = penv.episode.leader_idle
        actions = {a: policy[a](obs[a]) for a in penv.agents}
        tally.before_step(actions, idle)
        obs, _, _, _, infos = penv.step(actions)
        tally.after_step(infos[penv.possible_agents[0]], idle)
    row = tally.row(seed, time.perf_counter() - t0)
    penv.close()
    return row


_POLICIES: dict = {}  # a worker's loaded checkpoints, by path


def _run_request(request: tuple) -> dict:
    env_config, seed, checkpoint, leader_quiet, leader_forces_only, roles = request
    policies = None
    if checkpoint is not None:
        if str(checkpoint) not in _POLICIES:
            _POLICIES[str(checkpoint)] = load_policies(checkpoint)
        policies = {r: p for r, p in _POLICIES[str(checkpoint)].items() if roles is None or r in roles}
    return run_episode(env_config, seed, policies, leader_quiet, leader_forces_only)


def run_episodes(env_config: dict, seeds, checkpoint, jobs: int = 1, leader_quiet: float | None = None,
                 leader_forces_only: bool = False, start_method: str = "fork", roles=None) -> list[dict]:
    """:func:`run_episode` on each seed with the checkpoint's policies (None: the paper's
    controllers), in order; ``roles`` (None: all) the checkpoint's roles that act, the rest of the
    team the paper's controllers as agents; ``jobs > 1`` in that many processes
    (``start_method``, see :func:`coopenv.lab.common.map_episodes`), each loading it once."""
    roles = None if roles is None else tuple(roles)
    return map_episodes(_run_request, [(env_config, int(s), checkpoint, leader_quiet, leader_forces_only, roles)
                                       for s in seeds], jobs, start_method)


# The follower targets of the multi-agent record, docs/experiments (beside the PPC leader and in the learned team): each
# follower's load share within this range, and 20 s after the leader let go the object slower than
# RELEASE_SPEED_MAX (m/s) and within RELEASE_DRIFT_MAX (m) of where it was let go (Theorem 1).
LOAD_SHARE_RANGE = (0.8, 1.2)
RELEASE_SPEED_MAX = 0.01
RELEASE_DRIFT_MAX = 0.05


def meets_targets(episode: dict, followers_learn: bool) -> bool:
    """Whether one :func:`run_episode` row meets its role set's targets: the task satisfied and,
    where the followers learn, every follower's load share in LOAD_SHARE_RANGE and the object at
    rest after the release (RELEASE_SPEED_MAX, RELEASE_DRIFT_MAX). A task the planner refused for the
    team (``no_baseline``) meets nothing."""
    if not episode.get("satisfied", False):
        return False
    if not followers_learn:
        return True
    low, high = LOAD_SHARE_RANGE
    shares = episode["load_share_per_follower"]
    return (bool(shares) and all(low <= s <= high for s in shares)
            and episode.get("release_speed", math.inf) < RELEASE_SPEED_MAX
            and episode.get("release_drift_m", math.inf) < RELEASE_DRIFT_MAX)


def validation_score(episodes: list[dict], roles) -> dict:
    """A checkpoint's score on validation episodes, the order in which train_multiagent.py keeps
    its best: ``passed`` (episodes meeting every target of the role set, :func:`meets_targets`),
    then ``robustness_mean``; with ``satisfied`` and ``episodes`` for the record."""
    if not episodes:
        raise ValueError("validation_score: no episodes")
    followers_learn = "follower" in roles
    score = {"passed": int(sum(meets_targets(e, followers_learn) for e in episodes)),
             "satisfied": int(sum(e["satisfied"] for e in episodes)), "episodes": len(episodes),
             "robustness_mean": float(np.mean([e["robustness"] for e in episodes]))}
    if followers_learn:  # the follower metrics' curve (means as summarise's; NaN where no episode has one)
        shares = [s for e in episodes for s in e["load_share_per_follower"]]
        score["followers"] = {"load_share_min": float(min(shares, default=math.nan)),
                              "load_share_max": float(max(shares, default=math.nan)),
                              **{k: finite_mean(episodes, k) for k in ("internal_force_N", "release_speed",
                                                                       "release_drift_m")}}
    return score


def summarise(name: str, eps: list[dict]) -> dict:
    """One row of the table: the benchmark's summary (:func:`coopenv.lab.metrics.summarise`) under this
    table's names, and the load share's extremes over followers and episodes."""
    summary = summarise_rows(eps)
    refused = sum("no_baseline" in e for e in eps)
    eps = [e for e in eps if "no_baseline" not in e] or [{"load_share_per_follower": []}]

    def mean(key):
        return summary.get(f"{key}_mean", math.nan)

    return {
        "controllers": name, "episodes": summary["episodes"],
        "satisfaction_rate": summary.get("satisfaction_rate", math.nan),
        "satisfaction_ci95": summary.get("satisfaction_ci95", (math.nan, math.nan)),
        "robustness_mean": summary.get("robustness_mean", math.nan),
        "robustness_min": summary.get("robustness_min", math.nan), "violation_rate": mean("violation_rate"),
        "effort": summary.get("effort_mean", math.nan), "leader_force": mean("leader_force"),
        "handover_force_N": mean("handover_force_N"), "failures": summary.get("failures", 0),
        "load_share": mean("load_share"),
        "load_share_min": float(np.nanmin([min(e["load_share_per_follower"], default=math.nan) for e in eps])),
        "load_share_max": float(np.nanmax([max(e["load_share_per_follower"], default=math.nan) for e in eps])),
        **{key: mean(key) for key in ("internal_force_N", "release_speed", "release_drift_m", "release_tilt_deg",
                                      "release_turn_deg", "release_spin_deg_s", "release_base_speed")},
        "release_failures": int(sum(e.get("release_failure") is not None for e in eps)),
        "no_baseline": refused,
        "wall_seconds_per_episode": mean("wall_seconds"),
    }


def episode_env_config(run_env_config: dict, n_followers: int | None = None, object_size=None) -> dict:
    """A run's env config for evaluation episodes: its fixed training task seed dropped (each
    episode sets its own), the team size and the carried box replaced where given."""
    env_config = {k: v for k, v in run_env_config.items() if k != "task_seed"}
    if n_followers is not None:
        env_config["n_followers"] = n_followers
    if object_size is not None:
        env_config["object_size"] = tuple(object_size)
    return env_config


def saved_checkpoints(run: Path) -> list[tuple[int, Path]]:
    """``[(iteration, checkpoints/iter_N)]`` a run saved, in the order of their iterations."""
    saved = [(int(d.name.split("_")[1]), d) for d in (Path(run) / "checkpoints").glob("iter_*")]
    return sorted(saved, key=lambda pair: pair[0])


def _env_config(args) -> dict:
    return {**episode_env_config(args.meta["env_config"], args.n_followers, args.object), **args.env}


def env_setting(text: str) -> tuple[str, object]:
    """``--env KEY=VALUE``: an env config field and its value, read as JSON where it parses (numbers,
    booleans, lists), else as the text."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def learning_curve(args) -> dict:
    """Each saved iteration's checkpoint on the held-out seeds: satisfaction and the follower
    metrics against the env steps and wall minutes the run's run.json logged for it."""
    meta, run = args.meta, Path(args.run)
    env_config = _env_config(args)
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    logged = {row["iteration"]: row for row in meta["iterations"]}
    points = []
    saved = saved_checkpoints(run)
    for it, ckpt in [c for i, c in enumerate(saved) if i % args.every == 0 or i == len(saved) - 1]:
        row = summarise(ckpt.name, run_episodes(env_config, seeds, ckpt, args.jobs))
        row.update(iteration=it, env_steps=logged.get(it, {}).get("env_steps"),
                   wall_minutes=logged.get(it, {}).get("wall_seconds", math.nan) / 60.0)
        points.append(row)
        print(f"{ckpt.name}: env steps {row['env_steps']}, {row['wall_minutes']:.1f} min, satisfied "
              f"{row['satisfaction_rate']:.0%}, load share {row['load_share']:.2f}, internal "
              f"{row['internal_force_N']:.2f} N, release {row['release_speed']:.3g} m/s", flush=True)
    return {"run": str(run), "seeds": seeds, "env_config": env_config, "points": points}


def plot_curve(curves, path: Path, labels=None) -> list[str]:
    """Satisfaction, load share, internal force, and the speed and drift after the release,
    against env steps, for one curve (:func:`learning_curve`'s dict) or a list of them drawn
    over each other (one line a run, named by ``labels`` or the run folders). The suptitle gives
    the wall minutes at each run's last point. Returns the labels drawn."""
    require("matplotlib", purpose="the figures (--no-plots skips them)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = [curves] if isinstance(curves, dict) else list(curves)
    labels = [Path(c["run"]).name for c in curves] if labels is None else list(labels)
    if not curves or len(labels) != len(curves):
        raise ValueError(f"plot_curve: {len(curves)} curves and {len(labels)} labels")
    panels = [("satisfaction_rate", "satisfied (held-out)", None), ("load_share", "load share", (0.8, 1.2)),
              ("internal_force_N", "internal force [N]", None),
              ("release_speed", "speed after release [m/s]", (0, 0.01)),
              ("release_drift_m", "drift after release [m, log]", (1e-4, 0.05))]
    fig, axes = plt.subplots(1, len(panels), figsize=(17, 3))
    titles = []
    for curve, label in zip(curves, labels):
        pts = [p for p in curve["points"] if p["env_steps"] is not None]
        if not pts:
            raise ValueError(f"plot_curve: {label}: no point with logged env steps")
        steps = np.array([p["env_steps"] for p in pts], dtype=float)
        for ax, (key, _, _) in zip(axes, panels):
            ax.plot(steps, [p[key] for p in pts], "o-", label=label, markersize=3)
        titles.append(f"{label} {pts[-1]['wall_minutes']:.0f} min")
    for ax, (_, title, band) in zip(axes, panels):
        if band is not None:
            ax.axhspan(*band, color="tab:green", alpha=0.15)
        ax.set_xlabel("env steps")
        ax.set_title(title, fontsize=9)
    axes[0].set_ylim(-0.05, 1.05)
    axes[-1].set_yscale("log")  # from millimetres (the paper's followers) to metres (a drifting team)
    if len(curves) > 1:
        axes[0].legend(fontsize=7)
    fig.suptitle("training wall time at the last point: " + ", ".join(titles), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return labels


def plot_validation(runs, path: Path, labels) -> list[str]:
    """The validation of one or more runs (their run.json dicts, trained with
    ``--validate-episodes``), one label each: the fraction of validation episodes meeting the
    role set's targets at each validated checkpoint, against env steps and wall minutes, the
    checkpoint kept (``best``) ringed. Returns the labels drawn."""
    require("matplotlib", purpose="the figures (--no-plots skips them)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [runs] if isinstance(runs, dict) else list(runs)
    labels = list(labels)
    if not runs or len(labels) != len(runs):
        raise ValueError(f"plot_validation: {len(runs)} runs and {len(labels)} labels")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3))
    for run, label in zip(runs, labels):
        points = run.get("validation")
        if not points or "best" not in run:
            raise ValueError(f"plot_validation: {label}: no validation in its run.json")
        passed = [v["passed"] / v["episodes"] for v in points]
        best = run["best"]
        for ax, key, scale in ((axes[0], "env_steps", 1.0), (axes[1], "wall_seconds", 60.0)):
            (line,) = ax.plot([v[key] / scale for v in points], passed, "o-", markersize=3, label=label)
            ax.plot(best[key] / scale, best["passed"] / best["episodes"], "o", markersize=10, fillstyle="none",
                    color=line.get_color())
    axes[0].set_xlabel("env steps")
    axes[1].set_xlabel("wall minutes")
    for ax in axes:
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("validation episodes meeting the targets", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.suptitle("validation on training seeds at each saved checkpoint; ringed: the one kept", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return labels


def main(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out or Path(args.run) / "eval")
    out.mkdir(parents=True, exist_ok=True)
    if args.curve:
        curve = learning_curve(args)
        (out / "curve.json").write_text(json.dumps(curve, indent=2, default=str))
        plot_curve(curve, out / "curve.png")
        return 0
    env_config = _env_config(args)
    learned = load_policies(args.checkpoint)
    _POLICIES[str(args.checkpoint)] = learned  # loaded once: this process and forked workers reuse it
    if args.learned is not None and not set(args.learned) <= set(learned):
        raise SystemExit(f"--learned {args.learned}: the checkpoint holds {sorted(learned)}")
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    roles = "+".join(sorted(args.learned or learned))
    rows, episodes = [], {}
    sets = [(f"learned {roles}", args.checkpoint)] + ([] if args.no_baseline else [("paper's controllers", None)])
    for name, checkpoint in sets:
        eps = run_episodes(env_config, seeds, checkpoint, args.jobs, args.leader_quiet if checkpoint else None,
                           args.leader_forces_only and checkpoint is not None, roles=args.learned)
        episodes[name] = eps
        rows.append(summarise(name, eps))
        print(f"{name}: satisfied {rows[-1]['satisfaction_rate']:.2%} "
              f"(Wilson {rows[-1]['satisfaction_ci95'][0]:.2f}-{rows[-1]['satisfaction_ci95'][1]:.2f}), "
              f"mean robustness {rows[-1]['robustness_mean']:.4f}", flush=True)
    cols = ["controllers", "episodes", "satisfaction_rate", "robustness_mean", "robustness_min", "violation_rate",
            "effort", "leader_force", "handover_force_N", "failures", "load_share", "load_share_min",
            "load_share_max", "internal_force_N", "release_speed", "release_drift_m", "release_tilt_deg",
            "release_turn_deg", "release_spin_deg_s", "release_base_speed", "release_failures",
            "wall_seconds_per_episode"]
    report_table(rows, cols, out, width=16)
    (out / "results.json").write_text(json.dumps(
        {"run": str(args.run), "checkpoint": str(args.checkpoint), "env_config": env_config, "seeds": seeds,
         "rows": rows, "episodes": episodes}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The benchmark: named, versioned suites of held-out tasks, any policy, one results format.

    coopenv benchmark --suite reach/v1 --policy ppc --jobs 2 --out results/ppc_reach.json
    coopenv benchmark --suite reach --policy mypkg.leaders:make_leader      # any importable factory
    coopenv benchmark --suite reach --policy path/to/leader.py:make_leader  # or a file's
    coopenv benchmark --suite reach --policy runs/ppo_reach_s0              # an SB3 run folder
    coopenv benchmark --suite team-reach --policy follower=runs/team_s0     # a team suite, one SPEC a role
    coopenv benchmark --list                                                # the suites

A **suite** (:data:`SUITES`) fixes the environment and its configuration, the held-out task seeds
(from :data:`coopenv.stl.EVAL_SEED_START`, never drawn in training), the number of episodes, the
physics rate and the metrics; its id carries a version (``reach/v1``) that goes up whenever any of
those changes, so two results of one suite id are comparable. ``--episodes`` and ``--seed-start``
override the seeds; the result then says it is outside the suite (``"in_suite": false``).

A **policy SPEC** is resolved once in this process before any episode (a bad one is refused in one
line) and again in every worker:

* ``ppc``: the paper's controllers (the PPC leader of the episode's plan; on a team suite the whole
  paper team); ``ppc-ignoring-obstacles``: PPC on the plan made as if there were no obstacle (a
  negative control); ``zeros``: a leader that does nothing (the floor);
* a folder with ``model.zip`` and ``run.json``: a Stable-Baselines3 leader of ``coopenv train-leader``
  (its observation wrapper and VecNormalize statistics applied);
* a folder with ``run.json`` and an RLlib checkpoint (``coopenv train-team``): on a team suite its
  roles act (``--policy follower=RUN`` for one role), their action interface taken from the run;
* ``package.module:factory`` or ``file.py:factory``: ``factory(env)`` is called after each reset
  with the Gymnasium env and returns a callable from observation to action, the shape of
  :func:`coopenv.envs.baseline_leader` (team suites: ``--policy ROLE=...:factory``, ``factory(penv)``
  with the reset ParallelEnv, one callable for every agent of the role).

``--perturb KEY=VALUE`` (repeatable) runs every episode under a perturbation
(:class:`~coopenv.team.perturbation.PerturbationConfig`: ``slab_force=1.5``, ``obs_noise=0.002``,
``obs_delay=2``, ``mass_range=0.05:0.2``, ``slab_force_shape=impulse``, ...), recorded in the result;
``coopenv sweep`` runs one over a range of levels. Each row says why an unsatisfied episode failed
(``failure_reason``, :func:`failure_reason`).

``--jobs N`` runs the episodes in N processes; ``--address ADDR`` as tasks on a Ray cluster (``ray
start --head`` is enough), the same rows in the same order. The result is one JSON file of schema
``coopenv.benchmark/1`` (:func:`result_document`): the suite, the SPEC and what it resolved to, the
package version and commit, the physics rate, the seeds, one row per episode and a ``summary``
(:func:`summarise`). ``coopenv report`` turns result files into tables and figures.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import math
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from coopenv.cli import nonnegative_int, positive_int
from coopenv.registration import FAMILY_ENV_IDS
from coopenv.stl import EVAL_SEED_START

from .jobs import map_jobs
from .metrics import summarise
from .statistics import iqm, stratified_bootstrap, wilson  # noqa: F401  (re-exported)

__all__ = ["SCHEMA", "Suite", "SUITES", "BUILTIN_POLICIES", "PolicySpec", "parse_policy", "resolve_suite",
           "run_leader_episode", "run_suite", "summarise", "wilson", "stratified_bootstrap", "iqm",
           "result_document", "parse_perturbation", "failure_reason", "FAILURE_REASONS", "main"]

#: the results format's tag; it goes up when a field changes meaning or goes away
SCHEMA = "coopenv.benchmark/1"


@dataclass(frozen=True)
class Suite:
    """One benchmark: what a result of it fixes.

    Attributes:
        id: ``name/vN``; N goes up whenever any field below changes.
        kind: ``leader`` (a Gymnasium env, the policy leads) or ``team`` (the ParallelEnv, one policy a role).
        env_id: the Gymnasium id (leader suites) whose registered defaults the episodes run with.
        env_kwargs: keyword arguments on top of the id's (leader suites) or the ParallelEnv's
            configuration (team suites).
        seed_start, episodes: the held-out task seeds, ``seed_start`` .. ``seed_start + episodes - 1``.
        physics_hz: the physics rate every episode runs at.
        metrics: the per-episode fields its rows carry beside the common ones.
        description: what the tasks are.
    """

    id: str
    kind: str
    env_id: str | None
    env_kwargs: dict = field(default_factory=dict)
    seed_start: int = EVAL_SEED_START
    episodes: int = 100
    physics_hz: int = 240
    metrics: tuple[str, ...] = ()
    description: str = ""

    @property
    def name(self) -> str:
        return self.id.split("/")[0]

    @property
    def seeds(self) -> list[int]:
        return list(range(self.seed_start, self.seed_start + self.episodes))


_LEADER_METRICS = ("violation_rate", "reach_times")
_CONSTRAINT_METRICS = (*_LEADER_METRICS, "constraint_margin", "constraint_cost")
_FAMILY_TEXT = {
    "reach": "reach a ball and hold it (~20 s)",
    "sequence": "three waypoints with deadlines",
    "lift": "a reach that also lifts or lowers the slab 5-10 cm",
    "avoid": "a reach around a keep-out cylinder",
    "either": "one of two goals (a disjunction)",
    "until": "stay in a corridor until the goal is reached",
    "mix": "conjunctions and disjunctions of the families above",
    "patrol": "visit two balls in every window of 14-18 s (G over F)",
    "slalom": "a reach past two or three obstacles in a row",
    "narrow": "a reach through a gap narrower than PPC's tubes (no PPC baseline)",
    "dwell": "reach a ball sometime in a window, then stay (F over G)",
}
#: every suite, by id
SUITES: dict[str, Suite] = {
    f"{family}/v1": Suite(f"{family}/v1", "leader", FAMILY_ENV_IDS[family], {}, EVAL_SEED_START, 100, 240,
                          _CONSTRAINT_METRICS if family in ("avoid", "until", "mix", "slalom", "narrow")
                          else _LEADER_METRICS,
                          text)
    for family, text in _FAMILY_TEXT.items()
}
SUITES["paper/v1"] = Suite("paper/v1", "leader", FAMILY_ENV_IDS["paper"], {}, EVAL_SEED_START, 1, 240,
                           _LEADER_METRICS, "the paper's Section VI formula, 350 s, one episode")
SUITES["team-reach/v1"] = Suite(
    "team-reach/v1", "team", None,
    {"task": "reach", "n_followers": 2, "leader_start_delay": 0.6}, EVAL_SEED_START, 50, 240,
    ("load_share", "load_share_min", "load_share_max", "internal_force_N", "release_speed", "release_drift_m",
     "leader_force", "handover_force_N"),
    "the ParallelEnv on reach tasks, every robot an agent, then 20 s with the leader idle (the release)")


def resolve_suite(name: str) -> Suite:
    """The suite of ``name`` (``reach/v1``, or ``reach`` for its newest version); ValueError naming the known ones."""
    if name in SUITES:
        return SUITES[name]
    versions = sorted((s for s in SUITES.values() if s.name == name), key=lambda s: int(s.id.split("/v")[1]))
    if versions:
        return versions[-1]
    raise ValueError(f"--suite: no suite {name!r}; the suites are {sorted(SUITES)}")


# ---------------------------------------------------------------------------------------------- policies

#: the policies named by a word
BUILTIN_POLICIES = {
    "ppc": "the paper's controllers (PPC leader on the episode's plan, adaptive followers)",
    "ppc-ignoring-obstacles": "PPC on the plan made as if there were no obstacle (a negative control)",
    "zeros": "a leader whose action is zero (the floor)",
}


@dataclass(frozen=True)
class PolicySpec:
    """One ``--policy`` value: its role (None: the leader of a leader suite, or every role of a
    team suite) and what it names (``kind``: builtin, sb3, rllib or factory)."""

    text: str
    kind: str
    target: str
    role: str | None = None

    def describe(self) -> str:
        if self.kind == "builtin":
            return BUILTIN_POLICIES[self.target]
        if self.kind == "sb3":
            meta = json.loads((Path(self.target) / "run.json").read_text())
            return f"Stable-Baselines3 {meta['algo'].upper()} leader trained on {meta['env_id']} ({meta['task']})"
        if self.kind == "rllib":
            meta = json.loads((Path(self.target) / "run.json").read_text())
            return f"RLlib run, roles {meta['roles']} learned, on {meta['env_config'].get('task')}"
        return f"factory {self.target}"


def parse_policy(text: str, team: bool = False) -> PolicySpec:
    """``text`` as a :class:`PolicySpec`; ValueError in one line for one that names nothing usable
    (the factory is imported here, so a missing module or attribute is found before any episode)."""
    role = None
    if "=" in text and not text.startswith(("./", "/")):
        role, _, rest = text.partition("=")
        if not team:
            raise ValueError(f"--policy {text!r}: ROLE=SPEC is for team suites; a leader suite takes one SPEC")
        if role not in ("follower", "leader"):
            raise ValueError(f"--policy {text!r}: the role must be follower or leader, got {role!r}")
        text = rest
    if text in BUILTIN_POLICIES:
        return PolicySpec(text, "builtin", text, role)
    path = Path(text)
    if path.is_dir():
        if (path / "model.zip").is_file() and (path / "run.json").is_file():
            if team:
                raise ValueError(f"--policy {text!r}: an SB3 leader run; team suites take RLlib runs or factories")
            return PolicySpec(text, "sb3", str(path), role)
        if (path / "run.json").is_file() and "roles" in json.loads((path / "run.json").read_text()):
            if not team:
                raise ValueError(f"--policy {text!r}: an RLlib team run; score it on a team suite (team-reach)")
            return PolicySpec(text, "rllib", str(path), role)
        raise ValueError(f"--policy {text!r}: the folder holds neither an SB3 run (model.zip, run.json) "
                         "nor an RLlib run (run.json with roles)")
    if ":" in text:
        _load_factory(text)  # refused here if it does not import
        if team and role is None:
            raise ValueError(f"--policy {text!r}: on a team suite a factory plays one role: follower={text} "
                             f"or leader={text}")
        return PolicySpec(text, "factory", text, role)
    raise ValueError(f"--policy {text!r}: not one of {sorted(BUILTIN_POLICIES)}, a run folder, "
                     "or package.module:factory / file.py:factory")


_FACTORIES: dict = {}


def _load_factory(text: str):
    """The callable ``text`` (``package.module:name`` or ``path/file.py:name``) names."""
    if text in _FACTORIES:
        return _FACTORIES[text]
    module_name, _, attribute = text.rpartition(":")
    if not module_name or not attribute:
        raise ValueError(f"--policy {text!r}: expected package.module:factory or file.py:factory")
    try:
        if module_name.endswith(".py"):
            file = Path(module_name)
            if not file.is_file():
                raise ValueError(f"--policy {text!r}: no file {module_name!r}")
            spec = importlib.util.spec_from_file_location(f"_coopenv_policy_{file.stem}", file.resolve())
            module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
            spec.loader.exec_module(module)  # type: ignore[union-attr]
        else:
            module = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"--policy {text!r}: cannot import {module_name!r} ({err})") from err
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise ValueError(f"--policy {text!r}: {module_name!r} has no callable {attribute!r}")
    _FACTORIES[text] = factory
    return factory


_SB3: dict = {}  # run folder -> predict, per process


def _leader_policy(spec: PolicySpec, env):
    """``policy(obs) -> action`` of ``spec`` for the episode ``env`` has just been reset to."""
    from coopenv.envs import baseline_leader

    if spec.kind == "builtin":
        if spec.target == "ppc":
            return baseline_leader(env)
        if spec.target == "ppc-ignoring-obstacles":
            episode = env.unwrapped.episode
            return baseline_leader(env, plan=episode.task.plan(episode.plan_config(ignore_keep_outs=True)))
        shape = env.action_space.shape
        return lambda obs: np.zeros(shape)
    if spec.kind == "sb3":
        if spec.target not in _SB3:
            from coopenv.envs.learned import leader_from_files

            from .jobs import one_thread

            target = Path(spec.target)
            if target.suffix == ".zip":  # a checkpoint, RUN/checkpoints/model_<N>_steps.zip, and its statistics
                run_dir, steps = target.parent.parent, target.stem.split("_")[1]
                model, stats = target, target.with_name(f"model_vecnormalize_{steps}_steps.pkl")
            else:
                run_dir, model, stats = target, target / "model.zip", target / "vecnormalize.pkl"
            meta = json.loads((run_dir / "run.json").read_text())
            _SB3[spec.target] = leader_from_files(meta, model, stats)
            one_thread()  # (loading the model imported torch)
        return _SB3[spec.target]
    policy = _load_factory(spec.target)(env)
    if not callable(policy):
        raise TypeError(f"--policy {spec.text!r}: factory(env) returned {type(policy).__name__}, not a callable")
    return policy


# ---------------------------------------------------------------------------------------------- perturbations

def perturbation_value(key: str, text: str):
    """One ``--perturb`` value as its field's type: a whole number for the delays, a word for the
    shape, ``LOW:HIGH`` (or one mass) for ``mass_range``, a number otherwise."""
    from coopenv.team.perturbation import PerturbationConfig

    names = [f.name for f in fields(PerturbationConfig)]
    if key not in names:
        raise ValueError(f"--perturb {key}: not a perturbation; the fields are {names}")
    try:
        if key in ("obs_delay", "action_delay"):
            return int(text)
        if key == "slab_force_shape":
            return text
        if key == "randomize_levels":
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError
            return text.lower() in ("true", "1")
        if key == "mass_range":
            low, _, high = text.partition(":")
            return (float(low), float(high or low))
        if key == "slab_force_direction":
            return tuple(float(x) for x in text.split(":"))
        return float(text)
    except ValueError:
        raise ValueError(f"--perturb {key}={text}: not a valid value for {key}") from None


def parse_perturbation(items: list[str]) -> dict:
    """``--perturb KEY=VALUE`` items as the mapping of a valid PerturbationConfig (ValueError naming
    the field otherwise)."""
    from coopenv.team.perturbation import PerturbationConfig

    out: dict = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--perturb {item!r}: expected KEY=VALUE")
        out[key] = perturbation_value(key, text)
    return PerturbationConfig(**out).summary()


#: why an unsatisfied episode failed, in the order :func:`failure_reason` tries them
FAILURE_REASONS = ("terminated", "limit_reached", "estimate_wrong", "funnel_violated_below_limit",
                   "robustness_not_positive")
#: the followers' weight estimate counts as wrong beyond this relative error at the episode's end
ESTIMATE_TOLERANCE = 0.25


def failure_reason(row: dict) -> str | None:
    """Why the episode of ``row`` was not satisfied (None: it was), the first that applies: the
    termination's reason (a torn grasp, a drop...); ``limit_reached``, the leader's force at its
    limit at a step where the object was outside its funnel (prescribed performance holds only while
    the control stays within its limits); ``estimate_wrong``, the followers' weight estimate off by more than
    :data:`ESTIMATE_TOLERANCE` at the end (they then push the object up or down themselves; under
    the paper's law (13) the estimate also takes in any steady vertical force from outside);
    ``funnel_violated_below_limit``, the funnel left with the force never at its limit and the
    estimate right (what the paper's analysis excludes); ``robustness_not_positive``, inside the
    funnel but not robustly (the margin's doing, or a task the funnels do not imply)."""
    if row.get("satisfied", True) or "no_baseline" in row:
        return None
    if row.get("termination"):
        return str(row["termination"])
    violated = row.get("violation_rate", 0.0) > 0
    if violated and row.get("saturated_outside_rate", 0.0) > 0:
        return "limit_reached"
    error = row.get("estimate_error")
    if isinstance(error, float) and math.isfinite(error) and abs(error) > ESTIMATE_TOLERANCE:
        return "estimate_wrong"
    return "funnel_violated_below_limit" if violated else "robustness_not_positive"


def _force_caps(policy, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(upper, lower) force a leader's action can reach on x, y, z (N): the PPC leader's own clips
    (its force cap, the tighter lift and press caps on z) or, for any other policy, the env's limits."""
    from coopenv.control.leader import LeaderGain, PrescribedPerformanceLeader

    ppc = getattr(policy, "policy", None)
    if isinstance(ppc, PrescribedPerformanceLeader):
        g = ppc.kernel_arrays()[1]
        cap = g[LeaderGain.MAX_FORCE]
        return (np.array([cap, cap, g[LeaderGain.MAX_LIFT_FORCE]]),
                -np.array([cap, cap, g[LeaderGain.MAX_PRESS_FORCE]]))
    return limits[:3].copy(), -limits[:3]


# ---------------------------------------------------------------------------------------------- episodes

def _reach_times(episode, P: np.ndarray, t: np.ndarray) -> list[float]:
    """When the trajectory ``P`` (at times ``t``) first entered each goal of the episode's plan (or
    of its formula's fragment tasks; NaN: never)."""
    from coopenv.stl import fragment_tasks
    from coopenv.stl.funnels import FragmentError

    if episode.plan is not None:
        goals = episode.plan.goals
    else:
        try:
            goals = fragment_tasks(episode.task.formula)
        except FragmentError:
            goals = []
    reach_times = []
    for _, _, center, radius, _ in goals:
        inside = np.linalg.norm(P - center, axis=1) <= radius
        reach_times.append(float(t[np.argmax(inside)]) if inside.any() else math.nan)
    return reach_times


def run_leader_episode(env_id: str, seed: int, spec: PolicySpec, env_kwargs: dict | None = None) -> dict:
    """One episode of a leader suite: the row of :data:`SCHEMA` (seed, task, satisfied, robustness,
    effort, failure, the funnel-violation rate, when each goal was first reached, the least clearance
    from the task's obstacles and corridors and its cost). A failed episode counts as unsatisfied with
    its robustness capped at 0; a task with no PPC plan has ``no_baseline`` (for the PPC specs)."""
    import gymnasium as gym

    import coopenv  # noqa: F401  (registers the environments)
    from coopenv.control.observation import LEADER_LAYOUT
    from coopenv.stl.planning import constraint_margins

    env = gym.make(env_id, task_seed=seed, **(env_kwargs or {}))
    obs, info = env.reset(seed=seed)
    base: Any = env.unwrapped  # a CoopManipEnv
    episode = base.episode
    try:
        policy = _leader_policy(spec, env)
    except ValueError as err:
        if spec.kind != "builtin" or spec.target == "zeros":
            raise
        env.close()  # no sound plan: no PPC baseline for this task
        return {"seed": seed, "task": episode.task.text, "no_baseline": str(err)}
    limits = episode.leader_limits
    upper, lower = _force_caps(policy, limits)
    p_o, target, gamma = (LEADER_LAYOUT.slice(name) for name in ("p_o", "target", "gamma"))
    positions, targets, widths, forces, times = [], [], [], [], []
    episode_cost = 0.0
    t0 = time.perf_counter()
    done = False
    while not done:
        action = np.asarray(policy(obs), dtype=np.float64)
        positions.append(obs[p_o])
        targets.append(obs[target])
        widths.append(float(obs[gamma][0]))
        times.append(float(obs[0]))
        forces.append((np.clip(action, -1, 1) * limits)[:3])
        obs, _, terminated, truncated, info = env.step(action)
        episode_cost += float(info["cost"])
        done = terminated or truncated
    wall = time.perf_counter() - t0
    env.close()
    P, T, G, F, t = map(np.asarray, (positions, targets, widths, forces, times))
    ratio = np.max(np.abs(P - T), axis=1) / np.where(G > 0, G, np.inf)
    reach_times = _reach_times(episode, P, t)
    margins = constraint_margins(episode.task.formula, t, P)
    margin = min(margins.values()) if margins else None
    rho = float(info["robustness"])
    failure = episode.termination_reason
    final = bool(info["robustness_final"]) and failure is None
    if failure is not None:
        rho = min(rho, 0.0)
    saturated = np.any((F >= upper * (1 - 1e-3)) | (F <= lower * (1 - 1e-3)), axis=1)
    estimates = info["mass_estimates"]
    row = {
        "seed": seed, "task": episode.task.text, "robustness": rho, "final": final,
        "satisfied": bool(final and rho > 0),
        "termination": failure, "violation_rate": float(np.mean(ratio >= 1.0)),
        "effort_N": float(np.mean(np.linalg.norm(F, axis=1))), "reach_times": reach_times,
        # the least clearance kept from the task's obstacles / inside its corridors (m; None: it has none)
        "constraint_margin": margin, "constraint_cost": None if margin is None else float(margin < 0.0),
        # the sum of info["cost"] over the episode: steps with a hard constraint broken, a torn grasp
        "episode_cost": episode_cost,
        # the steps with a force component at the leader's limit (of them, those outside the funnel);
        # the team's weight estimate's error
        "saturation_rate": float(np.mean(saturated)),
        "saturated_outside_rate": float(np.mean(saturated & (ratio >= 1.0))),
        "estimate_error": float(np.sum(estimates) / info["object_mass"] - 1.0) if len(estimates) else None,
        "wall_seconds": wall, "trace": {"t": t, "p": P, "target": T, "gamma": G},
    }
    row["failure_reason"] = failure_reason(row)
    return row


def _team_episode(suite: Suite, seed: int, specs: dict, perturbation: dict | None = None) -> dict:
    """One episode of a team suite: the roles ``specs`` names act, the paper's controllers the rest."""
    from . import evaluate_multiagent as team

    learned, config = {}, dict(suite.env_kwargs)
    if perturbation:
        config["perturbation"] = dict(perturbation)
    for role, spec in specs.items():
        if spec.kind == "builtin":
            if spec.target != "ppc":
                raise ValueError(f"--policy {spec.text!r}: team suites take ppc, RLlib runs or factories")
            continue
        if spec.kind == "rllib":
            meta = json.loads((Path(spec.target) / "run.json").read_text())
            for key in _INTERFACE[role]:  # how the run's role acts and what it sees
                if key in meta["env_config"]:
                    config[key] = meta["env_config"][key]
            roles = meta["roles"] if role is None else [role]
            policies = _rllib_policies(spec.target)
            learned.update({r: policies[r] for r in roles})
        else:
            learned[role] = _FactoryRole(spec.target)
    config["baseline_roles"] = []  # every robot an agent; the roles not learned act by the paper's controllers
    row = team.run_episode(config, seed, learned or None)
    row["failure_reason"] = failure_reason(row)
    return row


#: the env fields that belong to a learned role's interface (its action and observation), taken from its run
_INTERFACE = {"follower": ("follower_action", "damping_range", "residual_force_limit", "residual_moment_limit"),
              "leader": ("leader_action", "leader_wrapper"), None: ()}
_INTERFACE[None] = _INTERFACE["follower"] + _INTERFACE["leader"]
_RLLIB: dict = {}


def _rllib_policies(run: str) -> dict:
    if run not in _RLLIB:
        from .evaluate_multiagent import saved_checkpoints
        from .rllib_policies import load_policies

        checkpoints = saved_checkpoints(Path(run))
        final = Path(run) if (Path(run) / "learner_group").is_dir() else checkpoints[-1][1]
        _RLLIB[run] = load_policies(final)
    return _RLLIB[run]


class _FactoryRole:
    """A factory's role policy on a team suite: ``factory(penv)`` is called once the episode's
    ParallelEnv is reset (:func:`coopenv.lab.evaluate_multiagent.run_episode` asks ``for_episode``)
    and returns one callable from an agent's observation to its action, for every agent of the role."""

    def __init__(self, target: str):
        self.target = target

    def for_episode(self, penv):
        policy = _load_factory(self.target)(penv)
        if not callable(policy):
            raise TypeError(f"--policy {self.target!r}: factory(penv) returned {type(policy).__name__}, not a callable")
        return policy


def _run_request(request: tuple) -> dict:
    suite_id, seed, specs, env_kwargs, perturbation = request
    suite = SUITES[suite_id]
    if suite.kind == "team":
        return _team_episode(suite, seed, specs, perturbation)
    return run_leader_episode(suite.env_id, seed, specs[None], env_kwargs)  # type: ignore[arg-type]


def _ray_map(requests: list, address: str) -> list:
    from coopenv.extras import require

    require("ray", purpose="--address (episodes as Ray tasks)")
    import ray

    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(_run_request)
    try:
        return ray.get([remote.remote(r) for r in requests])
    finally:
        ray.shutdown()


def run_suite(suite: Suite, specs: dict, seeds: list[int], jobs: int = 1, address: str | None = None,
              perturbation: dict | None = None) -> list[dict]:
    """The rows of ``seeds`` in order, in ``jobs`` processes or as tasks on the Ray cluster at
    ``address``, every episode under ``perturbation`` (a PerturbationConfig's fields; None: none)."""
    env_kwargs = {**suite.env_kwargs, "physics_hz": suite.physics_hz} if suite.kind == "leader" else None
    if env_kwargs is not None and perturbation:
        env_kwargs["perturbation"] = dict(perturbation)
    requests = [(suite.id, int(s), specs, env_kwargs, perturbation) for s in seeds]
    rows = _ray_map(requests, address) if address else map_jobs(_run_request, requests, jobs)
    for row in rows:
        row.pop("trace", None)
    return rows


# ---------------------------------------------------------------------------------------------- results

def _commit() -> str | None:
    """The checkout's commit when the package runs from one, ``+dirty`` when the package's own files
    (``coopenv/``, ``urdf/``) differ from it (None for an installed wheel)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10).stdout.strip()
        changed = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "coopenv", "urdf"],
                                 capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return (head + ("+dirty" if changed else "")) or None


def result_document(suite: Suite, specs: dict, seeds: list[int], rows: list[dict], wall_seconds: float,
                    jobs: int, address: str | None, perturbation: dict | None = None) -> dict:
    """The JSON document of :data:`SCHEMA` for one run of one suite (``perturbation``: the fields of
    the PerturbationConfig its episodes ran under that differ from the defaults; {}: none)."""
    import coopenv

    return {
        "schema": SCHEMA,
        "suite": suite.id,
        "in_suite": seeds == suite.seeds,
        "suite_definition": {**asdict(suite), "metrics": list(suite.metrics)},
        "policy": {(role or "all"): {"spec": spec.text, "resolved": spec.describe()} for role, spec in specs.items()},
        "coopenv_version": coopenv.__version__,
        "commit": _commit(),
        "physics_hz": suite.physics_hz,
        "perturbation": dict(perturbation or {}),
        "seeds": seeds,
        "episodes": rows,
        "summary": summarise(rows),
        "run": {"wall_seconds": wall_seconds, "jobs": jobs, "ray_address": address,
                "episodes_per_second": len(rows) / wall_seconds if wall_seconds > 0 else None},
    }


def read_documents(paths, schema: str = SCHEMA) -> list[dict]:
    """The JSON documents of ``paths``, each checked for the schema tag (ValueError naming a file
    that is not readable or not of ``schema``)."""
    documents = []
    for path in paths:
        try:
            document = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise ValueError(f"{path}: not a readable JSON file ({err})") from err
        if not isinstance(document, dict) or document.get("schema") != schema:
            found = document.get("schema") if isinstance(document, dict) else None
            raise ValueError(f"{path}: schema {found!r}, expected {schema!r}")
        documents.append(document)
    return documents


def _check_first_action(suite: Suite, specs: dict, perturbation: dict | None = None) -> None:
    """Resolve the SPEC on the suite's first task and take one step: a factory that fails, returns
    no callable or acts in the wrong shape is refused before any episode runs."""
    if suite.kind != "leader":
        return
    import gymnasium as gym

    import coopenv  # noqa: F401

    assert suite.env_id is not None  # a leader suite names its env
    env = gym.make(suite.env_id, task_seed=suite.seed_start, **suite.env_kwargs, perturbation=perturbation or {})
    try:
        obs, _ = env.reset(seed=suite.seed_start)
        spec = specs[None]
        try:
            policy = _leader_policy(spec, env)
        except ValueError as err:
            if spec.kind == "builtin":
                return  # no plan for this task: the episode row says so
            raise ValueError(f"--policy {spec.text!r}: {err}") from err
        action = np.asarray(policy(obs), dtype=np.float64)
        if action.shape != env.action_space.shape or not np.all(np.isfinite(action)):
            raise ValueError(f"--policy {spec.text!r}: its action has shape {action.shape} "
                             f"(finite: {bool(np.all(np.isfinite(action)))}), the env's is {env.action_space.shape}")
        env.step(action)  # (and the step's compiled kernels are loaded here, once, before workers fork)
    finally:
        env.close()


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="coopenv benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", help=f"suite id or name (newest version): {sorted(SUITES)}")
    ap.add_argument("--policy", action="append", default=[], help="SPEC (team suites: ROLE=SPEC, repeatable)")
    ap.add_argument("--episodes", type=positive_int, default=None, help="override the suite's episode count")
    ap.add_argument("--seed-start", type=nonnegative_int, default=None, help="override the suite's first seed")
    ap.add_argument("--jobs", type=positive_int, default=1, help="worker processes (default 1)")
    ap.add_argument("--address", default=None, help="a Ray cluster's address: episodes as Ray tasks")
    ap.add_argument("--perturb", action="append", default=[], metavar="KEY=VALUE",
                    help="a perturbation of every episode (repeatable), e.g. slab_force=1.5 obs_noise=0.002")
    ap.add_argument("--out", default=None, help="the results file (default results/SUITE_POLICY.json)")
    ap.add_argument("--list", action="store_true", help="print the suites and exit")
    args = ap.parse_args(argv)
    if args.list:
        return args
    try:
        if args.suite is None:
            raise ValueError("--suite is required (coopenv benchmark --list shows the suites)")
        args.suite = resolve_suite(args.suite)
        team = args.suite.kind == "team"
        if not args.policy:
            raise ValueError("--policy is required: ppc, a run folder, or package.module:factory")
        specs = [parse_policy(p, team) for p in args.policy]
        if not team and len(specs) > 1:
            raise ValueError(f"--policy given {len(specs)} times; a leader suite takes one")
        roles = [s.role for s in specs]
        if len(set(roles)) != len(roles) or (None in roles and len(roles) > 1):
            raise ValueError(f"--policy: each role at most once, and a SPEC for every role alone, got {args.policy}")
        args.specs = {s.role: s for s in specs}
        args.perturbation = parse_perturbation(args.perturb)
        if args.seed_start is not None and args.seed_start < EVAL_SEED_START:
            raise ValueError(f"--seed-start {args.seed_start}: below {EVAL_SEED_START}, the training seeds; "
                             "a benchmark runs held-out tasks")
        if args.jobs > 1 and args.address:
            raise ValueError("--jobs and --address: give one (Ray schedules the episodes itself)")
        if args.address:
            from coopenv.extras import MissingExtra, require

            try:
                require("ray", purpose="--address (episodes as Ray tasks)")
            except MissingExtra as err:
                raise ValueError(str(err)) from err
    except ValueError as err:
        ap.error(str(err))
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.list:
        for listed in SUITES.values():
            print(f"{listed.id:<16} {listed.kind:<6} {listed.env_id or 'ParallelEnv':<22} seeds {listed.seed_start}-"
                  f"{listed.seed_start + listed.episodes - 1}  {listed.physics_hz} Hz  {listed.description}")
        return 0
    suite: Suite = args.suite
    start = suite.seed_start if args.seed_start is None else args.seed_start
    seeds = list(range(start, start + (suite.episodes if args.episodes is None else args.episodes)))
    try:
        _check_first_action(suite, args.specs, args.perturbation)
    except (ValueError, TypeError) as err:
        print(f"coopenv benchmark: {err}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    rows = run_suite(suite, args.specs, seeds, args.jobs, args.address, args.perturbation)
    document = result_document(suite, args.specs, seeds, rows, time.perf_counter() - t0, args.jobs, args.address,
                               args.perturbation)
    label = "+".join(f"{r}={s.text}" if r else s.text for r, s in args.specs.items())
    out = Path(args.out or f"results/{suite.name}_{Path(label).name.replace(':', '_')}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(_finite(document), indent=1, allow_nan=False) + "\n")
    s = document["summary"]
    if "satisfaction_rate" in s:
        print(f"{suite.id} {label}: satisfied {s['satisfaction_rate']:.0%} of {s['episodes']} "
              f"(Wilson {s['satisfaction_ci95'][0]:.0%}-{s['satisfaction_ci95'][1]:.0%}), robustness mean "
              f"{s['robustness_mean']:.4f}, IQM {s['robustness_iqm']:.4f}, failures {s['failures']}"
              f"{'' if document['in_suite'] else ' (outside the suite: seeds overridden)'} -> {out}")
    else:
        print(f"{suite.id} {label}: no episode had a baseline ({s['no_baseline']}) -> {out}")
    return 0


def _finite(value):
    """``value`` as strict JSON: numpy scalars and arrays as numbers and lists, NaN as null (a metric
    an episode did not have, e.g. the release of one that failed)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


if __name__ == "__main__":
    sys.exit(main())

"""The families beyond the extended compiler's first reach: patrol, slalom, narrow and dwell."""

import numpy as np
import pytest

from coopenv.stl import Always, Eventually, make_task
from coopenv.stl.cost import hard_constraints
from coopenv.stl.planning import NoSoundPlanError, PlanConfig, compile_plan

from .test_planning import _adversarial_trajectory


def _times(task, dt=0.05):
    return np.round(np.arange(0.0, task.horizon + dt / 2, dt), 9)


@pytest.mark.parametrize("family", ["patrol", "slalom", "dwell"])
def test_the_compiled_families_plans_imply_their_formulas(family):
    for seed in range(12):
        task = make_task(family, seed=seed)
        plan = task.plan()
        times = _times(task)
        p = _adversarial_trajectory(plan, times, np.random.default_rng(seed))
        p[0] = task.start
        assert task.formula.robustness(times, {"p": p}) >= PlanConfig().margin - 1e-9, (family, seed)


def test_the_families_shapes():
    patrol = make_task("patrol", seed=4).formula
    assert isinstance(patrol, Always) and patrol.temporal_depth == 2 and len(patrol.operand.operands) == 2
    dwell = make_task("dwell", seed=4).formula
    assert isinstance(dwell, Eventually) and isinstance(dwell.operand, Always)
    for seed in range(20):
        task = make_task("slalom", seed=seed)
        keep_outs, _ = hard_constraints(task.formula)
        assert 2 <= len(keep_outs) <= 3
        goal = np.asarray(task.formula.operands[0].operand.center)
        line = np.asarray(task.start) + np.linspace(0, 1, 200)[:, None] * (goal - np.asarray(task.start))
        for ko in keep_outs:  # each obstacle is in the straight path's way
            assert np.min(np.linalg.norm(line - np.asarray(ko.center), axis=1)) < ko.radius


def test_narrow_has_no_plan_but_the_straight_path_through_the_gap_meets_it():
    for seed in range(20):
        task = make_task("narrow", seed=seed)
        with pytest.raises(NoSoundPlanError) as err:
            compile_plan(task.formula, task.start)
        assert err.value.reason in ("obstacle", "corridor")
        goal = np.asarray(task.formula.operands[0].operand.center)
        times = _times(task)
        s = np.clip((times - 1.0) / (0.7 * task.formula.operands[0].b), 0.0, 1.0)[:, None]
        straight = np.asarray(task.start) + (3 * s**2 - 2 * s**3) * (goal - np.asarray(task.start))
        assert task.formula.robustness(times, {"p": straight}) > 0.04


def test_the_envs_run_them_and_say_where_ppc_has_no_plan():
    import gymnasium as gym

    from coopenv.lab.benchmark import parse_policy, run_leader_episode

    env = gym.make("CoopManipNarrow-v0")
    env.reset(seed=3)
    assert env.unwrapped.episode.plan is None and "obstacle" in env.unwrapped.episode.schedule_error
    env.close()
    row = run_leader_episode("CoopManipSlalom-v0", 10_000, parse_policy("ppc"))
    assert row["satisfied"] and row["constraint_margin"] > 0
    row = run_leader_episode("CoopManipDwell-v0", 10_000, parse_policy("ppc"))
    assert row["satisfied"]

"""The smooth and cumulative semantics (coopenv.stl.semantics) and the rewards that pay them."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import RobustnessReward, make_task, parse
from coopenv.stl.generator import witnessed_formula
from coopenv.stl.semantics import cumulative_robustness, semantics_value, smooth_robustness

DT = 0.05


def _trace(seed, n=200):
    rng = np.random.default_rng(seed)
    steps = rng.normal(0, 0.02, size=(n, 3))
    steps[:, 2] = 0.0
    return np.arange(n) * DT, np.array([0.0, 0.0, 0.4]) + np.cumsum(steps, axis=0)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 9_999), st.sampled_from(["reach", "avoid", "until", "either", "dwell", "sequence"]))
def test_smooth_robustness_approaches_the_robustness_as_the_temperature_rises(seed, family):
    task = make_task(family, seed=seed)
    times, p = _trace(seed, int(round(task.horizon / DT)) + 1)
    exact = task.formula.robustness(times, {"p": p})
    errors = [abs(smooth_robustness(task.formula, times, {"p": p}, k) - exact) for k in (30.0, 300.0, 3000.0)]
    assert errors[2] <= errors[0] + 1e-12 and errors[2] < 0.01
    # within log(n) / k of it: n the most values one reduction sees
    assert errors[1] <= math.log(times.size) / 300.0 * 2 + 1e-9


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 9_999))
def test_the_cumulative_value_keeps_the_robustness_sign(seed):
    drawn = witnessed_formula(seed)
    signals = {"p": drawn.positions}
    assert cumulative_robustness(drawn.formula, drawn.times, signals) > 0  # the witness satisfies it
    times, p = _trace(seed, drawn.times.size)
    exact = drawn.formula.robustness(times, {"p": p})
    value = cumulative_robustness(drawn.formula, times, {"p": p})
    assert np.sign(value) == np.sign(exact) or exact == 0.0


def test_cumulative_pays_for_time_spent_in_the_goal_and_outside_the_keep_out():
    f = parse("F[0,10](norm(p - [1,0,0.4]) <= 0.2)")
    times = np.arange(201) * DT
    early = np.tile([1.0, 0.0, 0.4], (201, 1))
    late = early.copy()
    late[:150] = [0.0, 0.0, 0.4]  # arrives at 7.5 s
    assert f.robustness(times, {"p": early}) == f.robustness(times, {"p": late}) == pytest.approx(0.2)
    assert cumulative_robustness(f, times, {"p": early}) == pytest.approx(0.2 * 10.05, rel=1e-9)
    assert cumulative_robustness(f, times, {"p": early}) > cumulative_robustness(f, times, {"p": late}) > 0
    g = parse("G[0,10](norm(p - [0,0,0.4]) >= 0.5)")
    brief, long = early.copy(), early.copy()
    brief[100] = [0.0, 0.0, 0.4]
    long[100:140] = [0.0, 0.0, 0.4]
    assert g.robustness(times, {"p": brief}) == g.robustness(times, {"p": long})
    assert cumulative_robustness(g, times, {"p": long}) < cumulative_robustness(g, times, {"p": brief}) < 0


@pytest.mark.parametrize("mode", ["smooth", "cumulative"])
def test_the_rewards_telescope_to_the_semantics_final_value(mode):
    task = make_task("avoid", seed=2)
    times, p = _trace(3, int(round(task.horizon / DT)) + 1)
    reward = RobustnessReward(task.formula, DT, mode)
    reward.reset({"p": p[0]})
    total = sum(reward.step({"p": x}, episode_over=k == len(p) - 2) for k, x in enumerate(p[1:]))
    start = semantics_value(task.formula, times, {"p": np.tile(p[0], (len(p), 1))}, mode)
    assert total == pytest.approx(semantics_value(task.formula, times, {"p": p}, mode) - start, abs=1e-9)


def test_bad_arguments_are_refused():
    f = parse("F[0,1](norm(p) <= 1)")
    times = np.arange(21) * DT
    with pytest.raises(ValueError, match="mode"):
        semantics_value(f, times, {"p": np.zeros((21, 3))}, "fuzzy")
    with pytest.raises(ValueError, match="temperature"):
        smooth_robustness(f, times, {"p": np.zeros((21, 3))}, temperature=0.0)

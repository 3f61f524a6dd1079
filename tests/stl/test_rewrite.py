"""The rewriting into branches (coopenv.stl.rewrite) and what it lets the compiler plan: every plan
of a generated formula implies the formula itself with the margin, whatever the trajectory inside
its funnels; the refusals keep their reasons."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import make_task, parse
from coopenv.stl.generator import witnessed_formula
from coopenv.stl.planning import NoSoundPlanError, PlanConfig, TeamLimits, compile_plan, refusal_reason
from coopenv.stl.rewrite import MAX_BRANCHES, PATROL_SLACK, plan_branches

from .test_planning import _adversarial_trajectory

START = (0.0, 0.0, 0.4)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 9_999))
def test_any_trajectory_inside_a_generated_formulas_plan_satisfies_the_formula(seed):
    drawn = witnessed_formula(seed)
    try:
        plan = compile_plan(drawn.formula, drawn.start)
    except NoSoundPlanError as err:
        assert err.reason != "other", str(err)
        return
    dt = 0.05
    # (rounded: 11.200000000000001 would sample the funnel after a switch at 11.2, not the one before)
    times = np.round(np.arange(0.0, drawn.formula.horizon + dt / 2, dt), 9)
    for k in range(3):
        p = _adversarial_trajectory(plan, times, np.random.default_rng([seed, k]))
        p[0] = drawn.start
        assert drawn.formula.robustness(times, {"p": p}) >= PlanConfig().margin - 1e-9


def test_a_formula_the_compiler_already_took_is_its_own_branches():
    for family in ("reach", "avoid", "either", "until", "sequence"):
        task = make_task(family, seed=11)
        branches = plan_branches(task.formula, task.start)
        expected = task.formula.operands if family == "either" else (task.formula,)
        assert [str(b) for b in branches] == [str(b) for b in expected]


def test_the_rules():
    # a choice inside F, a region to reach, a dwell, a ball to stay in
    assert len(plan_branches(parse("F[0,10](norm(p - [1,0,0.4]) <= 0.1 | norm(p - [0,1,0.4]) <= 0.1)"), START)) == 2
    (ball,) = plan_branches(parse("F[0,10](p[0] >= 1)"), START)
    assert ball.operand.center == (1.2, 0.0, 0.4) and ball.operand.radius == 0.2  # the region's nearest ball
    dwell = plan_branches(parse("F[4,10](G[0,2](norm(p - [1,0,0.4]) <= 0.1))"), START)
    assert [(b.a, b.b) for b in dwell] == [(10.0, 12.0), (7.0, 9.0), (4.0, 6.0)]
    (until,) = plan_branches(parse("(norm(p) <= 1) U[0,5] (norm(p - [0.5,0,0]) <= 0.1)"), (0.0, 0.0, 0.0))
    assert "p[0] <= 0.57735" in str(until)  # the cube inside the ball
    with pytest.raises(NoSoundPlanError, match="branches"):
        text = " & ".join(f"F[0,10](norm(p - [{i},0,0.4]) <= 0.1 | norm(p - [0,{i},0.4]) <= 0.1)" for i in range(7))
        compile_plan(parse(text), START)
    assert MAX_BRANCHES < 2**7


def test_a_patrol_becomes_alternating_visits_every_window_holds_one():
    formula = parse("G[2,30](F[0,16](norm(p - [0.4,0,0.4]) <= 0.15) & F[0,16](norm(p - [0,0.4,0.4]) <= 0.15))")
    (branch,) = plan_branches(formula, START)
    visits = sorted((c.a, c.operand.center) for c in branch.operands)
    assert all(c.a == c.b for c in branch.operands)
    for centre in ((0.4, 0.0, 0.4), (0.0, 0.4, 0.4)):
        times = [t for t, c in visits if c == centre]
        assert 2 <= times[0] <= 2 + 16 and np.diff(times).max() <= 16 - 2 * PATROL_SLACK + 1e-9
        assert times[-1] >= 30
    a, b = (0.4, 0.0, 0.4), (0.0, 0.4, 0.4)
    assert [c for _, c in visits][:4] in ([a, b] * 2, [b, a] * 2)
    plan = compile_plan(formula, START)
    dt = 0.05
    times = np.arange(0.0, formula.horizon + dt / 2, dt)
    p = _adversarial_trajectory(plan, times, np.random.default_rng(0))
    p[0] = START
    assert formula.robustness(times, {"p": p}) >= PlanConfig().margin - 1e-9


def test_the_issues_corridor_case_is_planned_through_an_entry_point():
    """The target ball lies inside the half-space but nearer its side than a tube: the route stops
    at a point of the shrunk half-space inside the ball, and the corridor binds no further."""
    formula = parse("((p[1] <= 0.3) U[0,15] (norm(p - [0.8,0.2,0.4]) <= 0.1)) & "
                    "G[15,20](norm(p - [0.8,0.2,0.4]) <= 0.1)")
    plan = compile_plan(formula, START)
    entry = np.asarray(plan.schedule.segments[-2].target)
    assert entry[1] <= 0.3 - PlanConfig().tube - PlanConfig().margin + 1e-9
    assert np.linalg.norm(entry - [0.8, 0.2, 0.4]) < 0.1
    dt = 0.05
    times = np.arange(0.0, formula.horizon + dt / 2, dt)
    p = _adversarial_trajectory(plan, times, np.random.default_rng(1))
    p[0] = START
    assert formula.robustness(times, {"p": p}) >= PlanConfig().margin - 1e-9


@settings(max_examples=30, deadline=None)
@given(st.floats(0.5, 3.0), st.floats(-np.pi, np.pi), st.floats(0.05, 0.9))
def test_a_deadline_the_leaders_force_cannot_meet_is_refused_for_force(distance, bearing, fraction):
    """A reach whose bang-bang least acceleration, times the team's mass, exceeds the usable force:
    its deadline is ``fraction`` of the shortest feasible one."""
    team = TeamLimits()
    reach = distance - 0.1 + PlanConfig().margin  # what the leg must cover: into the ball, less the margin
    # the least time S with mass 4 L / S^2 + damping 2 L / S <= usable force, then the plan's settle fraction
    a, b, c = team.usable * team.force, -team.damping * 2 * reach, -team.mass * 4 * reach
    seconds = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
    deadline = round(float(0.6 + fraction * seconds / PlanConfig().settle_fraction), 2)
    x, y = round(float(distance * np.cos(bearing)), 3), round(float(distance * np.sin(bearing)), 3)
    text = f"F[0,{deadline}](norm(p - [{x},{y},0.4]) <= 0.1)"
    with pytest.raises(NoSoundPlanError) as err:
        compile_plan(parse(text), START)
    assert err.value.reason in ("force", "timing")
    assert err.value.reason == "force" or deadline <= 0.6


def test_every_refusal_message_has_a_reason():
    assert refusal_reason("compile_plan: x is infeasible for the team: ...") == "force"
    message = "compile_plan: ... lies within 0.4 m (radius + tube + margin) of the obstacle of G"
    assert refusal_reason(message) == "obstacle"
    assert refusal_reason("compile_plan: the goal [0, 0, 0] lies outside the corridor") == "corridor"
    assert refusal_reason("compile_plan: F[0,1](...) is needed at t=1, before the leader starts") == "timing"
    assert refusal_reason("something else") == "other"

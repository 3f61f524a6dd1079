import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import (
    EVAL_SEED_START,
    LIFT_HEIGHTS,
    PAPER_FORMULA,
    compile_funnels,
    fragment_tasks,
    make_task,
    paper_funnel_schedule,
    parse,
)
from coopenv.stl.funnels import PAPER_SWITCH_TIMES, PAPER_TARGETS


def test_paper_formula_compiles_to_its_five_targets_and_switch_times():
    sched = compile_funnels(parse(PAPER_FORMULA), [0, 0, 0.4])
    assert [s.t_start for s in sched.segments] == list(PAPER_SWITCH_TIMES)
    np.testing.assert_allclose([s.target for s in sched.segments], PAPER_TARGETS)
    assert sched.horizon == 350
    # per-axis bound implies the ball with the margin: sqrt(3) gamma_inf <= r - margin
    for s in sched.segments:
        assert np.sqrt(3) * s.gamma_inf <= 3 - 0.02


def test_paper_schedule_is_the_papers_funnel():
    s = paper_funnel_schedule()
    assert s.gamma(0.0) == pytest.approx(15.0)
    assert s.gamma(55.0 + 1e-9) == pytest.approx(15.0)
    assert s.gamma(54.999) == pytest.approx(12 * np.exp(-0.3 * 54.999) + 3)
    np.testing.assert_allclose(s.target(300.0), [0, 0, 0.4])
    assert s.deadline(10.0) == 55.0 and s.deadline(300.0) == 350.0


def _inside_trajectory(sched, times, rng, fill=0.98):
    """A trajectory that stays strictly inside the funnels (random per-axis fraction of gamma)."""
    targets, gammas = sched.sample(times)
    phase = rng.uniform(0, 2 * np.pi, size=3)
    freq = rng.uniform(0.05, 1.0, size=3)
    shape = np.sin(np.outer(times, freq) + phase)  # in [-1, 1]
    return targets + fill * gammas[:, None] * shape


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["paper", "reach", "sequence", "lift"]), st.integers(0, 5000), st.floats(0.01, 0.05))
def test_trajectory_inside_compiled_funnels_satisfies_with_margin(family, seed, margin):
    task = make_task(family, seed=seed)
    sched = task.schedule(margin=margin)
    dt = 0.05
    times = np.arange(0.0, task.horizon + dt / 2, dt)
    rng = np.random.default_rng(seed)
    p = _inside_trajectory(sched, times, rng)
    p[0] = task.start  # the real start is inside the first funnel by construction
    assert np.all(np.abs(p[0] - sched.target(0.0)) < sched.gamma(0.0))
    rho = task.formula.robustness(times, {"p": p})
    assert rho >= margin - 1e-9


def test_paper_funnels_alone_do_not_imply_the_formula():
    """The paper's gamma_inf = 3 for radius 3: a trajectory at the funnels' corners violates it."""
    sched = paper_funnel_schedule()
    dt = 0.5
    times = np.arange(0.0, 350.0 + dt / 2, dt)
    targets, gammas = sched.sample(times)
    p = targets + 0.99 * gammas[:, None] * np.ones(3)
    assert parse(PAPER_FORMULA).robustness(times, {"p": p}) < 0


@pytest.mark.parametrize(
    "text, match",
    [
        ("F[0,5](norm(p - [1,0,0.4]) <= 0.2) | G[5,9](norm(p - [1,0,0.4]) <= 0.2)", "conjunction"),
        ("F[0,5](norm(v - [1,0,0.4]) <= 0.2)", "conjunction"),
        ("G[0,5](F[0,1](norm(p - [1,0,0.4]) <= 0.2))", "conjunction"),
        ("F[0,10](norm(p - [1,0,0.4]) <= 0.2) & F[0,10](norm(p - [0,1,0.4]) <= 0.2)", "overlap"),
        ("F[0,10](norm(p - [1,0,0.4]) <= 0.01)", "margin"),
        ("G[0,10](norm(p - [1,0,0.4]) <= 0.2)", "must hold at t=0"),
    ],
)
def test_outside_the_fragment_raises(text, match):
    with pytest.raises(ValueError, match=match):
        compile_funnels(parse(text), [0, 0, 0.4])


def test_task_families_are_seeded_and_know_their_horizon():
    a, b = make_task("reach", seed=7), make_task("reach", seed=7)
    assert a.text == b.text and a.formula == b.formula
    assert make_task("reach", seed=8).text != a.text
    assert 15 <= a.horizon <= 21
    seq = make_task("sequence", seed=3)
    assert seq.text.count("F[") == 3 and seq.horizon > 30
    assert make_task("paper").horizon == 350
    assert make_task("F[0,2](p[0] >= 0.1)").horizon == 2
    assert EVAL_SEED_START == 10_000
    with pytest.raises(ValueError, match="unknown task"):
        make_task("reech")


def test_formulas_hash_by_value_and_true_is_a_task():
    from coopenv.stl import F, G, norm_ball

    a, b = norm_ball([1, 0, 0.4], 0.1), norm_ball([1, 0, 0.4], 0.1)
    assert a == b and len({a, b}) == 1
    assert len({F(0, 5, a) & G(5, 9, b), F(0, 5, b) & G(5, 9, a)}) == 1
    assert len({parse("F[0,5](norm(p - [1,0,0.4]) <= 0.1)"), F(0, 5, a)}) == 1
    assert len({a, norm_ball([1, 0, 0.4], 0.2)}) == 2
    assert make_task("true").formula == parse("true")
    with pytest.raises(ValueError, match="unknown task 'reech'"):
        make_task("reech")


def test_only_formulas_outside_the_fragment_lose_their_funnels():
    """The env offers no funnels for a formula outside the fragment, but a margin the task cannot
    meet is an error that names it."""
    import coopenv.envs as envs

    env = envs.CoopManipEnv(task="G[0,5](p[2] >= 0.3)")
    env.reset(seed=0)
    assert env.episode.schedule is None
    env.close()
    env = envs.CoopManipEnv(task="reach", margin=0.5)
    with pytest.raises(ValueError, match="margin 0.5 is not below the radius"):
        env.reset(seed=0)
    env.close()


def test_planned_funnels_start_flat_and_settle_exactly_at_the_bound():
    """The compiled (planned) funnel starts at rest (gamma_dot = 0), never dips below the bound
    (r - margin)/sqrt(3) the task needs, and is exactly that bound from its settle time on."""
    import math

    task = make_task("reach", seed=5)
    sched = task.schedule(margin=0.02)
    seg = sched.segments[0]
    bound = (0.1 - 0.02) / math.sqrt(3)
    assert seg.settle is not None and seg.gamma_inf == pytest.approx(bound)
    assert seg.gamma_dot(seg.t_start) == pytest.approx(0.0, abs=1e-12)
    t = np.linspace(seg.t_start, sched.horizon, 2001)
    g = seg.gamma(t)
    assert np.all(np.diff(g) <= 1e-12) and g.min() >= bound - 1e-12
    np.testing.assert_allclose(g[t >= seg.t_start + seg.settle], bound)
    # the largest rate and acceleration it asks for are those of the cosine profile
    assert -seg.gamma_dot(t).min() == pytest.approx((seg.gamma_0 - bound) * math.pi / (2 * seg.settle), rel=1e-3)
    old = compile_funnels(task.formula, task.start, shape="exponential").segments[0]
    assert old.settle is None and old.gamma_inf < bound  # the exponential family keeps shrinking


def test_leader_gains_follow_the_limits_they_act_under():
    from coopenv.control import LeaderConfig, default_leader_config

    assert default_leader_config(True) == LeaderConfig()
    short = default_leader_config(False, 16.0, 2.0)
    assert (short.max_force, short.max_moment) == (16.0, 2.0)
    assert short.c2 == pytest.approx(25.0 * math.sqrt(16.0 / 60.0))
    assert default_leader_config(False, 64.0, 8.0) == default_leader_config(False)  # above the caps: unchanged


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_lift_targets_change_height_inside_the_workspace_band(seed):
    task = make_task("lift", seed=seed)
    (_, _, centre, radius, _), *_ = fragment_tasks(task.formula)
    dz = centre[2] - task.start[2]
    assert 0.05 - 1e-3 <= abs(dz) <= 0.10 + 1e-3
    assert LIFT_HEIGHTS[0] <= centre[2] <= LIFT_HEIGHTS[1]
    assert 0.2 - 1e-3 <= np.hypot(*(centre[:2] - task.start[:2])) <= 0.8 + 1e-3
    assert radius == 0.1 and 20 <= task.horizon <= 25

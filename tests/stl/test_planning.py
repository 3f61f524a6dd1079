"""The extended compiler (coopenv.stl.planning): every plan implies its formula with the margin."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import compile_funnels, make_task, parse
from coopenv.stl.planning import NoSoundPlanError, PlanConfig, box_distance, compile_plan
from coopenv.stl.tasks import MIX_FAMILIES

NEW_FAMILIES = ("avoid", "either", "until")


def _adversarial_trajectory(plan, times, rng, fill=0.999):
    """Positions inside the funnel boxes (|p_i - target_i| <= fill gamma), pushed to the boxes'
    worst points: corners (worst for a ball to be inside, and for a corridor), the point nearest
    each obstacle's centre, smooth sweeps in between, switching at random."""
    targets, gammas = plan.schedule.sample(times)
    half = fill * gammas[:, None]
    corners = rng.choice((-1.0, 1.0), size=(len(times), 3))
    sweep = np.sin(np.outer(times, rng.uniform(0.05, 2.0, 3)) + rng.uniform(0, 2 * np.pi, 3))
    choices = [targets + half * corners, targets + half * sweep]
    for ko in plan.keep_outs:
        choices.append(np.clip(np.asarray(ko.center), targets - half, targets + half))
    pick = rng.integers(0, len(choices), size=len(times))
    # hold each choice for a while, as a trajectory would
    pick = np.repeat(pick[:: 7], 7)[: len(times)]
    return np.stack(choices)[pick, np.arange(len(times))]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(NEW_FAMILIES), st.integers(0, 20_000), st.floats(0.01, 0.04))
def test_any_trajectory_inside_the_plans_funnels_satisfies_the_formula_with_the_margin(family, seed, margin):
    task = make_task(family, seed=seed)
    plan = task.plan(PlanConfig(margin=margin))
    dt = 0.05
    times = np.arange(0.0, task.horizon + dt / 2, dt)
    p = _adversarial_trajectory(plan, times, np.random.default_rng(seed))
    p[0] = task.start  # the real start is inside the first funnel by construction
    assert np.all(np.abs(p[0] - plan.schedule.target(0.0)) < plan.schedule.gamma(0.0))
    assert task.formula.robustness(times, {"p": p}) >= margin - 1e-9
    # the worst point of each funnel box, checked analytically too
    for seg in plan.schedule.segments:
        lo, hi = np.asarray(seg.target) - seg.gamma_0, np.asarray(seg.target) + seg.gamma_0
        for ko in plan.keep_outs:
            assert box_distance(ko.center, lo, hi) >= ko.radius + margin - 1e-9


@pytest.mark.parametrize("family", ["avoid", "until"])
def test_the_straight_path_breaks_the_new_families(family):
    """What makes the family: PPC's plain funnels (the obstacle ignored, the corridor's box
    taken as the goal alone) lead the object straight, and the straight path violates the task."""
    for seed in range(20):
        task = make_task(family, seed=seed)
        goal = np.asarray(task.plan().schedule.segments[-1].target)
        dt = 0.05
        times = np.arange(0.0, task.horizon + dt / 2, dt)
        s = np.clip(times / (0.8 * task.horizon * 0.75), 0.0, 1.0)[:, None]
        straight = np.asarray(task.start) + s * (goal - np.asarray(task.start))
        assert task.formula.robustness(times, {"p": straight}) < 0.0


def test_ignoring_the_obstacle_gives_the_plain_reach_funnels():
    task = make_task("avoid", seed=3)
    blind = task.plan(PlanConfig(ignore_keep_outs=True))
    assert blind.keep_outs == () and len(blind.schedule.segments) == 1
    assert len(task.plan().schedule.segments) > 10


def test_a_disjunction_commits_to_the_branch_that_asks_least():
    task = make_task("either", seed=5)
    plan = task.plan()
    branches = task.formula.operands
    demands = [compile_plan(b, task.start).demand for b in branches]
    assert plan.branch == int(np.argmin(demands))
    assert plan.branch_text == str(branches[plan.branch])
    assert len(plan.others) == 1 and "demand" in plan.others[0]
    np.testing.assert_allclose(plan.schedule.target(0.0), branches[plan.branch].operands[0].operand.center)


@pytest.mark.parametrize("family", ["paper", "reach", "sequence", "lift"])
def test_the_fragment_keeps_compile_funnels_schedule(family):
    task = make_task(family, seed=7)
    assert compile_plan(task.formula, task.start).schedule == compile_funnels(task.formula, task.start)
    assert task.schedule() == compile_funnels(task.formula, task.start)


@pytest.mark.parametrize(
    "text, match",
    [
        ("F[0,10](norm(p - [1,0,0.4]) <= 0.1) & F[0,10](norm(v) <= 0.1)", "no sound funnel plan for this conjunct"),
        ("F[0,10](norm(p - [1,0,0.4]) <= 0.1 & norm(p - [0,1,0.4]) <= 0.1)", "no sound funnel plan"),
        ("!(F[0,10](norm(p - [1,0,0.4]) <= 0.1))", "no sound funnel plan"),
        ("F[0,10](norm(p - [1,0,0.4]) <= 0.1) & G[0,10](norm(p - [0.05,0,0.4]) >= 0.2)", "obstacle"),
        ("(p[0] <= 0.3) U[0,10] (norm(p - [1,0,0.4]) <= 0.1)", "outside the corridor"),
        ("(norm(v) <= 2) U[0,10] (norm(p - [1,0,0.4]) <= 0.1)", "box or a union of boxes"),
        ("G[0,10](norm(p - [1,0,0.4]) >= 0.1)", "no goal"),
        ("(F[0,10](norm(v) >= 1)) | (F[0,10](norm(w) >= 1))", "no branch of the disjunction"),
    ],
)
def test_formulas_without_a_sound_plan_are_refused_naming_the_conjunct(text, match):
    with pytest.raises(NoSoundPlanError, match=match):
        compile_plan(parse(text), (0.0, 0.0, 0.4))


def test_the_mixture_draws_every_family_and_each_compiles():
    names = {make_task("mix", seed=s).name for s in range(60)}
    assert names == set(MIX_FAMILIES)
    for s in range(10):
        task = make_task("mix", seed=s)
        assert task.text == make_task(task.name, seed=s).text
        task.plan()


def test_plan_config_refuses_a_tube_with_no_room():
    with pytest.raises(ValueError, match="tube"):
        PlanConfig(tube=0.04, via_bound=0.03, slack=0.02)
    with pytest.raises(ValueError, match="margin"):
        PlanConfig(margin=0.0)


def _side(a, b, p) -> float:
    """Which side of the line a -> b the point p lies on (the sign of the planar cross product)."""
    return float(np.sign((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])))


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(("avoid", "until", "reach", "either")), st.integers(0, 20_000), st.floats(0.1, 0.6),
       st.floats(-0.15, 0.15))
def test_a_plan_from_a_later_state_keeps_the_guarantee_from_then_on(family, seed, fraction, offset):
    """compile_plan(..., start_time=t) from a point off the first plan: the point lies inside the
    new plan's first funnel, the schedule starts at t, and any trajectory that followed the first
    plan's targets before t and keeps inside the new funnels after satisfies the formula with the
    margin."""
    task = make_task(family, seed=seed)
    first = task.plan()
    need = min(g[0] for g in first.goals)
    t = round(fraction * need, 2)
    rng = np.random.default_rng(seed)
    p = first.schedule.target(t) + np.array([offset, -offset, 0.0]) * rng.uniform(0.2, 1.0)
    try:
        plan = compile_plan(task.formula, p, start_time=t)
    except NoSoundPlanError as err:  # too near the obstacle, or outside the corridor, from there
        assert "obstacle" in str(err) or "corridor" in str(err)
        return
    assert plan.schedule.segments[0].t_start == t
    assert np.all(np.abs(p - plan.schedule.target(t)) < plan.schedule.gamma(t))
    dt = 0.05
    times = np.arange(0.0, task.horizon + dt / 2, dt)
    later = _adversarial_trajectory(plan, times, rng)
    earlier = first.schedule.sample(times)[0]
    traj = np.where((times < t)[:, None], earlier, later)
    traj[np.searchsorted(times, t - 1e-9)] = p
    assert task.formula.robustness(times, {"p": traj}) >= PlanConfig().margin - 1e-9


def test_a_plan_from_the_obstacles_other_side_goes_round_that_side():
    for seed in range(10):
        task = make_task("avoid", seed=seed)
        first = task.plan()
        start, goal = np.asarray(task.start), np.asarray(first.goals[0][2])
        o = np.asarray(first.keep_outs[0].center)
        vias = [np.asarray(s.target) for s in first.schedule.segments[1:-1]]
        side = _side(start, goal, vias[len(vias) // 2])
        # 0.35 m out of the start towards the obstacle, 0.45 m to the side the first plan did not take
        along = (o - start) / np.linalg.norm(o - start)
        normal = side * np.array([-along[1], along[0], 0.0])
        p = start + 0.35 * along - 0.45 * normal
        plan = compile_plan(task.formula, p, start_time=4.0)
        middle = [np.asarray(s.target) for s in plan.schedule.segments[:-1]]
        assert _side(start, goal, middle[len(middle) // 2]) == -side


def test_start_time_zero_is_the_plan_of_the_start_and_bad_start_times_are_refused():
    task = make_task("avoid", seed=2)
    assert compile_plan(task.formula, task.start, start_time=0.0).schedule == task.plan().schedule
    need = task.plan().goals[0][0]
    with pytest.raises(NoSoundPlanError, match="being held"):
        compile_plan(task.formula, task.plan().goals[0][2], start_time=need + 1.0)
    reach = make_task("reach", seed=2)  # the fragment, planned from a later time: via-point funnels
    later = compile_plan(reach.formula, reach.start, start_time=3.0)
    assert later.via_points > 0 and later.schedule.segments[0].t_start == 3.0
    assert np.allclose(later.schedule.target(reach.horizon), compile_plan(reach.formula, reach.start).goals[0][2])
    with pytest.raises(ValueError, match="start_time"):
        compile_plan(task.formula, task.start, start_time=-1.0)


@pytest.mark.parametrize("family", ["sequence", "avoid", "until", "either"])
def test_a_plan_from_just_before_a_deadline_is_refused_not_broken(family):
    """Mid-episode, the clock's rounding puts t a hair before a deadline (13.2999... for 13.3): a
    plan from there is refused as NoSoundPlanError (the window is gone), never a schedule error."""
    for seed in range(10):
        task = make_task(family, seed=seed)
        for need, _, center, _, _ in task.plan().goals:
            for t in (need - 1e-15, need - 1e-12):
                with pytest.raises(NoSoundPlanError):
                    compile_plan(task.formula, np.asarray(center) + 0.3, start_time=float(t))


# ------------------------------------------------------------------------------ feasibility
INFEASIBLE = {
    "a goal due before the leader starts": (
        "F[0,0.5](norm(p - [0.3,0,0.4]) <= 0.05) & G[0.5,3](norm(p - [0.3,0,0.4]) <= 0.05)",
        "before the leader starts"),
    "5 m in 5 s": ("F[0,5](norm(p - [5,0,0.4]) <= 0.1) & G[5,8](norm(p - [5,0,0.4]) <= 0.1)",
                   "N of the leader's 16 N"),
    "a 3 m detour round an obstacle in 0.4 s": (
        "F[0,8](norm(p - [0.5,0,0.4]) <= 0.1) & F[8.2,8.6](norm(p - [-2.5,0,0.4]) <= 0.1) & "
        "G[8,9](norm(p - [-1,0,0.4]) >= 0.3)", "infeasible for the team"),
    "a lift the arms cannot push": ("F[0,2](norm(p - [0,0,0.5]) <= 0.03) & G[2,4](norm(p - [0,0,0.5]) <= 0.03)",
                                    "N up of the leader's 1.2 N"),
}


@pytest.mark.parametrize("name", sorted(INFEASIBLE))
def test_an_infeasible_plan_is_refused_with_its_reason(name):
    text, match = INFEASIBLE[name]
    with pytest.raises(NoSoundPlanError, match=match):
        compile_plan(parse(text), (0.0, 0.0, 0.4))


@given(distance=st.floats(0.3, 4.0), angle=st.floats(-np.pi, np.pi), deadline=st.floats(0.7, 12.0),
       force=st.sampled_from([16.0, 64.0]))
@settings(max_examples=60, deadline=None)
def test_generated_deadlines_are_refused_exactly_when_the_team_cannot_make_them(distance, angle, deadline, force):
    """A reach of ``distance`` m by ``deadline``: refused when moving the team's mass there from rest, the
    least any trajectory needs (4 L / S^2 over the settle time), asks more than half the leader's force."""
    from coopenv.stl.planning import TeamLimits

    goal = [distance * np.cos(angle), distance * np.sin(angle), 0.4]
    text = f"F[0,{deadline:.3f}](norm(p - [{goal[0]:.4f},{goal[1]:.4f},0.4]) <= 0.1)"
    team = TeamLimits(force=force)
    config = PlanConfig(team=team)
    length = max(float(np.hypot(goal[0], goal[1])) - (0.1 - config.margin), 0.0)
    seconds = config.settle_fraction * (round(deadline, 3) - config.start_delay)
    asked = team.mass * 4 * length / seconds**2 + team.damping * 2 * length / seconds
    feasible = asked <= team.usable * team.force and 2 * length / seconds <= team.usable * team.max_speed
    if feasible:
        assert compile_plan(parse(text), (0.0, 0.0, 0.4), config).demand <= 1.0
    else:
        with pytest.raises(NoSoundPlanError, match="infeasible for the team"):
            compile_plan(parse(text), (0.0, 0.0, 0.4), config)


@pytest.mark.parametrize("family", ["reach", "sequence", "lift", "avoid", "either", "until", "mix"])
def test_every_family_task_is_feasible_with_room_on_the_training_seeds(family):
    demands = [make_task(family, seed=s).plan(PlanConfig()).demand for s in range(60)]
    assert max(demands) < 1.0 and min(demands) > 0.0


def test_a_funnel_shorter_than_a_control_period_is_refused():
    from coopenv.stl.planning import TeamLimits

    text = "F[0,14](norm(p - [1.2,0,0.4]) <= 0.1) & G[0,15](norm(p - [0.6,0,0.4]) >= 0.1)"
    plan = compile_plan(parse(text), (0.0, 0.0, 0.4))
    shortest = min(b.t_start - a.t_start for a, b in zip(plan.schedule.segments, plan.schedule.segments[1:]))
    with pytest.raises(NoSoundPlanError, match="control period"):
        compile_plan(parse(text), (0.0, 0.0, 0.4), PlanConfig(team=TeamLimits(control_period=shortest * 1.5)))


def test_the_branch_choice_takes_the_most_margin_against_the_team_limits():
    near = "(F[0,10](norm(p - [0.4,0,0.4]) <= 0.1) & G[10,12](norm(p - [0.4,0,0.4]) <= 0.1))"
    far = "(F[0,10](norm(p - [1.2,0,0.4]) <= 0.1) & G[10,12](norm(p - [1.2,0,0.4]) <= 0.1))"
    for text in (f"{near} | {far}", f"{far} | {near}"):
        plan = compile_plan(parse(text), (0.0, 0.0, 0.4))
        assert "0.4, 0, 0.4" in plan.branch_text and 0.0 < plan.demand < 1.0 and "demand" in plan.others[0]


def test_team_limits_refuse_bad_values_by_name():
    from coopenv.stl.planning import TeamLimits

    for field, value in (("mass", 0.0), ("force", -1.0), ("usable", 1.5), ("damping", -0.1), ("control_period", 0.0)):
        with pytest.raises(ValueError, match=field):
            TeamLimits(**{field: value})
    with pytest.raises(TypeError, match="team"):
        PlanConfig(team=16.0)


def test_a_fragment_plan_with_a_funnel_shorter_than_a_control_period_is_refused():
    """The fragment's path (compile_funnels' schedule) passes the same checks as the via-point path."""
    text = ("F[0,5](norm(p - [0.3,0,0.4]) <= 0.1) & G[5,10](norm(p - [0.3,0,0.4]) <= 0.1) & "
            "F[10,10.03](norm(p - [0.31,0,0.4]) <= 0.1)")
    with pytest.raises(NoSoundPlanError, match="shorter than a control period"):
        compile_plan(parse(text), (0.0, 0.0, 0.4))


# ------------------------------------------------------------------------------ re-planning keeps the past
CHOICE = ("(F[0,3](norm(p - [0.15,0,0.4]) <= 0.1) & F[0,12](norm(p - [0.8,0,0.4]) <= 0.1)) | "
          "F[0,12](norm(p - [0.5,0.3,0.4]) <= 0.1)")


def _followed(schedule, times):
    return schedule.sample(times)[0]


def test_a_re_plan_never_takes_a_branch_whose_earlier_goal_was_missed():
    """The plan at t = 0 takes D; the object never went to A (whose window closed at 3 s). Planned
    again at t = 5 from nearer C than D, the branch (A and C) would ask less, but A is lost: the
    re-plan keeps D, with the history as without it, and tracking its targets meets the formula."""
    formula = parse(CHOICE)
    start = np.array([0.0, 0.0, 0.4])
    first = compile_plan(formula, start)
    assert first.branch == 1
    dt = 0.05
    times = np.arange(0.0, 5.0 + dt / 2, dt)
    down = np.clip(times / 2.5, 0.0, 1.0)[:, None] * [0.0, -0.3, 0.0]  # away from A, then towards C
    across = np.clip((times - 2.5) / 2.5, 0.0, 1.0)[:, None] * [0.6, 0.0, 0.0]
    history = (times, start + down + across)
    here = history[1][-1]
    assert np.min(np.linalg.norm(history[1] - [0.15, 0.0, 0.4], axis=1)) > 0.1  # A never visited
    for kwargs in ({"history": history}, {}):
        plan = compile_plan(formula, here, start_time=5.0, **kwargs)
        assert plan.branch == 1, kwargs
    assert any("broken F[0,3]" in o for o in compile_plan(formula, here, start_time=5.0, history=history).others)
    later = np.arange(5.0 + dt, formula.horizon + dt / 2, dt)
    trace = np.vstack([history[1], _followed(compile_plan(formula, here, start_time=5.0, history=history).schedule,
                                             later)])
    assert formula.robustness(np.concatenate([times, later]), {"p": trace}) >= PlanConfig().margin - 1e-9


def test_a_re_plan_may_take_a_branch_whose_past_was_kept():
    """The negative control: the object did visit A in time, so the first branch is alive, and
    from near C it asks less than D: the re-plan takes it, and its targets meet the formula."""
    formula = parse(CHOICE)
    dt = 0.05
    times = np.arange(0.0, 5.0 + dt / 2, dt)
    path = np.where((times < 2.0)[:, None], [0.15, 0.0, 0.4], [0.7, 0.0, 0.4])
    plan = compile_plan(formula, path[-1], start_time=5.0, history=(times, path))
    assert plan.branch == 0
    later = np.arange(5.0 + dt, formula.horizon + dt / 2, dt)
    trace = np.vstack([path, _followed(plan.schedule, later)])
    assert formula.robustness(np.concatenate([times, later]), {"p": trace}) >= PlanConfig().margin - 1e-9


def test_a_re_plan_after_a_deadline_needs_the_past_and_keeps_the_guarantee():
    """sequence: planned again after its first waypoint's window closed. Without the trajectory so
    far it is refused (the waypoint cannot be dropped unseen); with a history that met it, the new
    plan's targets meet the whole formula; with one that missed it, it is refused."""
    for seed in range(5):
        task = make_task("sequence", seed=seed)
        first = task.plan()
        end = first.goals[0][1]
        t = round(end + 0.5, 2)
        if t >= first.goals[1][0] - 0.5:
            continue
        dt = 0.05
        times = np.arange(0.0, t + dt / 2, dt)
        kept = _followed(first.schedule, times)
        here = kept[-1]
        with pytest.raises(NoSoundPlanError, match="give the trajectory so far"):
            compile_plan(task.formula, here, start_time=t)
        plan = compile_plan(task.formula, here, start_time=t, history=(times, kept))
        later = np.arange(t + dt, task.horizon + dt / 2, dt)
        trace = np.vstack([kept, _followed(plan.schedule, later)])
        assert task.formula.robustness(np.concatenate([times, later]), {"p": trace}) >= PlanConfig().margin - 1e-9
        missed = np.tile(task.start, (times.size, 1))
        with pytest.raises(NoSoundPlanError, match="broken"):
            compile_plan(task.formula, here, start_time=t, history=(times, missed))


def test_a_re_plan_can_be_held_to_the_branch_it_committed_to():
    formula = parse(CHOICE)
    dt = 0.05
    times = np.arange(0.0, 5.0 + dt / 2, dt)
    path = np.where((times < 2.0)[:, None], [0.15, 0.0, 0.4], [0.7, 0.0, 0.4])
    assert compile_plan(formula, path[-1], start_time=5.0, history=(times, path), branch=1).branch == 1
    with pytest.raises(ValueError, match="branch"):
        compile_plan(formula, path[-1], start_time=5.0, history=(times, path), branch=2)
    with pytest.raises(ValueError, match="history"):
        compile_plan(formula, path[-1], start_time=5.0, history=(times, path[:, :2]))


def test_a_margin_wider_than_one_branch_leaves_the_other_and_wider_than_all_is_an_error():
    """A margin the goal of one branch cannot hold rules that branch out; one no branch can hold is
    a setting error (MarginError, a ValueError), not a refusal of the formula."""
    from coopenv.stl.planning import MarginError

    text = ("(F[0,8](norm(p - [0.5,0,0.4]) <= 0.02) & G[8,10](norm(p - [0.5,0,0.4]) <= 0.02)) | "
            "(F[0,8](norm(p - [-0.5,0,0.4]) <= 0.1) & G[8,10](norm(p - [-0.5,0,0.4]) <= 0.1))")
    plan = compile_plan(parse(text), (0.0, 0.0, 0.4), PlanConfig(margin=0.05))
    assert plan.branch == 1 and any("margin 0.05 is not below the radius 0.02" in r for r in plan.others)
    with pytest.raises(MarginError, match="margin 0.2 is not below the radius 0.02"):
        compile_plan(parse(text), (0.0, 0.0, 0.4), PlanConfig(margin=0.2))


# ------------------------------------------------------------------ tests with the power to fail

def _mutated(plan, mutation):
    """The plan's schedule with one defect of the kind each clause of the plan check exists for."""
    from dataclasses import replace

    from coopenv.stl.funnels import FunnelSchedule

    segs = list(plan.schedule.segments)
    need, end, center, radius, _ = plan.goals[-1]
    goal = next(i for i, s in enumerate(segs) if np.allclose(s.target, center))
    if mutation == "a funnel shorter than a control period":
        segs.insert(goal, replace(segs[goal - 1], t_start=segs[goal].t_start - 0.01))
    elif mutation == "a funnel within the margin of the obstacle":
        ko = plan.keep_outs[0]
        k = len(segs) // 2
        segs[k] = replace(segs[k], target=tuple(np.add(ko.center, [ko.radius + 0.01, 0.0, 0.0])))
    elif mutation == "a funnel leaving the corridor":
        k = len(segs) // 2
        segs[k] = replace(segs[k], target=(10.0, 10.0, 0.4))
    elif mutation == "the goal's funnel 5 % too wide":
        g = segs[goal]
        segs[goal] = replace(g, gamma_inf=g.gamma_inf * 1.05, gamma_0=max(g.gamma_0, g.gamma_inf * 1.05))
    elif mutation == "another funnel inside the hold":  # for 0.5 s in the middle of the hold, then the goal's again
        middle = (need + end) / 2
        k = max(i for i, s in enumerate(segs) if s.t_start <= middle)
        segs[k + 1:k + 1] = [replace(segs[goal], t_start=middle, target=tuple(np.add(center, [0.5, 0.0, 0.0]))),
                             replace(segs[goal], t_start=middle + 0.5, gamma_0=segs[goal].gamma_inf)]
    return FunnelSchedule(tuple(segs), plan.schedule.horizon)


MUTATIONS = {"a funnel shorter than a control period": ("sequence", "shorter than a control period"),
             "a funnel within the margin of the obstacle": ("avoid", "within the margin of the obstacle"),
             "a funnel leaving the corridor": ("until", "leaves the corridor"),
             "the goal's funnel 5 % too wide": ("reach", "do not hold"),
             "another funnel inside the hold": ("sequence", "another funnel is active")}


@pytest.mark.parametrize("mutation", sorted(MUTATIONS))
def test_each_clause_of_the_plan_check_refuses_the_defect_it_exists_for(mutation):
    """Mutation checks: a sound plan passes the check, and the same plan with one defect is refused
    by the clause that names it (disable a clause and its case here fails)."""
    from coopenv.stl.planning import _verify

    family, match = MUTATIONS[mutation]
    config = PlanConfig()
    plan = make_task(family, seed=1).plan(config)
    args = (plan.goals, plan.keep_outs, plan.stay_ins, config.margin, plan.branch_text, config.team.control_period)
    _verify(plan.schedule, *args)
    with pytest.raises(NoSoundPlanError, match=match):
        _verify(_mutated(plan, mutation), *args)


def _switch_times(plan, horizon, step=1.0 / 240.0):
    """Every physics step to the horizon (the robustness needs a uniform grid), so every segment
    switch and goal time is sampled within one step on either side; checked, not assumed."""
    times = np.arange(0.0, horizon + step / 2, step)
    marks = [s.t_start for s in plan.schedule.segments] + [t for g in plan.goals for t in g[:2]]
    for m in marks:
        k = np.searchsorted(times, m)
        assert (k == 0 or m - times[k - 1] <= step + 1e-9) and (k == len(times) or times[k] - m <= step + 1e-9)
    return times


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(("reach", "sequence", "lift", *NEW_FAMILIES)), st.integers(0, 9_999), st.floats(0.01, 0.04))
def test_trajectories_at_the_funnels_edge_keep_the_margin_at_every_switch(family, seed, margin):
    """Inside the funnels (filled to 0.999) the formula holds with the margin, sampled at every
    physics step, so at every segment switch +- one step."""
    task = make_task(family, seed=seed)
    plan = task.plan(PlanConfig(margin=margin))
    times = _switch_times(plan, task.horizon)
    p = _adversarial_trajectory(plan, times, np.random.default_rng(seed))
    p[0] = task.start
    assert task.formula.robustness(times, {"p": p}) >= margin - 1e-9


@pytest.mark.parametrize("family", ["reach", "sequence", "lift", *NEW_FAMILIES])
def test_negative_control_funnels_filled_to_1_05_lose_the_margin(family):
    """The soundness test's power: the same trajectories at 1.05 of the funnels' width fall short
    of the margin on nearly every task (the plans leave no slack to hide a wider funnel)."""
    config = PlanConfig()
    short = 0
    for seed in range(20):
        task = make_task(family, seed=seed)
        plan = task.plan(config)
        times = _switch_times(plan, task.horizon)
        p = _adversarial_trajectory(plan, times, np.random.default_rng(seed), fill=1.05)
        p[0] = task.start
        short += task.formula.robustness(times, {"p": p}) < config.margin
    assert short >= 18, f"{short} of 20"

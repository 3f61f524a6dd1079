import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coopenv.stl import PAPER_FORMULA, OnlineMonitor, RobustnessReward, make_task, parse

from .strategies import formulas

cases = st.sampled_from([1.0, 0.5]).flatmap(
    lambda dt: st.tuples(st.just(dt), formulas(dt, max_leaves=6), st.integers(0, 2**31 - 1))
)


def _trace(f, dt, seed, extra=3):
    n = int(math.ceil(f.horizon / dt - 1e-9)) + 1 + extra
    p = np.random.default_rng(seed).normal(size=(n, 3))
    return np.arange(n) * dt, p


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases, st.booleans())
def test_interval_contains_offline_robustness_and_collapses(case, force_general):
    dt, f, seed = case
    times, p = _trace(f, dt, seed)
    offline = f.robustness(times, {"p": p})
    mon = OnlineMonitor(f, dt, force_general=force_general)
    for k in range(p.shape[0]):
        lo, hi = mon.update({"p": p[k]})
        assert lo <= offline + 1e-9 and offline <= hi + 1e-9
        assert lo - 1e-9 <= mon.hold <= hi + 1e-9
        if k >= mon.horizon_index:
            assert mon.done
            assert lo == pytest.approx(offline, abs=1e-12) and hi == pytest.approx(offline, abs=1e-12)
            assert mon.hold == pytest.approx(offline, abs=1e-12)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases)
def test_hold_is_the_robustness_of_the_held_completion(case):
    """Phi_k equals the offline robustness of the prefix extended with its last sample."""
    dt, f, seed = case
    times, p = _trace(f, dt, seed, extra=0)
    mon = OnlineMonitor(f, dt)
    for k in range(p.shape[0]):
        mon.update({"p": p[k]})
        held = p.copy()
        held[k + 1 :] = p[k]
        assert mon.hold == pytest.approx(f.robustness(times, {"p": held}), abs=1e-9)


def test_fragment_formulas_use_the_incremental_path():
    assert OnlineMonitor(parse(PAPER_FORMULA), 0.05).incremental
    assert OnlineMonitor(make_task("sequence", seed=1).formula, 0.05).incremental
    assert OnlineMonitor(parse("(p[0] <= 1) U[0,2] (p[1] >= 0) | !F[0,1](v[0] >= 0)"), 0.05).incremental
    assert not OnlineMonitor(parse("G[0,2](F[0,1](p[0] >= 0))"), 0.05).incremental


def test_predicate_bounds_tighten_the_interval():
    """norm(p - c) <= r can never exceed r: the upper end is r before anything is known."""
    mon = OnlineMonitor(parse("F[0,10](norm(p - [1,0,0]) <= 0.5)"), 1.0)
    assert mon.upper == 0.5 and mon.lower == -math.inf
    mon.update({"p": np.array([0.0, 0.0, 0.0])})
    assert mon.lower == pytest.approx(-0.5) and mon.upper == 0.5


@pytest.mark.parametrize("mode", ["dense", "sparse"])
@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(case=cases)
def test_rewards_sum_as_documented(mode, case):
    dt, f, seed = case
    times, p = _trace(f, dt, seed)
    offline = f.robustness(times, {"p": p})
    rew = RobustnessReward(f, dt, mode)
    rew.reset({"p": p[0]})
    start = rew.start_value
    held = np.tile(p[0], (p.shape[0], 1))
    assert start == pytest.approx(f.robustness(times, {"p": held}), abs=1e-9)
    total = 0.0
    n = p.shape[0]
    for k in range(1, n):
        total += rew.step({"p": p[k]}, episode_over=(k == n - 1))
    if mode == "dense":
        assert total == pytest.approx(offline - start, abs=1e-9)
    else:
        assert total == pytest.approx(offline, abs=1e-9)


def test_bad_monitor_input():
    with pytest.raises(ValueError, match="dt"):
        OnlineMonitor(parse("p[0] <= 1"), 0.0)
    with pytest.raises(TypeError):
        OnlineMonitor("p[0] <= 1", 0.1)
    with pytest.raises(ValueError, match="reward mode"):
        RobustnessReward(parse("p[0] <= 1"), 0.1, "discounted")


def _fragment_formula(draw_windows, rng):
    parts = []
    for kind, a, width in draw_windows:
        c = np.round(rng.normal(size=3), 2)
        r = round(float(rng.uniform(0.2, 1.5)), 2)
        parts.append(f"{kind}[{a:g},{a + width:g}](norm(p - [{c[0]:g},{c[1]:g},{c[2]:g}]) <= {r:g})")
    return parse(" & ".join(parts))


fragment_cases = st.tuples(
    st.lists(st.tuples(st.sampled_from("FG"), st.integers(0, 8), st.integers(0, 6)), min_size=1, max_size=4),
    st.integers(0, 2**31 - 1),
)


@settings(max_examples=200, deadline=None)
@given(fragment_cases)
def test_windowed_rewards_telescope_to_the_robustness(case):
    """Psi ends at the offline robustness, starts at a value of the first sample alone, and never
    exceeds the formula's best value; so the windowed rewards sum to rho - Psi_0 like dense's."""
    windows, seed = case
    rng = np.random.default_rng(seed)
    f = _fragment_formula(windows, rng)
    dt = 0.5
    times, p = _trace(f, dt, seed)
    offline = f.robustness(times, {"p": p})
    rew = RobustnessReward(f, dt, "windowed")
    rew.reset({"p": p[0]})
    psi0 = rew._last_windowed
    # Psi_0 is the same for every continuation of the first sample
    other = RobustnessReward(f, dt, "windowed")
    other.reset({"p": p[0]})
    assert other._last_windowed == psi0
    total = sum(rew.step({"p": p[k]}, episode_over=(k == len(p) - 1)) for k in range(1, len(p)))
    assert total == pytest.approx(offline - psi0, abs=1e-9)
    assert rew.windowed.value == pytest.approx(offline, abs=1e-12)


def test_windowed_scores_a_window_by_its_own_samples():
    """Two waypoints in order: heading for the first is rewarded under windowed; under dense the
    far second waypoint binds and the same move is penalised."""
    f = parse("F[0,10](norm(p - [1,0,0]) <= 0.1) & F[10,20](norm(p - [-2,0,0]) <= 0.1)")
    rewards = {}
    for mode in ("dense", "windowed"):
        rew = RobustnessReward(f, 1.0, mode)
        rew.reset({"p": np.zeros(3)})
        rewards[mode] = rew.step({"p": np.array([0.5, 0.0, 0.0])})
    assert rewards["windowed"] == pytest.approx(0.5) and rewards["dense"] < 0
    with pytest.raises(ValueError, match="windowed"):
        RobustnessReward(parse("F[0,1](p[0] >= 0)"), 1.0, "windowed")


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.9, 1.0), st.booleans())
def test_target_potential_telescopes_in_the_discounted_return(seed, gamma, ends):
    """sum_k gamma^k F_k = gamma^T psi(s_T) - psi(s_0), psi(s_T) = 0 at the episode's end: the
    same -psi(s_0) for every policy (Ng et al.'s argument)."""
    from coopenv.stl.shaping import TargetPotential

    task = make_task("sequence", seed=seed % 1000)
    shaping = TargetPotential(task.schedule(), weight=2.0, gamma=gamma)
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, 20.0, 0.5)
    p = np.cumsum(rng.normal(0.0, 0.1, (len(times), 3)), axis=0) + task.start
    shaping.reset(times[0], p[0])
    psi0 = shaping.potential(times[0], p[0])
    total = 0.0
    for k in range(1, len(times)):
        last = k == len(times) - 1
        total += gamma ** (k - 1) * shaping.step(times[k], p[k], episode_over=ends and last)
    end = 0.0 if ends else shaping.potential(times[-1], p[-1])
    assert total == pytest.approx(gamma ** (len(times) - 1) * end - psi0, abs=1e-9)
    assert shaping.potential(times[5], task.schedule().target(times[5])) == 0.0


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.9, 1.0), st.sampled_from(["avoid", "until", "either", "sequence"]))
def test_conjunct_potential_sums_to_the_conjuncts_final_robustness(seed, gamma, family):
    """sum_k gamma^k F_k = gamma^T psi_T - psi_0 for any trace, on formulas beyond the fragment
    too: psi_0 from the start alone, psi_T = w sum_j clip(rho_j) once the horizon has passed."""
    from coopenv.stl.shaping import ConjunctPotential, top_level_conjuncts

    task = make_task(family, seed=seed % 1000)
    dt = 0.5
    n = int(np.ceil(task.formula.horizon / dt)) + 2
    shaping = ConjunctPotential(task.formula, dt, weight=1.5, gamma=gamma, clip=10.0)
    rng = np.random.default_rng(seed)
    p = np.cumsum(rng.normal(0.0, 0.1, (n, 3)), axis=0) + task.start

    def psi(k):
        holds = []
        for c in top_level_conjuncts(task.formula):
            m = OnlineMonitor(c, dt)
            for row in p[: k + 1]:
                m.update({"p": row})
            holds.append(min(max(m.hold, -10.0), 10.0))
        return 1.5 * sum(holds)

    shaping.reset({"p": p[0]})
    total = sum(gamma ** (k - 1) * shaping.step({"p": p[k]}, episode_over=k == n - 1) for k in range(1, n))
    assert total == pytest.approx(gamma ** (n - 1) * psi(n - 1) - psi(0), abs=1e-9)
    times = np.arange(n) * dt
    final = [c.robustness(times, {"p": p}) for c in top_level_conjuncts(task.formula)]
    assert psi(n - 1) == pytest.approx(1.5 * sum(np.clip(final, -10, 10)))


def test_conjunct_potential_charges_the_step_that_enters_an_obstacle():
    """Reach a target past an obstacle: the step into the obstacle costs nothing under ``dense``
    (the far target binds the min) and costs its depth under the conjunct potential."""
    from coopenv.stl.shaping import ConjunctPotential

    f = parse("F[0,10](norm(p - [1,0,0]) <= 0.1) & G[0,10](norm(p - [0.5,0,0]) >= 0.2)")
    start, inside = {"p": np.zeros(3)}, {"p": np.array([0.45, 0.0, 0.0])}
    dense = RobustnessReward(f, 1.0, "dense")
    dense.reset(start)
    shaping = ConjunctPotential(f, 1.0, weight=1.0, gamma=1.0, clip=10.0)
    shaping.reset(start)
    r_dense, r_shaped = dense.step(inside), shaping.step(inside)
    assert r_dense == pytest.approx(0.45)  # the target's margin grew by 0.45, the obstacle is not the min
    # the target conjunct gains 0.45, the obstacle conjunct falls from 0.3 to -0.15
    assert r_shaped == pytest.approx(0.45 - 0.45)
    leave = {"p": np.array([1.0, 0.0, 0.0])}
    assert shaping.step(leave) == pytest.approx(0.55)  # the obstacle's min is kept: no refund for leaving it
    with pytest.raises(ValueError, match="conjunct_potential"):
        ConjunctPotential(f, 1.0, weight=-1.0, gamma=1.0, clip=10.0)

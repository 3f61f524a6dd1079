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
        RobustnessReward(parse("p[0] <= 1"), 0.1, "shaped")

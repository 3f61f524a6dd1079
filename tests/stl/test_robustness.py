import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coopenv.stl import PAPER_FORMULA, F, G, U, norm_ball, parse
from coopenv.stl.formula import Component
from coopenv.stl.windows import sliding_min, until_kernel, window_max, window_min

from .strategies import formulas, rtamt_robustness_signal

_TRACE_ROWS = {  # one strategy a trace length, built once (a fresh one in flatmap is validated on every draw)
    n: st.lists(st.lists(st.floats(-5, 5, allow_nan=False, width=32), min_size=3, max_size=3), min_size=n, max_size=n)
    for n in range(2, 26)
}
traces = (
    st.integers(2, 25)
    .flatmap(_TRACE_ROWS.__getitem__)  # rtamt cannot read a one-sample trace
    .map(lambda rows: np.array(rows, dtype=float))
)


@pytest.mark.slow
@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([1.0, 0.5]).flatmap(lambda dt: st.tuples(st.just(dt), formulas(dt), traces)))
def test_robustness_signal_equals_rtamt(case):
    """The whole robustness signal agrees with rtamt on random nested formulas (cut windows)."""
    dt, f, p = case
    times = np.arange(p.shape[0]) * dt
    ours = f.robustness_signal(times, {"p": p})
    oracle = rtamt_robustness_signal(f, times, p, dt)
    np.testing.assert_allclose(ours, oracle, rtol=0, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=60), st.integers(0, 12), st.integers(0, 12))
def test_window_extrema_match_brute_force(xs, lo, width):
    x = np.array(xs)
    hi = lo + width
    n = len(x)
    ref_min = [x[k + lo : k + hi + 1].min() if k + lo < n else math.inf for k in range(n)]
    ref_max = [x[k + lo : k + hi + 1].max() if k + lo < n else -math.inf for k in range(n)]
    np.testing.assert_array_equal(window_min(x, lo, hi), ref_min)
    np.testing.assert_array_equal(window_max(x, lo, hi), ref_max)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 40).flatmap(
        lambda n: st.tuples(
            st.lists(st.floats(-5, 5, allow_nan=False), min_size=n, max_size=n),
            st.lists(st.floats(-5, 5, allow_nan=False), min_size=n, max_size=n),
        )
    ),
    st.integers(0, 8),
    st.integers(0, 8),
)
def test_until_kernel_matches_its_definition(phipsi, lo, width):
    phi, psi = map(np.array, phipsi)
    hi = lo + width
    n = len(phi)
    ref = []
    for k in range(n):
        best = -math.inf
        for j in range(k + lo, min(k + hi, n - 1) + 1):
            best = max(best, min(psi[j], min(phi[k:j], default=math.inf)))
        ref.append(best)
    np.testing.assert_array_equal(until_kernel(phi, psi, lo, hi), ref)


def paper_trace(dt=1 / 240, duration=350.0):
    times = np.arange(0.0, duration + dt / 2, dt)
    p = np.zeros((times.shape[0], 3))
    p[:, 2] = 0.4
    p[:, 0] = 0.5 * np.sin(times / 40.0)
    return times, p


def test_paper_formula_value():
    """Staying at the start: the robustness is 3 m minus the distance to the farthest target."""
    f = parse(PAPER_FORMULA)
    times = np.arange(0.0, 350.0 + 1e-9, 0.5)
    p = np.tile([0.0, 0.0, 0.4], (times.shape[0], 1))
    expected = 3.0 - max(np.hypot(1, 1), 1.414, np.hypot(1, 1), 1.414, 0.0)
    assert f.robustness(times, {"p": p}) == pytest.approx(expected)


def test_paper_formula_on_a_long_trace_is_fast():
    f = parse(PAPER_FORMULA)
    times, p = paper_trace()
    assert times.shape[0] == 84001
    t = time.perf_counter()
    rho = f.robustness(times, {"p": p})
    assert time.perf_counter() - t < 1.0  # generous: measured ~20 ms (see the bench)
    assert math.isfinite(rho)


def test_composition_in_python_matches_text():
    a = F(0, 55, norm_ball([1, 1, 0.4], 3)) & G(255, 350, norm_ball([0, 0, 0.4], 3))
    b = parse("F[0,55](norm(p - [1,1,0.4]) <= 3) & G[255,350](norm(p - [0,0,0.4]) <= 3)")
    assert a == b
    assert parse(str(a)) == a
    c = U(0, 2, Component("v", 0, 0.2), ~norm_ball([0, 0, 0], 1.0, "w")) | F(1, 2, Component("p", 2, 0.3, upper=False))
    assert parse(str(c)) == c


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: F(5, 1, norm_ball([0, 0, 0], 1)), "b < a"),
        (lambda: G(-1, 2, norm_ball([0, 0, 0], 1)), "negative"),
        (lambda: norm_ball([0, 0, 0], -1.0), "radius"),
        (lambda: norm_ball([0, 0], 1.0), "center"),
        (lambda: Component("q", 0, 1.0), "unknown signal"),
        (lambda: Component("p", 3, 1.0), "index"),
    ],
)
def test_bad_formulas_raise(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_bad_traces_raise():
    f = F(0, 2, norm_ball([0, 0, 0], 1.0)) & G(0, 1, Component("v", 0, 1.0))
    t = np.arange(5) * 0.5
    ok = {"p": np.zeros((5, 3)), "v": np.zeros((5, 3))}
    assert f.robustness(t, ok) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="'v'"):
        f.robustness(t, {"p": np.zeros((5, 3))})
    with pytest.raises(ValueError, match=r"shape \(T, 3\)"):
        f.robustness(t, {"p": np.zeros((5, 2)), "v": np.zeros((5, 3))})
    with pytest.raises(ValueError, match="samples"):
        f.robustness(t, {"p": np.zeros((4, 3)), "v": np.zeros((5, 3))})
    with pytest.raises(ValueError, match="too short"):
        f.robustness(t[:3], {"p": np.zeros((3, 3)), "v": np.zeros((3, 3))})
    with pytest.raises(ValueError, match="uniformly"):
        f.robustness(np.array([0, 0.5, 0.7, 1.5, 2.0]), ok)
    with pytest.raises(ValueError, match="NaN"):
        f.robustness(t, {"p": np.full((5, 3), np.nan), "v": np.zeros((5, 3))})
    with pytest.raises(ValueError, match="holds no sample"):
        F(0.1, 0.2, norm_ball([0, 0, 0], 1.0)).robustness_signal(t, ok)


def test_sliding_min_large_window_is_linear_time():
    x = np.random.default_rng(0).normal(size=200_000)
    t = time.perf_counter()
    sliding_min(x, 50_000)
    assert time.perf_counter() - t < 0.5

"""The formula-generic predicate block (coopenv.stl.features)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import make_task, parse
from coopenv.stl.features import PREDICATE_SIZE, PREDICATE_SLICES, PredicateFeatures, predicate_entries

S = PREDICATE_SLICES


def test_windows_roles_and_signs_follow_the_operators_above_each_predicate():
    f = parse("F[2,5](G[1,3](norm(p - [1,0,0.4]) <= 0.1)) & ((p[0] >= 0) U[4,9] !(norm(p - [0,1,0.4]) >= 0.2))")
    entries = predicate_entries(f)
    got = [(e.kind, e.role, e.opens, e.closes, e.negated) for e in entries]
    assert got == [
        ("half_space", "until_left", 0.0, 9.0, False),
        ("inside_ball", "always", 3.0, 8.0, False),
        ("outside_ball", "until_right", 4.0, 9.0, True),
    ]


def test_rows_hold_margin_gradient_and_times_and_unused_rows_are_zero():
    f = parse("F[0,10](norm(p - [1,0,0.4]) <= 0.1) & G[0,12](norm(p - [0.5,0,0.4]) >= 0.2) & G[0,12](p[1] <= 0.3)")
    feats = PredicateFeatures(f, 4)
    p = np.array([0.0, 0.0, 0.4])
    signals = {"p": p, "eta": np.zeros(3), "v": np.zeros(3), "w": np.zeros(3)}
    block = feats.block(2.0, signals).reshape(4, PREDICATE_SIZE)
    inside, outside, half = block[0], block[1], block[2]
    assert inside[S["mask"]][0] == 1 and inside[S["margin"]][0] == pytest.approx(0.1 - 1.0)
    np.testing.assert_allclose(inside[S["gradient"]], [1.0, 0.0, 0.0])  # towards the target
    np.testing.assert_allclose(outside[S["gradient"]], [-1.0, 0.0, 0.0])  # away from the obstacle
    assert outside[S["margin"]][0] == pytest.approx(0.5 - 0.2)
    assert half[S["margin"]][0] == pytest.approx(0.3) and half[S["gradient"]].tolist() == [0.0, -1.0, 0.0]
    assert inside[S["time_to_open"]][0] == -2.0 and inside[S["time_to_close"]][0] == 8.0
    assert inside[S["role"]].tolist() == [1, 0, 0, 0] and outside[S["role"]].tolist() == [0, 1, 0, 0]
    assert np.all(block[3] == 0.0)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["reach", "sequence", "lift", "avoid", "either", "until", "mix"]), st.integers(0, 10**6),
       st.floats(-2, 2), st.floats(-2, 2))
def test_every_family_fits_twelve_rows_and_each_margin_is_its_predicates_value(family, seed, x, y):
    task = make_task(family, seed=seed)
    feats = PredicateFeatures(task.formula, 12)
    p = np.array([x, y, 0.4])
    block = feats.block(0.0, {"p": p}).reshape(12, PREDICATE_SIZE)
    for row, e in zip(block, feats.entries):
        assert row[S["margin"]][0] == pytest.approx(e.predicate.value_at(p))
        # the gradient points the way the margin grows
        step = 1e-4 * row[S["gradient"]]
        assert e.predicate.value_at(p + step) >= e.predicate.value_at(p) - 1e-12


def test_a_formula_with_more_predicates_than_rows_is_refused():
    with pytest.raises(ValueError, match="predicate_features: the task has 3 predicate occurrences"):
        PredicateFeatures(make_task("avoid", seed=0).formula, 2)

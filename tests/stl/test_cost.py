"""The hard constraints' per-step cost (coopenv.stl.cost) against the formula's own robustness."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import ConstraintCost, make_task, parse

KEEP_OUT = "F[0,10](norm(p - [1,0,0.4]) <= 0.1) & G[2,6](norm(p - [0.5,0,0.4]) >= 0.2)"
CORRIDOR = "((p[0] >= -0.1 & p[0] <= 1.0 & p[1] >= -0.1 & p[1] <= 0.1)) U[0,10] (norm(p - [1,0,0.4]) <= 0.1)"


@settings(max_examples=60, deadline=None)
@given(t=st.floats(0.0, 10.0), x=st.floats(-0.5, 1.5), y=st.floats(-0.5, 0.5))
def test_a_keep_out_costs_exactly_where_its_predicate_fails_inside_its_window(t, x, y):
    cost = ConstraintCost(parse(KEEP_OUT))
    p = np.array([x, y, 0.4])
    inside = np.linalg.norm(p - [0.5, 0.0, 0.4]) < 0.2
    assert cost.step(t, p) == float(inside and 2.0 <= t <= 6.0)


def test_a_corridor_binds_until_its_goal_is_reached_and_no_longer():
    cost = ConstraintCost(parse(CORRIDOR))
    assert cost.constraints == 1
    assert cost.step(0.0, [0.0, 0.0, 0.4]) == 0.0  # inside the corridor
    assert cost.step(1.0, [0.5, 0.3, 0.4]) == 1.0  # out of it before the goal
    assert cost.step(2.0, [1.0, 0.0, 0.4]) == 0.0  # the goal
    assert cost.step(3.0, [0.5, 0.3, 0.4]) == 0.0  # out of it after the goal: free
    cost.reset()
    assert cost.step(3.0, [0.5, 0.3, 0.4]) == 1.0  # a new episode: bound again


def test_the_families_state_their_constraints_and_the_others_none():
    counts = {family: ConstraintCost(make_task(family, seed=1).formula).constraints
              for family in ("reach", "sequence", "lift", "either", "paper", "avoid", "until")}
    assert counts == {"reach": 0, "sequence": 0, "lift": 0, "either": 0, "paper": 0, "avoid": 1, "until": 1}


def test_a_region_costs_only_inside_its_window():
    from coopenv.stl import parse
    from coopenv.stl.cost import ConstraintCost

    cost = ConstraintCost(parse("F[0,20](norm(p - [1,0,0.4]) <= 0.1) & G[5,10](p[0] <= 0.5)"))
    assert cost.constraints == 1
    assert cost.step(2.0, [0.8, 0.0, 0.4]) == 0.0  # before the window
    assert cost.step(6.0, [0.8, 0.0, 0.4]) == 1.0
    assert cost.step(6.5, [0.2, 0.0, 0.4]) == 0.0
    assert cost.step(12.0, [0.8, 0.0, 0.4]) == 0.0  # after it

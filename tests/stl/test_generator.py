"""Random formulas with witnesses (coopenv.stl.generator): the witness satisfies its formula by the
oracle, keeps within the team's limits, and a seed draws one formula."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopenv.stl import Always, And, Component, Eventually, NormBall, Not, Or, Until
from coopenv.stl.generator import INGREDIENTS, GeneratorConfig, witnessed_formula
from coopenv.stl.planning import TeamLimits


def _rtamt_robustness(formula, times, p, dt) -> float:
    """rtamt's robustness at t = 0, each predicate given to it as a signal of its margin."""
    import rtamt

    names: dict = {}

    def text(f) -> str:
        if isinstance(f, (NormBall, Component)):
            return f"({names.setdefault(f, f'm{len(names)}')} >= 0)"
        if isinstance(f, Not):
            return f"(not {text(f.operand)})"
        if isinstance(f, (And, Or)):
            return "(" + (" and " if isinstance(f, And) else " or ").join(text(o) for o in f.operands) + ")"
        if isinstance(f, (Always, Eventually)):
            op = "always" if isinstance(f, Always) else "eventually"
            return f"({op}[{f.a:g},{f.b:g}] {text(f.operand)})"
        if isinstance(f, Until):
            return f"({text(f.left)} until[{f.a:g},{f.b:g}] {text(f.right)})"
        raise TypeError(type(f))

    spec = rtamt.StlDiscreteTimeSpecification()
    spec.spec = text(formula)
    for name in names.values():
        spec.declare_var(name, "float")
    spec.set_sampling_period(dt, "s", 0.1)
    spec.parse()
    data = {"time": [float(t) for t in times]}
    for predicate, name in names.items():
        data[name] = [float(v) for v in predicate.value(p)]
    return float(spec.evaluate(data)[0][1])


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 9_999))
def test_the_witness_satisfies_its_formula_by_the_oracle(seed):
    drawn = witnessed_formula(seed)
    margin = GeneratorConfig().margin
    assert drawn.robustness >= margin - 0.005
    oracle = _rtamt_robustness(drawn.formula, drawn.times, drawn.positions, GeneratorConfig().dt)
    assert oracle == pytest.approx(drawn.robustness, abs=1e-6)
    assert drawn.times[-1] >= drawn.formula.horizon


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 9_999))
def test_the_witness_asks_at_most_its_share_of_the_leaders_force_and_the_bases_speed(seed):
    config = GeneratorConfig()
    drawn = witnessed_formula(seed, config)
    dt, p = drawn.times[1] - drawn.times[0], drawn.positions[:, :2]
    v = np.gradient(p, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    team = config.team
    force = team.mass * np.linalg.norm(a, axis=1) + team.damping * np.linalg.norm(v, axis=1)
    assert force.max() <= 1.05 * config.usable * team.force  # (finite differences of the sampled witness)
    assert np.linalg.norm(v, axis=1).max() <= 1.05 * config.usable * team.max_speed
    # at rest until the leader acts, and at the start's height throughout
    assert np.allclose(drawn.positions[drawn.times <= config.start_delay], config.start)
    assert np.allclose(drawn.positions[:, 2], config.start[2])


def test_a_seed_draws_one_formula_and_the_draws_cover_the_grammar():
    assert witnessed_formula(3).text == witnessed_formula(3).text
    drawn = [witnessed_formula(s) for s in range(120)]
    assert len({d.text for d in drawn}) == len(drawn)
    seen = {i for d in drawn for i in d.ingredients}
    assert seen == set(INGREDIENTS)
    assert max(d.formula.temporal_depth for d in drawn) == 2


def test_a_slower_team_gets_slower_witnesses():
    fast = witnessed_formula(5)
    slow = witnessed_formula(5, GeneratorConfig(team=TeamLimits(force=8.0)))
    assert slow.formula.horizon > fast.formula.horizon


@pytest.mark.parametrize("field, value", [("usable", 0.0), ("usable", 1.5), ("margin", -0.1), ("dt", 0.0),
                                          ("start", (0.0, 0.0))])
def test_bad_settings_are_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        GeneratorConfig(**{field: value})

import pytest
from hypothesis import given, settings

from coopenv.stl import PAPER_FORMULA, And, Eventually, NormBall, STLParseError, parse

from .strategies import formulas


def test_reads_the_paper_formula():
    f = parse(PAPER_FORMULA)
    assert isinstance(f, And) and len(f.operands) == 6
    first = f.operands[0]
    assert isinstance(first, Eventually) and (first.a, first.b) == (0, 55)
    assert first.operand == NormBall("p", (1, 1, 0.4), 3.0)
    assert f.horizon == 350


def test_spaces_and_keywords_are_optional_spellings():
    a = parse("F[0,5](norm(p-[1,0,0.4])<=0.2)&G[5,9](p[2]>=0.3)")
    b = parse("eventually [0, 5] (norm(p - [1, 0, 0.4]) <= 0.2) and always[5,9] (p[2] >= 0.3)")
    assert a == b
    assert parse("!(v[0] <= 0.2)") == parse("not (v[0] <= 0.2)")
    assert parse("(p[0] <= 1) until[0,2] (p[1] >= 0)") == parse("(p[0]<=1) U[0,2] (p[1]>=0)")
    assert parse("norm(w) < 0.5") == parse("norm(w - [0,0,0]) <= 0.5")


@settings(max_examples=300, deadline=None)
@given(formulas(0.5))
def test_text_round_trips(f):
    assert parse(str(f)) == f


@pytest.mark.parametrize(
    "text, position, words",
    [
        ("F[0,55](norm(p - [1,1]) <= 3)", 21, "3 components"),
        ("F[5,1](p[0] <= 1)", 1, "b < a"),
        ("G[-1,2](p[0] <= 1)", 1, "negative"),
        ("F[0,1](q[0] <= 1)", 7, "unknown signal 'q'"),
        ("F[0,1](p[0] <= 1", 16, "expected ')'"),
        ("p[0] <= ", 8, "a number"),
        ("F[0,1] & p[0] <= 1", 7, "expected a predicate"),
        ("p[3] <= 1", 2, "component index"),
        ("norm(p) <= -1", 11, "radius"),
        ("p[0] <= 1 $", 10, "unexpected character"),
        ("", 0, "empty"),
        ("F(0,1)(p[0] <= 1)", 1, "'['"),
        ("p[0] <= 1 p[1] <= 2", 10, "end of the formula"),
    ],
)
def test_malformed_text_names_position_and_expectation(text, position, words):
    with pytest.raises(STLParseError) as info:
        parse(text)
    assert info.value.position == position
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


def test_non_string_raises_type_error():
    with pytest.raises(TypeError):
        parse(3)

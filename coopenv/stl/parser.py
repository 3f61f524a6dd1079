"""A text syntax for STL formulas, parsed by recursive descent.

Grammar (spaces optional; keywords in either spelling)::

    formula   := or
    or        := and (("|" | "or") and)*
    and       := until (("&" | "and") until)*
    until     := unary (("U" | "until") interval unary)?
    unary     := ("!" | "not") unary
               | ("F" | "eventually") interval unary
               | ("G" | "always") interval unary
               | primary
    primary   := "(" formula ")" | "true" | predicate
    predicate := "norm" "(" SIGNAL ("-" vector)? ")" ("<=" | "<" | ">=" | ">") number
               | SIGNAL "[" index "]" ("<=" | "<" | ">=" | ">") number
    interval  := "[" number "," number "]"
    vector    := "[" number "," number "," number "]"
    SIGNAL    := "p" | "eta" | "v" | "w"

Strict and non-strict comparisons have the same robustness. Errors raise :class:`STLParseError`
(a ValueError) giving the position and what was expected.
"""

from __future__ import annotations

import functools
import re

from .formula import SIGNALS, Always, And, Component, Eventually, Formula, NormBall, Not, Or, TrueFormula, Until

__all__ = ["parse", "STLParseError"]


class STLParseError(ValueError):
    """Malformed formula text: ``position`` is the 0-based character offset."""

    def __init__(self, message: str, text: str, position: int):
        caret = text + "\n" + " " * position + "^"
        super().__init__(f"{message} at position {position}:\n{caret}")
        self.position = position
        self.text = text


_TOKEN = re.compile(
    r"\s*(?:(?P<num>[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)|(?P<op><=|>=|[<>&|!()\[\],\-])|(?P<id>[A-Za-z_]\w*))"
)
_KEYWORDS = {
    "F": "F", "eventually": "F",
    "G": "G", "always": "G",
    "U": "U", "until": "U",
    "and": "&", "or": "|", "not": "!",
}


class _Parser:
    def __init__(self, text: str):
        if not isinstance(text, str):
            raise TypeError(f"formula text must be a str, got {type(text).__name__}")
        self.text = text
        self.tokens: list[tuple[str, str, int]] = []
        pos = 0
        while pos < len(text):
            if text[pos:].strip() == "":
                break
            m = _TOKEN.match(text, pos)
            if not m or m.end() == pos:
                bad = pos + len(text[pos:]) - len(text[pos:].lstrip())
                raise STLParseError(f"unexpected character {text[bad]!r}", text, bad)
            start = m.start(m.lastgroup)
            kind = m.lastgroup
            value = m.group(kind)
            if kind == "id" and value in _KEYWORDS:
                kind, value = "op", _KEYWORDS[value]
            self.tokens.append((kind, value, start))
            pos = m.end()
        self.i = 0

    # ------------------------------------------------------------------ token helpers
    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else ("end", "", len(self.text))

    def error(self, expected: str):
        kind, value, pos = self.peek()
        found = "the end of the formula" if kind == "end" else repr(value)
        raise STLParseError(f"expected {expected}, found {found}", self.text, pos)

    def accept(self, value: str) -> bool:
        kind, v, _ = self.peek()
        if kind == "op" and v == value:
            self.i += 1
            return True
        return False

    def expect(self, value: str, expected: str | None = None):
        if not self.accept(value):
            self.error(expected or repr(value))

    def number(self) -> float:
        kind, v, _ = self.peek()
        sign = 1.0
        if kind == "op" and v == "-":
            self.i += 1
            sign = -1.0
            kind, v, _ = self.peek()
        if kind != "num":
            self.error("a number")
        self.i += 1
        return sign * float(v)

    # ------------------------------------------------------------------ grammar
    def parse(self) -> Formula:
        if not self.tokens:
            raise STLParseError("empty formula", self.text, 0)
        f = self.or_()
        if self.peek()[0] != "end":
            self.error("'&', '|', 'U' or the end of the formula")
        return f

    def or_(self):
        parts = [self.and_()]
        while self.accept("|"):
            parts.append(self.and_())
        return parts[0] if len(parts) == 1 else Or(*parts)

    def and_(self):
        parts = [self.until()]
        while self.accept("&"):
            parts.append(self.until())
        return parts[0] if len(parts) == 1 else And(*parts)

    def until(self):
        left = self.unary()
        if self.accept("U"):
            a, b, pos = self.interval()
            right = self.unary()
            return self.build(lambda: Until(a, b, left, right), pos)
        return left

    def interval(self):
        pos = self.peek()[2]
        self.expect("[", "'[' opening a time interval")
        a = self.number()
        self.expect(",", "',' between the interval's bounds")
        b = self.number()
        self.expect("]", "']' closing the time interval")
        return a, b, pos

    def build(self, make, pos):
        try:
            return make()
        except ValueError as exc:
            raise STLParseError(str(exc), self.text, pos) from None

    def unary(self):
        if self.accept("!"):
            return Not(self.unary())
        for op, cls in (("F", Eventually), ("G", Always)):
            if self.accept(op):
                a, b, pos = self.interval()
                operand = self.unary()
                return self.build(functools.partial(cls, a, b, operand), pos)
        return self.primary()

    def primary(self):
        kind, value, pos = self.peek()
        if self.accept("("):
            f = self.or_()
            self.expect(")", "')'")
            return f
        if kind == "id" and value == "true":
            self.i += 1
            return TrueFormula()
        if kind == "id" and value == "norm":
            self.i += 1
            return self.norm_predicate(pos)
        if kind == "id":
            if value not in SIGNALS:
                raise STLParseError(
                    f"unknown signal {value!r} (signals: {', '.join(SIGNALS)})", self.text, pos
                )
            self.i += 1
            return self.component_predicate(value, pos)
        self.error("a predicate, 'true', '(', a temporal operator or '!'")

    def signal(self) -> str:
        kind, value, pos = self.peek()
        if kind != "id":
            self.error("a signal name")
        if value not in SIGNALS:
            raise STLParseError(f"unknown signal {value!r} (signals: {', '.join(SIGNALS)})", self.text, pos)
        self.i += 1
        return value

    def comparison(self) -> bool:
        """True for an upper bound (<=, <), False for a lower bound (>=, >)."""
        for op, upper in (("<=", True), ("<", True), (">=", False), (">", False)):
            if self.accept(op):
                return upper
        self.error("a comparison '<=' or '>='")

    def vector(self):
        self.expect("[", "'[' opening a vector")
        vals = [self.number()]
        while self.accept(","):
            vals.append(self.number())
        pos = self.peek()[2]
        self.expect("]", "']' closing the vector")
        if len(vals) != 3:
            raise STLParseError(f"a vector needs 3 components, got {len(vals)}", self.text, pos)
        return tuple(vals)

    def norm_predicate(self, pos):
        self.expect("(", "'(' after norm")
        sig = self.signal()
        center = (0.0, 0.0, 0.0)
        if self.accept("-"):
            center = self.vector()
        self.expect(")", "')' closing norm(...)")
        upper = self.comparison()
        rpos = self.peek()[2]
        r = self.number()
        return self.build(lambda: NormBall(sig, center, r, inside=upper), rpos)

    def component_predicate(self, sig, pos):
        self.expect("[", "'[' and a component index after the signal")
        kind, value, _ = self.peek()
        if kind != "num" or not value.isdigit() or int(value) > 2:
            self.error("a component index 0, 1 or 2")
        self.i += 1
        self.expect("]", "']' after the component index")
        upper = self.comparison()
        c = self.number()
        return Component(sig, int(value), c, upper=upper)


def parse(text: str) -> Formula:
    """Parse STL text into a :class:`~coopenv.stl.formula.Formula`."""
    return _Parser(text).parse()

"""One set of checks for the numbers that enter coopenv's configs, so they agree on what a number is.

A *number* here is an ``int`` or ``float`` (numpy scalars included) that is finite; ``bool`` is
refused everywhere (``True`` is an ``int`` to Python, never a gain or a count here). Each check
raises ValueError naming the field and the value, and returns the value, so a config's
``__post_init__`` reads as a list of its constraints::

    check_positive("adaptation_gain", self.adaptation_gain)
    check_int("n_followers", self.n_followers, low=0)
"""

from __future__ import annotations

import math
import numbers

__all__ = ["check_number", "check_positive", "check_non_negative", "check_int", "is_number"]


def is_number(value) -> bool:
    """A finite real number that is not a bool."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(float(value)))


def check_number(name: str, value, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False, allow_none: bool = False):
    """``value`` must be a finite number (not a bool) within the bounds given (closed unless
    ``low_open`` / ``high_open``), or None when ``allow_none``."""
    if value is None and allow_none:
        return value
    ok = is_number(value)
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value < high if high_open else value <= high
    if not ok:
        lo = "" if low is None else ("(" if low_open else "[") + f"{low:g}"
        hi = "" if high is None else f"{high:g}" + (")" if high_open else "]")
        where = f" in {lo or '(-inf'}, {hi or 'inf)'}" if (low is not None or high is not None) else ""
        none = " or None" if allow_none else ""
        raise ValueError(f"{name} must be a finite number{where}{none}, got {value!r}")
    return value


def check_positive(name: str, value, *, allow_none: bool = False):
    """A finite number > 0 (not a bool)."""
    if value is None and allow_none:
        return value
    if not (is_number(value) and value > 0):
        raise ValueError(f"{name} must be a positive number{' or None' if allow_none else ''}, got {value!r}")
    return value


def check_non_negative(name: str, value):
    """A finite number >= 0 (not a bool)."""
    if not (is_number(value) and value >= 0):
        raise ValueError(f"{name} must be a non-negative number, got {value!r}")
    return value


def check_int(name: str, value, *, low: int | None = None, allow_none: bool = False):
    """An int (numpy integers included, bool refused), at least ``low`` when given."""
    if value is None and allow_none:
        return value
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if ok and low is not None:
        ok = value >= low
    if not ok:
        what = {None: "an int", 0: "a non-negative int", 1: "a positive int"}.get(low, f"an int >= {low}")
        raise ValueError(f"{name} must be {what}{' or None' if allow_none else ''}, got {value!r}")
    return value

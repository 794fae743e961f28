"""Input checks shared by the library's entry points: a clear error names the value and what is allowed.

    number_in("squat_percent", 95, 80, 130, "%")   # -> 95.0, or ValueError naming field, value, range
    integer_in("budget", 2000, 1)                  # -> 2000 (hi=None: no upper bound)
    one_of("optimizer", "cma", ("cma", "bremermann"))

Each raises `error` (ValueError by default; callers pass their own subclass, e.g. PatternError).
"""
from __future__ import annotations

import math

import numpy as np


def _interval(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"


def is_real(value) -> bool:
    """A finite int or float (numpy's included), not a bool."""
    return (not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))
            and math.isfinite(value))


def number_in(name: str, value, lo: float, hi: float, unit: str = "", *, lo_open: bool = False,
              error: type[Exception] = ValueError) -> float:
    """value as a float if it is a finite number in [lo, hi] ((lo, hi] with lo_open), else `error`."""
    span = _interval(lo, hi, lo_open) + unit
    if not is_real(value):
        raise error(f"{name} = {value!r}: must be a number in {span}")
    if not (lo < value if lo_open else lo <= value) or not value <= hi:
        raise error(f"{name} = {value!r}: out of range, allowed {span}")
    return float(value)


def integer_in(name: str, value, lo: int, hi: int | None = None, *, error: type[Exception] = ValueError) -> int:
    """value as an int if it is an integer (not a bool) in [lo, hi] (hi None: unbounded), else `error`."""
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, np.integer)) \
        and lo <= value and (hi is None or value <= hi)
    if not ok:
        what = f"a positive integer" if lo == 1 and hi is None else \
            f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
        raise error(f"{name} = {value!r}: must be {what}")
    return int(value)


def one_of(name: str, value, allowed, *, error: type[Exception] = ValueError):
    """value if it is one of `allowed`, else `error` listing them."""
    if value not in allowed:
        raise error(f"{name} = {value!r}: allowed {' | '.join(map(str, allowed))}")
    return value

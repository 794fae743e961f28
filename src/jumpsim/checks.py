"""Input checks shared by the library's entry points: a clear error names the value and what is allowed."""
from __future__ import annotations

import math

import numpy as np


def number_in(name: str, value, lo: float, hi: float, unit: str = "") -> float:
    """value as a float if it is a finite number in [lo, hi], else ValueError naming name and range."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: must be a number in [{lo:g}, {hi:g}]{unit}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} = {value!r}: out of range, allowed [{lo:g}, {hi:g}]{unit}")
    return float(value)

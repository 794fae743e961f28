"""What an optimizer searches: every pattern parameter, or the amplitudes of one motor program.

    FULL.pattern(x)                       # x: the 39 numbers of Pattern.vector(), in Pattern.bounds()
    CMJ_FULL.pattern(x)                   # a countermovement jump's 52 (CountermovementPattern)
    MotorProgram(maximal).pattern(gains)  # gains: (monoarticular, biarticular) amplitudes, in [0, 1]
    MotorProgram(maximal_cmj).pattern(x)  # a countermovement jump's: the two gains and a switch-on shift (s)
    space.bounds(), space.size, space.describe(x)  # what the optimizers and the provenance need

People jump lower than they can with the maximal jump's relative timing and lower amplitudes, the
biarticular muscles' reduced most (van Zandwijk et al. 2000, MSSE 32:477, who simulated sub-maximal
jumps the same way: the optimal maximal pattern with its amplitudes adapted). That is a generalized
motor program (Schmidt 1975) whose parameters are amplitudes: MotorProgram keeps the maximal
pattern's onsets and offsets and scales its magnitudes by one gain for the monoarticular and one for
the biarticular groups (van Zandwijk's distinction), so the search decides how the two share the cut.

A countermovement jump's program has a third parameter, the switch-on time: every onset and offset
moved by one shift (within SHIFT_RANGE_S; the releases stay), the relative timing of the push kept
(a motor program's duration or start is one of its parameters, Schmidt 1975). Without it a lower
jump cannot keep its dip: lower amplitudes brake the fall less, and with the maximal pattern's 80 %
height the dip went 2.1 cm deeper than asked (docs/cmj.md).
"""
from __future__ import annotations

import numpy as np

from jumpsim.model import PATTERN_GROUPS
from jumpsim.pattern import CountermovementPattern, Pattern

BIARTICULAR = ("RECTF", "HAMST", "GASTR")  # hip and knee, knee and ankle; the others cross one joint
# (the ankle and subtalar joints counted as one)
GAIN_NAMES = ("monoarticular", "biarticular")
SHIFT_RANGE_S = (-0.1, 0.1)  # a countermovement jump's switch-on shift (MotorProgram)


class FullSpace:
    """The pattern parameters themselves: a squat jump's 39 or a countermovement jump's 52 (`kind`)."""
    name = "free"

    def __init__(self, kind: type[Pattern] = Pattern):
        self.kind = kind
        self.size = kind.size()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.kind.bounds()

    def pattern(self, x) -> Pattern:
        lower, upper = self.bounds()
        # optimizers keep inside the bounds; the clip only removes rounding at the bounds
        return self.kind.from_vector(np.clip(x, lower, upper))

    def describe(self, x) -> dict:
        return {}


FULL = FullSpace()
CMJ_FULL = FullSpace(CountermovementPattern)


class MotorProgram:
    """A pattern's timing kept, its magnitudes scaled by a monoarticular and a biarticular gain; a
    countermovement jump's also its onsets and offsets shifted by one time (s)."""
    name = "maximal"
    biarticular = np.array([g in BIARTICULAR for g in PATTERN_GROUPS])

    def __init__(self, program: Pattern):
        self.program = program
        self.shifts = program.motion == "cmj"
        self.size = len(GAIN_NAMES) + (1 if self.shifts else 0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lower, upper = np.zeros(len(GAIN_NAMES)), np.ones(len(GAIN_NAMES))
        if self.shifts:
            lower, upper = np.append(lower, SHIFT_RANGE_S[0]), np.append(upper, SHIFT_RANGE_S[1])
        return lower, upper

    def _clipped(self, x) -> np.ndarray:
        lower, upper = self.bounds()
        return np.clip(np.asarray(x, float), lower, upper)

    def pattern(self, x) -> Pattern:
        x = self._clipped(x)
        mono, bi = x[:2]
        scaled = self.program.with_magnitude(self.program.magnitude * np.where(self.biarticular, bi, mono))
        return scaled.switched_on_later(x[2]) if self.shifts else scaled

    def describe(self, x) -> dict:
        x = self._clipped(x)
        out = {"gains": dict(zip(GAIN_NAMES, (float(g) for g in x[:2])))}
        return out | ({"shift_s": float(x[2])} if self.shifts else {})

    def start(self, gain: float) -> np.ndarray:
        """The start of a search: both gains at `gain`, no shift."""
        return np.append(np.full(len(GAIN_NAMES), gain), [0.0] if self.shifts else [])

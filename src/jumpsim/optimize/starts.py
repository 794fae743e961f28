"""Where a search starts: the shipped grid's maximal cells, blends of two of them, or a naive squat jump;
a countermovement jump's: a naive one (the squat jump's pattern, switched on as the body falls).

    pattern, label = default_max_start(squat, objective)   # the best-scoring candidate from this squat
    shipped_max_pattern(100.0)                             # the grid's cell squat100_height100
    pattern, label = default_cmj_start(depth, objective)   # the best-scoring naive countermovement jump
    pattern, label = depth_matched(cmj, objective, "p.json")   # its best-scoring switch-on shift
"""
from __future__ import annotations

import numpy as np

from jumpsim import shipped
from jumpsim.model import PATTERN_GROUPS
from jumpsim.pattern import CountermovementPattern, Pattern
from jumpsim.ranges import SQUAT_RANGE
from jumpsim.train.spec import cell_name

BLEND_WEIGHTS = (0.25, 0.5, 0.75)  # of the upper bracketing squat's pattern in a start candidate
NAIVE_LABEL = "naive squat jump"
NAIVE_CMJ_LABEL = "naive countermovement jump"
NAIVE_LABELS = (NAIVE_LABEL, NAIVE_CMJ_LABEL)  # starts from which a search takes large first steps
# The naive countermovement jump: the groups that cross the hip let go first and the knee's and ankle's
# extensors CMJ_LAGS_S later, so the trunk folds forward as the knees bend (released all at once, the
# knees fold first and the trunk stays upright: 18 deg of lean at the bottom, the squat's 42; docs/cmj.md);
# then the squat jump's pattern, switched on one of CMJ_SHIFTS_S after the first release.
CMJ_LATE_GROUPS = ("VASTI", "GASTR", "SOLEU", "OPFLE")
CMJ_LAGS_S = (0.05, 0.1, 0.15)
CMJ_SHIFTS_S = tuple(round(0.2 + 0.0025 * i, 4) for i in range(161))
# A given countermovement jump (a neighbouring depth's maximal one) moved to another depth: its
# switch-on shifted by each of these (s), the releases kept
CMJ_MATCH_SHIFTS_S = tuple(round(-0.15 + 0.005 * i, 3) for i in range(61))
# A naive hand-made squat jump (extensors switched on together, plantar flexors 50 ms later, rectus
# femoris late): the start of a maximal-jump optimization where the package ships no maximal pattern,
# and of the searches that make the shipped ones and the benchmark.
NAIVE_START = {  # group: (onset s, offset s, magnitude)
    "GMAXI": (0.00, 0.35, 1.0), "GMEDI": (0.00, 0.30, 0.3), "GMINI": (0.00, 0.30, 0.3),
    "ADDLO": (0.00, 0.30, 0.2), "ADDMA": (0.00, 0.30, 0.8), "ADDBR": (0.00, 0.30, 0.2),
    "HEXRO": (0.00, 0.30, 0.6), "RECTF": (0.15, 0.35, 0.6), "HAMST": (0.00, 0.30, 1.0),
    "VASTI": (0.00, 0.35, 1.0), "GASTR": (0.05, 0.40, 1.0), "SOLEU": (0.05, 0.40, 1.0),
    "OPFLE": (0.05, 0.40, 1.0),
}


def naive_start() -> Pattern:
    return Pattern.from_dict({"muscles": {g: dict(zip(("onset_s", "offset_s", "magnitude"), v))
                                          for g, v in NAIVE_START.items()}})


def shipped_max_pattern_name(squat_percent: float) -> str:
    """The label of the shipped maximal pattern of a squat: its grid cell's name."""
    return cell_name(squat_percent, 100.0)


def shipped_max_pattern(squat: float) -> Pattern | None:
    """The shipped grid's maximal pattern of this squat, or None."""
    doc = shipped.shipped_cell(squat, 100.0)
    return None if doc is None else Pattern.from_dict(doc)


def _candidates(squat: float) -> list[tuple[np.ndarray, str]]:
    """The shipped maximal patterns, nearest squat first, and between the two shipped squats around
    this one, blends of their patterns (each parameter (1 - w) x the lower one's + w x the upper one's)."""
    found = [(s, p) for s in shipped.shipped_max_squats() if (p := shipped_max_pattern(s)) is not None]
    found.sort(key=lambda sp: (abs(sp[0] - squat), abs(sp[0] - 100.0)))
    candidates = [(p.vector(), shipped_max_pattern_name(s)) for s, p in found]
    below = max((sp for sp in found if sp[0] < squat), default=None, key=lambda sp: sp[0])
    above = min((sp for sp in found if sp[0] > squat), default=None, key=lambda sp: sp[0])
    if below is not None and above is not None:
        (s0, p0), (s1, p1) = below, above
        candidates += [((1 - w) * p0.vector() + w * p1.vector(),
                        f"{1 - w:g} x {shipped_max_pattern_name(s0)} + {w:g} x {shipped_max_pattern_name(s1)}")
                       for w in BLEND_WEIGHTS]
    return candidates


def default_max_start(squat: float, objective) -> tuple[Pattern, str]:
    """The start of a maximal-jump search: the candidate (_candidates) that scores best from this
    squat under `objective` (one batch of simulations; on a tie the first); the naive squat jump if
    none is shipped. The nearest squat's pattern alone can be a poor start and a blend a good one:
    a pattern optimal from one squat can take off from its neighbour with the hip still flexed."""
    candidates = _candidates(squat)
    if not candidates:
        return naive_start(), NAIVE_LABEL
    x, label = candidates[_best_scoring([x for x, _ in candidates], objective)]
    return Pattern.from_vector(x), label


def _best_scoring(vectors, objective) -> int:
    """The index of the pattern vector that scores best under `objective`, in one batch of
    simulations (argmin: on a tie the first)."""
    return int(np.argmin(objective(np.array(vectors))))


def naive_cmj(base: Pattern, shift_s: float, lag_s: float) -> CountermovementPattern:
    """A naive countermovement jump: the groups released at 0 s, CMJ_LATE_GROUPS at `lag_s`, then the
    squat jump's pattern `base` switched on `shift_s` after 0 s (its times clipped to the
    countermovement jump's range)."""
    lo, hi = CountermovementPattern.TIME_RANGE_S
    release = np.array([lag_s if g in CMJ_LATE_GROUPS else 0.0 for g in PATTERN_GROUPS])
    return CountermovementPattern(release=release, onset=np.clip(base.onset + shift_s, lo, hi),
                                  offset=np.clip(base.offset + shift_s, lo, hi), magnitude=base.magnitude.copy())


def default_cmj_start(depth_percent: float, objective) -> tuple[CountermovementPattern, str]:
    """The start of a maximal countermovement-jump search: of the naive countermovement jumps
    (naive_cmj) of the shipped maximal squat jump from the squat nearest the depth, at each of
    CMJ_LAGS_S and CMJ_SHIFTS_S, the one that scores best under `objective` (which holds the depth to
    reach; one batch of simulations; on a tie the first). The later the switch-on, the deeper the dip."""
    squat = min(max(5.0 * round(depth_percent / 5.0), SQUAT_RANGE[0]), SQUAT_RANGE[1])
    base = shipped_max_pattern(squat) or naive_start()
    timings = [(lag, shift) for lag in CMJ_LAGS_S for shift in CMJ_SHIFTS_S]
    candidates = [naive_cmj(base, shift, lag) for lag, shift in timings]
    best = _best_scoring([c.vector() for c in candidates], objective)
    lag, shift = timings[best]
    return candidates[best], (f"{NAIVE_CMJ_LABEL}: the knee and ankle extensors released {lag:g} s after the "
                              f"others, {shipped_max_pattern_name(squat)} switched on at {shift:g} s")


def depth_matched(pattern: CountermovementPattern, objective, label: str) -> tuple[CountermovementPattern, str]:
    """Of `pattern` switched on later by each of CMJ_MATCH_SHIFTS_S (0 among them), the one that
    scores best under `objective` (which holds the depth to reach; one batch of simulations; on a tie
    the first): a countermovement jump from one depth made a start for another, whose dip the
    switch-on time sets."""
    candidates = [pattern.switched_on_later(shift) for shift in CMJ_MATCH_SHIFTS_S]
    best = _best_scoring([c.vector() for c in candidates], objective)
    shift = CMJ_MATCH_SHIFTS_S[best]
    return candidates[best], label if shift == 0 else f"{label}, switched on {1000 * shift:+.0f} ms"

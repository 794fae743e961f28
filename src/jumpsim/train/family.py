"""How smooth a grid is: the change of each pattern parameter from one cell to the next.

    table = parameter_steps(store)   # per parameter: the largest change between neighbouring cells
    worst = largest_step(store)      # (change, parameter, cell a, cell b)

Changes are normalised (fractions of each parameter's range), between neighbouring squats at the
same height and neighbouring heights at the same squat. A network interpolates between cells: a
family whose parameters jump from one cell to the next is several families, and the network would
fly jumps between unrelated solutions. A parameter of a muscle that is hardly excited (magnitude
below SILENT) does not change the jump, so its onset and offset are left out of the measure.
"""
from __future__ import annotations

import numpy as np

from jumpsim.model import PATTERN_GROUPS
from jumpsim.pattern import Pattern
from jumpsim.train.network import OUTPUTS, scale_outputs
from jumpsim.train.store import GridStore

SILENT = 0.02  # magnitude below which a muscle's timing does not matter


def _normalised(doc: dict) -> np.ndarray:
    return scale_outputs(Pattern.from_dict(doc).vector())[0]


def _step(a: dict, b: dict) -> np.ndarray:
    """|change| per parameter between two cells; the timing of a muscle silent in both counts 0."""
    za, zb = _normalised(a), _normalised(b)
    n = len(PATTERN_GROUPS)
    silent = (za[2 * n:] < SILENT) & (zb[2 * n:] < SILENT)
    change = np.abs(zb - za)
    change[:n][silent] = 0.0
    change[n:2 * n][silent] = 0.0
    return change


def neighbour_pairs(store: GridStore):
    """(cell a, cell b) for every pair of neighbouring cells of the grid."""
    squats, heights = store.spec.squats, store.spec.heights
    for h in heights:
        for s0, s1 in zip(squats, squats[1:]):
            yield store.spec.cell(s0, h), store.spec.cell(s1, h)
    for s in squats:
        for h0, h1 in zip(heights, heights[1:]):
            yield store.spec.cell(s, h0), store.spec.cell(s, h1)


def steps(store: GridStore, heights=None):
    """(cell a, cell b, change per parameter) for every neighbouring pair (both at `heights` if given)."""
    cells = store.cells()
    for a, b in neighbour_pairs(store):
        if heights is None or all(cells[c]["provenance"]["height_percent"] in heights for c in (a, b)):
            yield a, b, _step(cells[a], cells[b])


def parameter_steps(store: GridStore, heights=None) -> dict[str, float]:
    """Per parameter, the largest change between neighbouring cells."""
    worst = np.zeros(len(OUTPUTS))
    for _, _, change in steps(store, heights):
        worst = np.maximum(worst, change)
    return dict(zip(OUTPUTS, worst.tolist()))


def largest_step(store: GridStore, heights=None) -> tuple[float, str, str, str]:
    """The largest change of any parameter between neighbouring cells: (change, parameter, a, b)."""
    best = (0.0, "", "", "")
    for a, b, change in steps(store, heights):
        i = int(np.argmax(change))
        if change[i] > best[0]:
            best = (float(change[i]), OUTPUTS[i], a, b)
    return best

"""The results the package ships (src/jumpsim/data): the training grid of optimal patterns and the
network fitted to it. The grid is the one source of optimal patterns: the example jump, the starts of
`jumpsim optimize` and the network all come from its cells.

    example_pattern()                  # the maximal jump from the typical squat: cell (100 %, 100 %)
    example_pattern_file()             # the same with its provenance (a PatternFile)
    shipped_cell(95, 80)               # a cell's pattern file (dict), or None
    shipped_grid()                     # the GridStore (checked against the model)
    NETWORK                            # the path of the shipped network's weights
    shipped_cell(95, 80, "cmj"), shipped_grid(motion="cmj"), NETWORKS["cmj"]   # the countermovement jump's
"""
from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

from jumpsim.pattern import Pattern, PatternFile
from jumpsim.ranges import DEFAULT_MOTION, TYPICAL_SQUAT
from jumpsim.train.spec import cell_name
from jumpsim.train.store import GridStore, read_result

DATA = Path(str(resources.files("jumpsim.data")))
GRIDS = {"sj": DATA / "grid", "cmj": DATA / "grid_cmj"}                     # by motion
NETWORKS = {"sj": DATA / "network.json", "cmj": DATA / "network_cmj.json"}
GRID, NETWORK = GRIDS[DEFAULT_MOTION], NETWORKS[DEFAULT_MOTION]


def shipped_grid(check_model: bool = True, motion: str = DEFAULT_MOTION) -> GridStore:
    return GridStore.open(GRIDS[motion], check_model=check_model)


def shipped_cell(start_percent: float, height_percent: float, motion: str = DEFAULT_MOTION) -> dict | None:
    """The shipped cell's pattern file (at a squat, or a countermovement jump's depth), or None where
    the grid has no such cell."""
    path = GRIDS[motion] / "cells" / f"{cell_name(start_percent, height_percent, motion)}.json"
    return read_result(path) if path.is_file() else None


@functools.cache
def example_pattern_file() -> PatternFile:
    """The maximal jump from the typical squat, its cell's file (what `jumpsim simulate` runs by default)."""
    return PatternFile.from_dict(shipped_cell(TYPICAL_SQUAT, 100.0))


def example_pattern() -> Pattern:
    return example_pattern_file().pattern


def shipped_max_squats() -> list[float]:
    """The squats the grid has a maximal cell for."""
    return sorted(float(f.stem[len("squat"):-len("_height100")]) for f in (GRID / "cells").glob("*_height100.json"))

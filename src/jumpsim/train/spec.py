"""What a training grid is: its squats and heights and how each cell is optimized.

    spec = GridSpec.parse(squats="80:130:5", heights="50:100:5")   # 11 x 11 = 121 cells
    spec.cells(), spec.origin, spec.digest()
    GridSpec.parse(squats="80:120:5", motion="cmj")  # a countermovement jump's grid: its depths

A grid is of one motion (ranges.MOTIONS). Its first axis is the start: the squat jump's start squat,
or the countermovement jump's depth (its lowest BCM on the squat's scale); `squats` holds either
(spec.start_name says which). Everything below holds for both.

The maximal cells (height 100%) are one family, continued outwards from the origin (the squat
nearest the typical 100%): the origin is the best of `origin_seeds` CMA-ES runs from the naive squat
jump and, if given, one run refining `origin_start` (a pattern vector: e.g. a previous model's
optimum, so that a rebuild inherits the search effort that found it); every other maximal cell
starts from its inner neighbour's pattern with small steps, pulled towards it by `pull_m`
(objectives.Pull), so that neighbouring cells stay in one basin and the parameters that do not
change the jump keep their neighbour's values. Every maximal cell keeps its flight rotation
`rotation_margin_deg` inside the form limit: the optimum sits at the limit, and the network's patterns
between two cells at it turn a little more than either. A lower cell keeps its squat's
maximal timing and chooses the two amplitude gains of least effort (space.MotorProgram), continued
from the next higher height's gains with small steps: least effort is flat along the target height's
curve in the two gains, and a search from (h/100, h/100) ends anywhere along it.

With maximal_start "naive" every maximal cell is instead searched on its own from the naive start,
as an origin run is (a countermovement jump: its approach, then its depth held), with
maximal_budget simulations and restarts, and none waits for another: the countermovement jump's
continued family fell 2-9 cm under what a search of its own finds (docs/cmj.md).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass

import numpy as np

from jumpsim.checks import integer_in, number_in
from jumpsim.checks import one_of
from jumpsim.ranges import DEFAULT_MOTION, HEIGHT_RANGE, MOTIONS, SQUAT_RANGE, START_RANGES, TYPICAL_SQUAT
from jumpsim.pattern import PATTERN_TYPES

START_NAMES = {"sj": "squat", "cmj": "depth"}             # what its cells' names call it
MAXIMAL_STARTS = ("neighbour", "naive")


def parse_range(name: str, text: str, lo: float, hi: float) -> tuple[float, ...]:
    """"80:130:5" (first:last:step, inclusive) or "80,95,130" -> the sorted values, each in [lo, hi]."""
    try:
        if ":" in text:
            first, last, step = (float(v) for v in text.split(":"))
            if step <= 0 or last < first:
                raise ValueError
            values = np.arange(round((last - first) / step) + 1) * step + first
        else:
            values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{name} = {text!r}: must be FIRST:LAST:STEP (e.g. 80:130:5) or a comma-separated "
                         f"list of numbers in [{lo:g}, {hi:g}]") from None
    values = sorted({round(number_in(name, float(v), lo, hi), 9) for v in values})
    return tuple(values)


@dataclass(frozen=True)
class GridSpec:
    squats: tuple[float, ...] | None = None  # default: every 5 % of the motion's range (START_RANGES)
    heights: tuple[float, ...] = tuple(float(h) for h in range(50, 101, 5))
    origin_seeds: tuple[int, ...] = (0, 1, 2)
    origin_budget: int = 8000     # simulations of each origin run
    origin_start: tuple[float, ...] | None = None   # a pattern vector the origin also refines
    maximal_budget: int = 3000    # of each continued maximal cell
    lower_budget: int = 600       # of each lower cell (two gains)
    pull_m: float = 0.02          # apex (m) per unit squared normalised distance from the neighbour
    rotation_margin_deg: float = 1.0  # the maximal cells' flight rotation this far inside its form limit
    seed: int = 0                 # of every cell but the origin's runs
    checkpoint_every: int = 200   # simulations between a task's checkpoints
    motion: str = DEFAULT_MOTION  # of every cell (the first axis: squats, or a countermovement jump's depths)
    maximal_start: str = "neighbour"  # of a maximal cell but the origin: its inner neighbour, or "naive"

    def __post_init__(self):
        one_of("motion", self.motion, MOTIONS)
        one_of("maximal_start", self.maximal_start, MAXIMAL_STARTS)
        lo, hi = START_RANGES[self.motion]
        if self.squats is None:
            object.__setattr__(self, "squats", tuple(float(s) for s in np.arange(lo, hi + 1.0, 5.0)))
        for start in self.squats:
            number_in(f"{self.start_name}s", start, lo, hi, " %")
        if 100.0 not in self.heights:
            raise ValueError(f"heights = {list(self.heights)}: must include 100 (the maximal cells the lower "
                             "ones scale)")
        for name in ("origin_budget", "maximal_budget", "lower_budget", "checkpoint_every"):
            integer_in(name, getattr(self, name), 1)
        from jumpsim.optimize.request import MAX_ROTATION_MARGIN_DEG  # here: optimize imports the shipped grid
        number_in("rotation_margin_deg", self.rotation_margin_deg, 0.0, MAX_ROTATION_MARGIN_DEG, " deg")
        if not self.origin_seeds and self.origin_start is None:
            raise ValueError("origin_seeds: at least one seed, or an origin_start")
        if self.origin_start is not None:
            PATTERN_TYPES[self.motion].from_vector(self.origin_start)  # a PatternError names what is wrong

    @property
    def start_name(self) -> str:
        return START_NAMES[self.motion]

    def start_fields(self, start: float) -> dict:
        """A Request's fields for a cell at this start (request.Request)."""
        return {"motion": "cmj", "depth_percent": start} if self.motion == "cmj" else {"squat_percent": start}

    def cell(self, start: float, height: float) -> str:
        """The name of the cell at (start, height)."""
        return cell_name(start, height, self.motion)

    @classmethod
    def parse(cls, squats: str | None = None, heights: str | None = None, **options) -> "GridSpec":
        """From range texts (parse_range); squats are a countermovement jump grid's depths."""
        if squats is not None:
            motion = options.get("motion", DEFAULT_MOTION)
            options["squats"] = parse_range(f"{START_NAMES.get(motion, 'squat')}s", squats,
                                            *START_RANGES.get(motion, SQUAT_RANGE))
        if heights is not None:
            options["heights"] = parse_range("heights", heights, *HEIGHT_RANGE)
        return cls(**options)

    @property
    def origin(self) -> float:
        """The squat the maximal family starts from: the one nearest the typical squat."""
        return min(self.squats, key=lambda s: (abs(s - TYPICAL_SQUAT), s))

    def cells(self) -> list[tuple[float, float]]:
        return [(s, h) for s in self.squats for h in self.heights]

    def inner_neighbour(self, squat: float) -> float | None:
        """The next squat towards the origin (None for the origin)."""
        i, o = self.squats.index(squat), self.squats.index(self.origin)
        return None if i == o else self.squats[i + 1 if i < o else i - 1]

    def to_dict(self) -> dict:
        """Its fields, but the motion and maximal_start at their defaults (a grid's digest is the one
        it had before they were added)."""
        doc = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        for name, default in (("motion", DEFAULT_MOTION), ("maximal_start", MAXIMAL_STARTS[0])):
            if doc[name] == default:
                del doc[name]
        return doc

    @classmethod
    def from_dict(cls, doc: dict) -> "GridSpec":
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in doc.items()})

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:12]


def cell_name(start: float, height: float, motion: str = DEFAULT_MOTION) -> str:
    """A cell's name: squat95_height80, or a countermovement jump's depth95_height80."""
    return f"{START_NAMES[motion]}{start:g}_height{height:g}"

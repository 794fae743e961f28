"""What an optimization is asked for: the validated inputs of `optimize`, checked in one place.

    request = Request(squat_percent=95, height_percent=60, seed=1)   # ValueError naming a bad field
    Request(motion="cmj", depth_percent=95, height_percent=100)       # a countermovement jump
    request.maximal_stage()   # the maximal jump from the same squat, which a lower jump scales

A Request is a plain frozen value (picklable), so a grid of them can be sent to worker processes.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from jumpsim.checks import integer_in, number_in, one_of
from jumpsim.optimize.objectives import DEFAULT_EFFORT, check_effort
from jumpsim.optimize.optimizers import OPTIMIZERS
from jumpsim.pattern import Pattern
from jumpsim.ranges import DEFAULT_MOTION, HEIGHT_RANGE, MOTIONS, SQUAT_RANGE, motion_start
from jumpsim.simulate import DURATIONS_S, MAX_DURATION_S

TIMINGS = ("maximal", "free")  # of a target-height search: the maximal pattern's motor program, or free
DEFAULT_TIMING = "maximal"
DEFAULT_BUDGET = 2000
DEFAULT_CHECKPOINT_EVERY = 200
MIN_DURATION_S = 0.05
MAX_FLIGHT_HEIGHT_M = 3.0
MAX_ROTATION_MARGIN_DEG = 5.0


@dataclass(frozen=True)
class Request:
    """An optimal pattern from a `squat_percent` start (80..130; default 100) for a jump of
    `height_percent` (50..100) of the maximal one; with motion "cmj", of a countermovement jump from
    standing whose lowest BCM is `depth_percent` on the squat's scale (80..120; default 100), and
    no squat_percent. `duration` defaults to the motion's (simulate.DURATIONS_S).

    optimizer: a name of OPTIMIZERS; seed: its random seed; budget: simulations.
    timing (target heights): "maximal" searches the two amplitude gains of the maximal pattern's
    motor program (space.MotorProgram: its onsets and offsets kept, as people do), "free" all 39
    parameters. effort (target heights): the muscle weights of the effort (objectives.EFFORT_WEIGHTS).
    max_height_m: the maximal flight height (m) from that start, if known (else it is simulated).
    nthread: simulation threads (None: all cores). popsize (CMA-ES), directions (Bremermann) and
    restarts (CMA-ES restarts a stalled maximal search) tune the optimizers.
    x0 overrides the start: of a maximal search (default: starts.default_max_start), of a "free"
    search (default: the maximal pattern, magnitudes x height/100), or the program of a
    "maximal"-timing search (default: the maximal pattern); x0_label names it in the provenance;
    refine: x0 is already a good jump, so CMA-ES takes small first steps (as from the default start).
    start_gains ("maximal" timing): the (monoarticular, biarticular) gains to start from (default:
    both at height/100), e.g. the least-effort gains of a neighbouring height.
    anchor, pull_m (searches of all 39 parameters): each score is pulled towards the anchor pattern
    by pull_m (m) per unit squared normalised distance (objectives.Pull); anchor_label names it.
    rotation_margin_deg (a maximal jump): its flight rotation is held that far inside the form limit.
    depth_approach (a maximal countermovement jump): its depth held loosely, 1 cm of apex per cm beyond
    1 cm (form.CMJ_APPROACH_LIMITS), not per mm beyond 10 mm: the first stage of a search from the
    naive start (run.py)."""
    squat_percent: float | None = None
    height_percent: float = 100.0
    optimizer: str = "cma"
    seed: int = 0
    budget: int = DEFAULT_BUDGET
    timing: str = DEFAULT_TIMING
    effort: str = DEFAULT_EFFORT
    max_height_m: float | None = None
    duration: float | None = None
    nthread: int | None = None
    popsize: int | None = None
    directions: int = 1
    restarts: bool = True
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY
    x0: Pattern | None = None
    x0_label: str | None = None
    refine: bool = False
    start_gains: tuple[float, float] | None = None
    anchor: Pattern | None = None
    anchor_label: str | None = None
    pull_m: float = 0.0
    rotation_margin_deg: float = 0.0
    motion: str = DEFAULT_MOTION
    depth_percent: float | None = None
    depth_approach: bool = False

    def __post_init__(self):
        motion = one_of("motion", self.motion, MOTIONS)
        checked = {
            "motion": motion, **motion_start(motion, self.squat_percent, self.depth_percent),
            "height_percent": number_in("height_percent", self.height_percent, *HEIGHT_RANGE, "%"),
            "optimizer": one_of("optimizer", self.optimizer, tuple(OPTIMIZERS)),
            "timing": one_of("timing", self.timing, TIMINGS),
            "effort": check_effort(self.effort),
            "seed": integer_in("seed", self.seed, 0, 2 ** 32 - 1),
            "budget": integer_in("budget", self.budget, 1),
            "duration": number_in("duration", DURATIONS_S[motion] if self.duration is None else self.duration,
                                  MIN_DURATION_S, MAX_DURATION_S, " s"),
            "directions": integer_in("directions", self.directions, 1),
            "checkpoint_every": integer_in("checkpoint_every", self.checkpoint_every, 1),
            "restarts": one_of("restarts", self.restarts, (True, False)),
            "refine": one_of("refine", self.refine, (True, False)),
            "depth_approach": one_of("depth_approach", self.depth_approach, (True, False)),
            "pull_m": number_in("pull_m", self.pull_m, 0.0, 1.0, " m"),
            "rotation_margin_deg": number_in("rotation_margin_deg", self.rotation_margin_deg, 0.0,
                                             MAX_ROTATION_MARGIN_DEG, " deg"),
        }
        if self.max_height_m is not None:
            checked["max_height_m"] = number_in("max_height_m", self.max_height_m, 0.0, MAX_FLIGHT_HEIGHT_M, " m",
                                                lo_open=True)
        if self.start_gains is not None:
            if self.maximal or self.timing != "maximal" or len(self.start_gains) != 2:
                raise ValueError(f"start_gains = {self.start_gains!r}: two gains, for a lower jump in the maximal "
                                 "timing")
            checked["start_gains"] = tuple(number_in("start_gains", g, 0.0, 1.0) for g in self.start_gains)
        if self.nthread is not None:
            checked["nthread"] = integer_in("nthread", self.nthread, 0)
        if self.popsize is not None:
            checked["popsize"] = integer_in("popsize", self.popsize, 2)
        for name in ("x0", "anchor"):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), Pattern):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be a Pattern (or None)")
        if self.depth_approach and (motion != "cmj" or not self.maximal):
            raise ValueError("depth_approach = True: only for a maximal countermovement jump")
        for name in ("x0", "anchor"):
            if getattr(self, name) is not None and getattr(self, name).motion != motion:
                raise ValueError(f"{name}: a {getattr(self, name).motion} pattern, for a {motion} search")
        if self.anchor is not None and not self.maximal and self.timing == "maximal":
            raise ValueError("anchor: only searches of all 39 parameters (a maximal jump, or --timing free) "
                             "can be pulled towards a pattern")
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def maximal(self) -> bool:
        return self.height_percent >= 100.0

    def maximal_stage(self) -> "Request":
        """The maximal jump from the same squat with the same optimizer settings and no given start."""
        return replace(self, height_percent=100.0, x0=None, x0_label=None, max_height_m=None, refine=False,
                       depth_approach=False, anchor=None, anchor_label=None, pull_m=0.0)

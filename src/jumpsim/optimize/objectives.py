"""Objectives of the jump optimization, each evaluating a whole population per call (batched on
MuJoCo's native threads through `simulate_many`). All scores are minimised and always finite.

    obj = MaxHeight(start)                          # score = -apex BCM height (m)
    obj = TargetHeight(start, flight_height_m=0.3)  # score = effort, + a dominating penalty off target
    scores = obj(X)                                 # X: (m, 39) pattern vectors -> (m,) scores
    TargetHeight(start, 0.3, space=MotorProgram(maximal))  # X: (m, 2) amplitude gains (space.py)
    MaxHeight(standing, **countermovement_form(0.72, maximal=True), space=CMJ_FULL)   # a CMJ to 0.72 m

Both ask for a jump a person would make, with limits on its form (form.py: legs in their plane, an
upright flight, no countermovement; for the maximal jump also the hip's extension finished before
take-off), each unit (deg, mm, ms) beyond a limit penalised as 1 cm of apex or 1 mm of height miss.
A countermovement jump's (countermovement_form) has the same limits but the dip's: its lowest BCM
within 10 mm of the depth asked for.

Robustness: if a simulation goes unstable (`SimulationError`), the batch is simulated again without
the unstable patterns (simulations are independent and bit-identical in any batch), and the
unstable ones get the finite score `UNSTABLE_SCORE`, worse than any simulated jump. The maximal
jump is simulated up to take-off only (MaxHeight.simulate), so only its push-off must be stable.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from jumpsim.checks import number_in
from jumpsim.metrics import Analysis
from jumpsim.model import build
from jumpsim.muscles import MuscleTable
from jumpsim.optimize.form import (CMJ_APPROACH_LIMITS, CMJ_FORM_LIMITS, CMJ_MAXIMAL_FORM_LIMITS, FORM_LIMITS, FORM_MEASURES,
                                   MAXIMAL_FORM_LIMITS, depth_measures, form_excess)
from jumpsim.optimize.space import FULL, FullSpace, MotorProgram
from jumpsim.pattern import Pattern
from jumpsim.simulate import DEFAULT_DURATION_S, SimulationError, Trajectory, simulate_many

# Maximal jump: -apex is about -1 m or more, so +1 is worse than any simulated pattern
UNSTABLE_SCORE_MAX = 1.0
# Target height: effort (weighted mean of a^2, s) <= duration; the penalty adds more than that
TOLERANCE_M = 0.001          # |flight height - H| promised
SEARCH_TOLERANCE_M = 0.00099  # allowed in the search: least effort lies at the edge, and on another CPU a
                              # re-simulation differs in the last digits (~1e-8 m), so 10 um inside the promise
PENALTY_PER_M = 1000.0       # 1 per mm of violation beyond the tolerance
NO_TAKEOFF_REFERENCE_M = 3.0  # a BCM height no jump on the ground reaches (orders non-take-offs)
TAKEOFF_WINDOW_MARGIN_S = 0.03  # a batch's first window: the previous batch's latest take-off + this
FORM_APEX_M_PER_UNIT = 0.01    # beyond a limit, per unit (deg, mm, ms): 1 cm of apex (maximal jump)
FORM_MISS_M_PER_UNIT = 0.001   # or 1 mm of height miss (target height)
EFFORT_WEIGHTS = {"activation": lambda table: np.ones_like(table.f_max), "force": lambda table: table.f_max,
                  "volume": lambda table: table.f_max * table.l_opt}
# the measure whose least effort cuts the biarticular muscles most at both shipped heights, as people
# do (van Zandwijk et al. 2000); F_max weights cut them too little at 75% (TargetHeight, docs/optimal-jumps.md)
DEFAULT_EFFORT = "activation"


def check_effort(effort: str) -> str:
    """The name of an effort measure of EFFORT_WEIGHTS, or a ValueError naming the allowed ones."""
    if effort not in EFFORT_WEIGHTS:
        raise ValueError(f"effort = {effort!r}: allowed {' | '.join(EFFORT_WEIGHTS)}")
    return effort


def countermovement_form(lowest_bcm_m: float, maximal: bool, approach: bool = False) -> dict:
    """The form settings (limits, measures) of a countermovement jump to this lowest BCM height (m),
    for MaxHeight (maximal) or TargetHeight; `approach`: the depth held loosely (CMJ_APPROACH_LIMITS)."""
    limits = CMJ_MAXIMAL_FORM_LIMITS if maximal else CMJ_FORM_LIMITS
    if approach:
        limits = {k: v for k, v in limits.items() if k != "depth_miss_mm"} | CMJ_APPROACH_LIMITS
    return {"limits": limits, "measures": depth_measures(lowest_bcm_m)}


def simulate_robust(patterns: list[Pattern], start, duration: float, model: mujoco.MjModel,
                    nthread: int | None = None, **options) -> list[Trajectory | None]:
    """simulate_many (with its `options`), with None for the patterns whose simulation went unstable."""
    out: list[Trajectory | None] = [None] * len(patterns)
    todo = list(range(len(patterns)))
    while todo:
        batch = [patterns[i] for i in todo]
        try:
            trajs = simulate_many(batch, start, duration, model=model, nthread=nthread, **options)
        except SimulationError as err:
            bad = {todo[j] for j in err.indices}
            if not bad:
                raise
            todo = [i for i in todo if i not in bad]
            continue
        for i, t in zip(todo, trajs):
            out[i] = t
        break
    return out


@dataclass(frozen=True)
class Pull:
    """A pull towards an anchor point of the search space: `weight` (in score units, metres of apex
    or of height miss) per unit of the squared distance in normalised coordinates (each parameter as
    a fraction of its range). It keeps a search in the basin of the anchor, and the parameters that
    do not change the jump at the anchor's values: what makes a grid of optima one smooth family."""
    anchor: np.ndarray
    weight: float

    def cost(self, X: np.ndarray, space) -> np.ndarray:
        lower, upper = space.bounds()
        return self.weight * (((np.atleast_2d(X) - self.anchor) / (upper - lower)) ** 2).sum(axis=1)


@dataclass
class Evaluation:
    """What an objective saw of one pattern (for history and reporting)."""
    score: float
    stable: bool
    took_off: bool
    apex_m: float
    flight_height_m: float
    effort: float | None = None
    form: dict | None = None  # the measures of its form, keys of FORM_LIMITS or MAXIMAL_FORM_LIMITS


def next_window_s(takeoff_times: list[float]) -> float | None:
    """The first simulation window of the next batch of a search: its latest take-off plus
    TAKEOFF_WINDOW_MARGIN_S, as successive batches mostly share their timing (None: the whole duration)."""
    return max(takeoff_times) + TAKEOFF_WINDOW_MARGIN_S if takeoff_times else None


class JumpObjective:
    """Base: simulates a population of points of `space` (default: 39-vectors) from one start and
    scores each trajectory."""
    name = "jump"
    restart_stall: tuple[int, float] | None = None  # CMA-ES's `stall` (cmaes.py) on this objective

    def __init__(self, start, duration: float = DEFAULT_DURATION_S, model: mujoco.MjModel | None = None,
                 nthread: int | None = None, space: FullSpace | MotorProgram = FULL, pull: Pull | None = None):
        self.model = model or build()
        self.pull = pull
        self.start = start
        self.duration = float(duration)
        self.nthread = nthread
        self.space = space
        self.last: list[Evaluation] = []

    def patterns(self, X) -> list[Pattern]:
        X = np.atleast_2d(np.asarray(X, float))
        if X.shape[1] != self.space.size:
            raise ValueError(f"points of the {self.space.name!r} search have {self.space.size} numbers, "
                             f"got shape {X.shape}")
        return [self.space.pattern(x) for x in X]

    def evaluate(self, X) -> list[Evaluation]:
        self.last = [self.score_trajectory(t) for t in self.simulate(self.patterns(X))]
        if self.pull is not None:
            for e, cost in zip(self.last, self.pull.cost(X, self.space)):
                e.score += cost
        return self.last

    def simulate(self, patterns: list[Pattern]) -> list[Trajectory | None]:
        return simulate_robust(patterns, self.start, self.duration, self.model, self.nthread)

    def __call__(self, X) -> np.ndarray:
        return np.array([e.score for e in self.evaluate(X)])

    def score_trajectory(self, traj: Trajectory | None) -> Evaluation:
        raise NotImplementedError

    def describe(self, score: float) -> str:
        return f"score {score:.5g}"


class MaxHeight(JumpObjective):
    """Maximal jump: score = -apex height of the BCM (m), the paper's m g h + m hdot^2 / 2 as a height:
    BCM height at take-off + v^2/2g, plus 1 cm per unit beyond the form limits (MAXIMAL_FORM_LIMITS, the
    flight rotation's less `rotation_margin_deg`).
    A pattern that never takes off scores -(the highest BCM height it reached on the ground), so
    failed jumps are finite and ordered by how high they got; an unstable simulation scores
    UNSTABLE_SCORE_MAX (+1), worse than any simulated pattern (apex > 0.5 m, penalty <= 1 m)."""
    name = "max_height"
    window_s: float | None = None  # the first simulation window of the next population
    # CMA-ES restarts a run whose best apex rose less than 1 mm in its last 2000 simulations: from the
    # naive start the runs that reach 99% of the best known apex rise faster until they do, the
    # stalled ones slower (bench/optimize.py, docs/optimal-jumps.md)
    restart_stall = (2000, 0.001)

    def __init__(self, start, *, rotation_margin_deg: float = 0.0, limits: dict = MAXIMAL_FORM_LIMITS,
                 measures: dict = FORM_MEASURES, **settings):
        super().__init__(start, **settings)
        # a margin below the flight-rotation limit: patterns interpolated between maximal jumps at the
        # limit (the network's) turn a little more than either
        self.limits = limits | {"flight_rotation_deg": limits["flight_rotation_deg"] - rotation_margin_deg}
        self.measures = measures

    def simulate(self, patterns):
        """Up to take-off only: the score needs no more, and a simulation that goes unstable later (in
        the flight) still scores its jump. First for a window that ends TAKEOFF_WINDOW_MARGIN_S after
        the previous population's latest take-off, which successive populations of a search mostly
        share; the patterns still on the ground then are simulated again for the whole duration
        (simulate_many: the window never changes a trajectory, so neither does it a score)."""
        trajs = simulate_robust(patterns, self.start, self.duration, self.model, self.nthread, until_takeoff=True,
                                window_s=self.window_s)
        self.window_s = next_window_s([t.time[-1] for t in trajs
                                       if t is not None and Analysis(t, self.model).takeoff_index is not None])
        return trajs

    def score_trajectory(self, traj):
        if traj is None:
            return Evaluation(UNSTABLE_SCORE_MAX, False, False, float("nan"), 0.0)
        jump = Analysis(traj, self.model)
        form, excess = form_excess(jump, self.limits, self.measures)
        return Evaluation(-jump.apex_m + FORM_APEX_M_PER_UNIT * excess, True, jump.takeoff is not None,
                          jump.apex_m, jump.flight_height_m, form=form)

    def describe(self, score):
        return f"apex {-score:.4f} m" if score < UNSTABLE_SCORE_MAX else "unstable"


class TargetHeight(JumpObjective):
    """Jump exactly `flight_height_m` high (flight height v_takeoff^2/2g) with the least effort.

    Effort = sum_i w_i * integral_0^T a_i(t)^2 dt / sum_i w_i over every muscle and the whole
    simulated window T (the same for every pattern: holding the squat, the push-off, and any
    activation left in flight all count), a weighted mean of a^2 times T, in seconds (<= T). The
    weights w_i (EFFORT_WEIGHTS, `effort`): "activation", 1 for every muscle (default: the sum of
    squared activations, Anderson & Pandy 2001's criterion, OpenSim static optimization's), "force",
    F_max (the issue's force-weighted integral of squared activation), or "volume", F_max * L_opt:
    with one specific tension F_max is proportional to PCSA, so F_max * L_opt is to the muscle's
    volume, which metabolic cost scales with. The default is the one of the three that reproduces
    people's lower jumps: with the maximal timing its least effort cuts the biarticular muscles most
    at 75% and at 50% of the height, where F_max weights cut them too little (docs/optimal-jumps.md).
    A fixed window matters: integrated only up to take-off, effort would reward short, intense
    push-offs, which is not how people jump lower (van Zandwijk et al. 2000: the same relative
    timing, lower amplitudes).

    Constraint |flight height - H| <= TOLERANCE_M (1 mm; searched as SEARCH_TOLERANCE_M, 0.99 mm), as a
    penalty that dominates effort: a violating pattern scores duration + PENALTY_PER_M *
    (|flight height - H| - 0.99 mm) + effort, so it is
    worse than every pattern that meets the constraint (their effort is <= duration), and violators are
    ordered by their violation (1 per mm; effort only breaks near-ties). A pattern that never takes
    off counts as flight height -(NO_TAKEOFF_REFERENCE_M - highest BCM reached): worse than any
    take-off and ordered by how high it got. Each unit beyond the form limits (FORM_LIMITS) counts
    as 1 mm more miss. Unstable simulations score worse than all of these.
    """
    name = "target_height"

    def __init__(self, start, flight_height_m: float, effort: str = DEFAULT_EFFORT, *, limits: dict = FORM_LIMITS,
                 measures: dict = FORM_MEASURES, **kwargs):
        super().__init__(start, **kwargs)
        self.limits, self.measures = limits, measures
        self.target = number_in("flight_height_m", flight_height_m, 0.0, float("inf"), " m", lo_open=True)
        weights = EFFORT_WEIGHTS[check_effort(effort)](MuscleTable.of(self.model))
        self.weights = weights / weights.sum()
        # worse than any simulated miss: no take-off (< H + 3 m) plus the capped form penalty (0.1 m)
        self.unstable_score = self._penalised(0.0, self.target + NO_TAKEOFF_REFERENCE_M + 1.0)

    @classmethod
    def from_percent(cls, start, percent: float, max_flight_height_m: float, **kwargs) -> "TargetHeight":
        """H = percent % of a maximal flight height."""
        return cls(start, percent / 100.0 * max_flight_height_m, **kwargs)

    def effort(self, traj: Trajectory) -> float:
        return float((traj.activation ** 2 @ self.weights).sum() * traj.timestep)

    def _penalised(self, effort: float, miss_m: float) -> float:
        excess = miss_m - SEARCH_TOLERANCE_M
        if excess <= 0:
            return effort
        return self.duration + PENALTY_PER_M * excess + effort

    def score_trajectory(self, traj):
        if traj is None:
            return Evaluation(self.unstable_score, False, False, float("nan"), 0.0)
        effort = self.effort(traj)
        jump = Analysis(traj, self.model)
        took_off = jump.takeoff_index is not None
        # a jump that never takes off counts as this far below the ground: ordered by how high it got
        h_equivalent = jump.flight_height_m if took_off else -(NO_TAKEOFF_REFERENCE_M - jump.apex_m)
        form, excess = form_excess(jump, self.limits, self.measures)
        miss = abs(h_equivalent - self.target) + FORM_MISS_M_PER_UNIT * excess
        return Evaluation(self._penalised(effort, miss), True, took_off, jump.apex_m, jump.flight_height_m, effort,
                          form)

    def feasible(self, score: float) -> bool:
        return score <= self.duration

    def describe(self, score):
        if self.feasible(score):
            return f"effort {score:.5f} s (on target)"
        miss = (score - self.duration) / PENALTY_PER_M + SEARCH_TOLERANCE_M
        return f"off target by ~{1000 * miss:.1f} mm"

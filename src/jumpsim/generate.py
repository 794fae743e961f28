"""Instant jumps from two numbers: the network's pattern, refined to the exact height, simulated.

    from jumpsim.generate import generate
    jump = generate(95.0, 80.0)        # start squat 95 %, 80 % of the maximal jump from it
    jump.trajectory, jump.pattern, jump.summary()
    generate(height_percent=80.0, motion="cmj", depth_percent=95.0)   # a countermovement jump (experimental)

The height percent is of the maximal jump from that squat as the network knows it: the flight of its
own 100 % pattern there (simulated with the requested one, in the same batch, both whole: when the
requested one flies within 1 mm of its target, as it mostly does, it is the answer). Otherwise the
refinement scales its amplitudes by one gain, keeping its timing, until the flight height is within
1 mm of the target: each round simulates two gains up to take-off (a secant step and a probe of the
slope beside it), at most MAX_REFINEMENT_SIMULATIONS in all; then the refined jump is simulated whole.

The maximal jump keeps the form limit on flight rotation too: between the grid's maximal cells the
network's 100 % pattern can turn a few tenths of a degree more than the limit, although no cell does.
There the maximal jump is that pattern scaled down by the same kind of rounds (the rotation is known
at take-off) until it turns within ROTATION_BAND_DEG under the limit, and its flight is the maximum.

A countermovement jump (motion "cmj") is generated the same way from standing, by its own network
(shipped.NETWORKS), at its depth and height: the refinement's gain scales its magnitudes, its
releases and timing kept.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jumpsim.checks import number_in
from jumpsim.ranges import DEFAULT_MOTION, motion_start
from jumpsim.landing import landing_metrics, simulate_whole
from jumpsim.metrics import Analysis, metrics
from jumpsim.model import build
from jumpsim.optimize.form import FORM_LIMITS, form_excess
from jumpsim.optimize.objectives import TOLERANCE_M, countermovement_form, next_window_s
from jumpsim.optimize.plan import lowest_bcm_m
from jumpsim.ranges import HEIGHT_RANGE
from jumpsim import __version__
from jumpsim.pattern import Pattern, PatternFile
from jumpsim.pose import standing_start, start_state
from jumpsim.shipped import NETWORKS
from jumpsim.simulate import DURATIONS_S, Trajectory, simulate_many
from jumpsim.train.network import Network

MAX_REFINEMENT_SIMULATIONS = 8
MAX_FORM_SIMULATIONS = 4                  # the rounds that keep the maximal jump's flight rotation
REFINE_TOLERANCE_M = 0.99 * TOLERANCE_M   # inside the promised 1 mm, as the optimizer searches
ROTATION_BAND_DEG = 0.25                  # a maximal jump scaled down turns this close under the limit
SLOPE_PROBE = 0.01                        # the second gain of a round, beside the secant's
# first slopes, measure ~ gain^exponent near the network's pattern (tools/refinement_slopes.py)
FLIGHT_EXPONENT = 2.3
ROTATION_EXPONENT = 5.0


@dataclass
class GeneratedJump:
    squat_percent: float | None      # the squat jump's start squat (None: a countermovement jump)
    height_percent: float
    pattern: Pattern                 # the refined pattern (the network's if not refined)
    network_pattern: Pattern
    trajectory: Trajectory
    max_flight_height_m: float       # the flight of the network's 100 % pattern from that squat (scaled
                                     # down where it turns more than the rotation limit: _maximal)
    target_flight_height_m: float
    network_flight_height_m: float   # the flight of the network's pattern before refinement
    refinement_simulations: int      # the first batch and the rounds to the height
    form_simulations: int            # the rounds that kept the maximal jump's flight rotation (mostly 0)
    gain: float                      # the amplitude gain of the refinement (1: the network's pattern)
    timings_s: dict                  # wall seconds of its stages: network, refine (the first batch,
                                     # whole, and the rounds to take-off), simulate (the refined jump
                                     # whole; about 0 when the first batch's jump is the answer)
    landing: bool = False            # simulated whole with the landing controller (jumpsim.landing)
    motion: str = DEFAULT_MOTION
    depth_percent: float | None = None   # the countermovement jump's depth

    def summary(self) -> dict:
        """The jump's metrics with the generator's own figures and the final pattern."""
        model = build(landing=self.landing)
        jump = Analysis(self.trajectory, model)
        if self.motion == "cmj":
            form, _ = form_excess(jump, **countermovement_form(lowest_bcm_m(self.depth_percent, model), maximal=False))
        else:
            form, _ = form_excess(jump, FORM_LIMITS)
        landed = landing_metrics(self.trajectory, model) if self.landing else {}
        depth = {"depth_percent": self.depth_percent} if self.motion == "cmj" else {}
        summary = metrics(self.trajectory, model=model).to_dict()
        on_target = abs(summary["flight_height_m"] - self.target_flight_height_m) <= TOLERANCE_M
        return {**summary, **landed, "landing": self.landing, "on_target": on_target,
                "squat_percent": self.squat_percent, **depth,
                "height_percent": self.height_percent, "max_flight_height_m": self.max_flight_height_m,
                "target_flight_height_m": self.target_flight_height_m,
                "network_flight_height_m": self.network_flight_height_m,
                "refinement_simulations": self.refinement_simulations,
                "form_simulations": self.form_simulations, "refinement_gain": self.gain,
                "form": form, "pattern": self.pattern.to_dict()}

    def pattern_file(self) -> PatternFile:
        """The refined pattern as a pattern file that records its start (squat or depth) and height:
        simulated (`jumpsim simulate FILE`) it is this jump again."""
        start = (f"countermovement jump from standing to the {self.depth_percent:g}% depth" if self.motion == "cmj"
                 else f"jump from the {self.squat_percent:g}% squat")
        return PatternFile(self.pattern, self.squat_percent, self.height_percent, self.landing,
                           f"Generated {start}, to {self.height_percent:g}% of the maximal flight height "
                           f"({self.target_flight_height_m:.4f} m of {self.max_flight_height_m:.4f} m): the "
                           f"network's pattern, amplitudes x {self.gain:.4f}.",
                           {"objective": "generated", "refinement_gain": self.gain,
                            "target_flight_height_m": self.target_flight_height_m,
                            "max_flight_height_m": self.max_flight_height_m, "version": __version__},
                           self.depth_percent)


@functools.cache
def _shipped_network(motion: str) -> Network:
    return Network.load(NETWORKS[motion])


def load_network(path: str | Path | None = None, motion: str = DEFAULT_MOTION) -> Network:
    """The weights at `path`, or the package's shipped network of the motion."""
    return _shipped_network(motion) if path is None else Network.load(path)


def scaled(pattern: Pattern, gain: float) -> Pattern:
    """The pattern's timing (and motion) with its magnitudes times gain (within [0, 1])."""
    return pattern.with_magnitude(np.clip(pattern.magnitude * gain, 0.0, 1.0))


class _Jumps:
    """Jumps of patterns from one start, counted and analysed: the first batch whole, each round after
    it up to take-off, first for a window (objectives.next_window_s: the refinement's patterns share
    their timing); a jump still on the ground then is simulated again for the whole duration
    (simulate_many: the window changes only the time spent)."""

    def __init__(self, start, model, nthread):
        self.start, self.model, self.nthread, self.count = start, model, nthread, 0
        self.window_s = None

    def __call__(self, patterns: list[Pattern]) -> list[Analysis]:
        trajs = simulate_many(patterns, self.start, model=self.model, nthread=self.nthread, until_takeoff=True,
                              window_s=self.window_s)
        return self._analysed(trajs)

    def whole(self, patterns: list[Pattern], duration: float) -> list[Analysis]:
        """The whole jumps (for `duration`): the first batch, whose requested jump is mostly on target
        already and then is the answer, with no simulation more."""
        return self._analysed(simulate_many(patterns, self.start, duration, model=self.model,
                                            nthread=self.nthread))

    def _analysed(self, trajs: list[Trajectory]) -> list[Analysis]:
        self.count += len(trajs)
        jumps = [Analysis(t, self.model) for t in trajs]
        self.window_s = next_window_s([t.time[j.takeoff_index] for t, j in zip(trajs, jumps)
                                       if j.takeoff_index is not None])
        return jumps


def _solve_gain(measure, target: float, tolerance: float, points: list, exponent: float,
                budget: int) -> tuple[float, float]:
    """The gain whose measure(gains) is within tolerance of target, by secant rounds of two gains (a
    step from the nearest point so far and a probe of the slope beside it), with at most `budget`
    simulations; `points` are (gain, measure) already known, the first at gain 1, where the measure
    is taken to grow as gain^exponent. Returns the nearest (gain, measure) found."""
    slope = exponent * max(points[0][1], 1e-3)
    while True:
        g_best, v_best = min(points, key=lambda p: abs(p[1] - target))
        if abs(v_best - target) <= tolerance or budget < 2:
            return g_best, v_best
        guess = float(np.clip(g_best + (target - v_best) / slope, 0.05, 2.0))
        probe = guess + (SLOPE_PROBE if target > v_best else -SLOPE_PROBE)
        v_guess, v_probe = measure([guess, probe])
        budget -= 2
        points += [(guess, v_guess), (probe, v_probe)]
        if v_probe != v_guess:
            slope = max((v_probe - v_guess) / (probe - guess), 1e-3)


def _flight_refined(base: Pattern, target: float, points: list, jumps: _Jumps,
                    budget: int) -> tuple[float, float]:
    """The gain whose scaled base flies within REFINE_TOLERANCE_M of target, and its flight."""
    def flights(gains):
        return [j.flight_height_m for j in jumps([scaled(base, g) for g in gains])]
    return _solve_gain(flights, target, REFINE_TOLERANCE_M, points, FLIGHT_EXPONENT, budget)


def _maximal(maximal: Pattern, first: Analysis, jumps: _Jumps) -> tuple[float, float]:
    """The gain of the network's 100 % pattern that keeps the flight-rotation limit (1 when it does
    already) and its flight height: the maximal jump from this start."""
    limit = FORM_LIMITS["flight_rotation_deg"]
    if first.flight_rotation_deg <= limit:
        return 1.0, first.flight_height_m
    seen = {1.0: first}

    def rotations(gains):
        found = jumps([scaled(maximal, g) for g in gains])
        seen.update(zip(gains, found))
        return [j.flight_rotation_deg for j in found]
    half = ROTATION_BAND_DEG / 2
    gain, _ = _solve_gain(rotations, limit - half, half, [(1.0, first.flight_rotation_deg)],
                          ROTATION_EXPONENT, MAX_FORM_SIMULATIONS)
    return gain, seen[gain].flight_height_m


def generate(squat_percent: float | None = None, height_percent: float = 100.0, *, network: Network | None = None,
             refine: bool = True, duration: float | None = None, nthread: int | None = None, landing: bool = False,
             motion: str = DEFAULT_MOTION, depth_percent: float | None = None) -> GeneratedJump:
    """The jump from the `squat_percent` start (80..130; default 100) to `height_percent` (50..100) of
    the maximal jump from it; with motion "cmj" (experimental), the countermovement jump from standing
    whose dip reaches `depth_percent` (80..120; default 100), and no squat_percent. `duration`
    defaults to the motion's (simulate.DURATIONS_S). With `landing` (experimental), the whole jump
    through its landing to standing (jumpsim.landing: the refinement's jumps as without it, the final
    one whole with the landing controller, `duration` its own)."""
    start_percent = motion_start(motion, squat_percent, depth_percent)
    squat, depth = start_percent.get("squat_percent"), start_percent.get("depth_percent")
    height = number_in("height_percent", height_percent, *HEIGHT_RANGE, "%")
    network = network or load_network(motion=motion)
    if network.motion != motion:
        raise ValueError(f"network: a {network.motion} network, for motion {motion!r}")
    duration = DURATIONS_S[motion] if duration is None else duration
    model = build()
    start = standing_start(model) if motion == "cmj" else start_state(squat, model)
    at = depth if motion == "cmj" else squat
    jumps = _Jumps(start, model, nthread)
    clock = [time.perf_counter()]
    maximal, base = network.pattern(at, 100.0), network.pattern(at, height)
    clock.append(time.perf_counter())
    whole = jumps.whole([base] if height >= 100.0 else [maximal, base], duration)
    max_gain, max_flight = _maximal(maximal, whole[0], jumps)
    form_simulations = jumps.count - len(whole)
    first = whole[-1].flight_height_m
    target = height / 100.0 * max_flight
    known = [(1.0, first)] + ([(max_gain, max_flight)] if height >= 100.0 and max_gain != 1.0 else [])
    budget = MAX_REFINEMENT_SIMULATIONS - len(whole)   # the maximal's rounds have their own
    gain, _ = _flight_refined(base, target, known, jumps, budget) if refine else (1.0, first)
    final = scaled(base, gain)
    clock.append(time.perf_counter())
    if landing:
        traj = simulate_whole([final], start, nthread=0)[0]
    else:
        traj = whole[-1].traj if gain == 1.0 else simulate_many([final], start, duration, model=model, nthread=0)[0]
    clock.append(time.perf_counter())
    timings = dict(zip(("network", "refine", "simulate"), np.diff(clock).tolist()))
    return GeneratedJump(squat, height, final, base, traj, max_flight, target, first,
                         jumps.count - form_simulations, form_simulations, gain, timings, bool(landing), motion, depth)

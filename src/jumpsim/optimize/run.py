"""The optimization of issue 3 in one call: optimal excitation patterns from a start squat.

    from jumpsim.optimize import optimize
    res = optimize(squat_percent=100, height_percent=100, optimizer="cma", seed=0, out="max.json")
    res.pattern, res.metrics, res.provenance

height_percent 100 maximises the apex height of the BCM; below 100 it finds the least-effort
pattern whose flight height is within 1 mm of height_percent % of the maximal flight height from the
same start (see objectives.TargetHeight): by default (timing "maximal") one that keeps the maximal
pattern's onsets and offsets and scales its monoarticular and biarticular magnitudes (the two
amplitude gains of space.MotorProgram, as people jump lower), with timing "free" any of the 39
parameters; `effort` names the effort's muscle weights (objectives.EFFORT_WEIGHTS). The maximal
pattern is the shipped `jumpsim/data/max_height_squat<P>.json`, else it is optimized first (with the
same optimizer, seed and budget; with `out`, its result is kept as `OUT.max_height.json` and reused by
a rerun); `max_height_m`, if given, replaces its flight height.

With `out`, the optimizer state is checkpointed to `OUT.checkpoint.pkl` every `checkpoint_every`
evaluations and on interruption; running the same call again resumes from it (a checkpoint of a
different problem is refused with CheckpointError), and it is deleted once the pattern file is
written (atomically: the pattern, a description and the provenance).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

import jumpsim
from jumpsim.model import build
from jumpsim.optimize.base import check_budget, check_seed
from jumpsim.optimize.bremermann import minimize_bremermann
from jumpsim.optimize.checkpoint import Checkpointer, atomic_write_json, checkpoint_path
from jumpsim.optimize.cmaes import DEFAULT_SIGMA0, REFINE_SIGMA0, minimize_cma
from jumpsim.optimize.objectives import DEFAULT_EFFORT, MaxHeight, TargetHeight, check_effort, simulate_robust
from jumpsim.optimize.space import FULL, MotorProgram
from jumpsim.checks import number_in
from jumpsim.pose import SQUAT_PERCENT_RANGE, start_state
from jumpsim.pattern import Pattern
from jumpsim.simulate import DEFAULT_DURATION_S

SQUAT_RANGE = SQUAT_PERCENT_RANGE
HEIGHT_RANGE = (50.0, 100.0)
OPTIMIZERS = ("cma", "bremermann")
TIMINGS = ("maximal", "free")  # of a target-height search: the maximal pattern's motor program, or free
DEFAULT_TIMING = "maximal"
DEFAULT_BUDGET = 2000
DEFAULT_CHECKPOINT_EVERY = 200
MAX_STAGE_SUFFIX = ".max_height.json"

# A naive hand-made squat jump (extensors switched on together, plantar flexors 50 ms later, rectus
# femoris late): the start of a maximal-jump optimization where the package ships no maximal pattern,
# and of the searches that make the shipped ones (tools/ship_optimal_patterns.py) and the benchmark.
NAIVE_START = {  # group: (onset s, offset s, magnitude)
    "GMAXI": (0.00, 0.35, 1.0), "GMEDI": (0.00, 0.30, 0.3), "GMINI": (0.00, 0.30, 0.3),
    "ADDLO": (0.00, 0.30, 0.2), "ADDMA": (0.00, 0.30, 0.8), "ADDBR": (0.00, 0.30, 0.2),
    "HEXRO": (0.00, 0.30, 0.6), "RECTF": (0.15, 0.35, 0.6), "HAMST": (0.00, 0.30, 1.0),
    "VASTI": (0.00, 0.35, 1.0), "GASTR": (0.05, 0.40, 1.0), "SOLEU": (0.05, 0.40, 1.0),
    "OPFLE": (0.05, 0.40, 1.0),
}


@dataclass
class OptimizationResult:
    pattern: Pattern
    metrics: dict                 # JumpMetrics of the best pattern (re-simulated)
    score: float                  # its objective score (minimised)
    evaluations: int
    history: list[dict]           # per iteration: evaluations, best_score, elapsed_s
    provenance: dict
    target_flight_height_m: float | None = None
    effort: float | None = None   # TargetHeight effort of the best pattern (s), see objectives
    stop: str = ""
    out: str | None = None
    description: str = ""
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The pattern file: the pattern format plus description and provenance."""
        return {"description": self.description, **self.pattern.to_dict(), "provenance": self.provenance}


MAX_PATTERN_PREFIX = "max_height_squat"  # jumpsim/data/max_height_squat<P>.json


def shipped_max_pattern_name(squat_percent: float) -> str:
    return f"{MAX_PATTERN_PREFIX}{squat_percent:g}.json"


def _validate(squat_percent, height_percent, optimizer, seed, budget, out, nthread, max_height_m, duration, timing,
              effort):
    squat = number_in("squat_percent", squat_percent, *SQUAT_RANGE, "%")
    height = number_in("height_percent", height_percent, *HEIGHT_RANGE, "%")
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimizer = {optimizer!r}: allowed {' | '.join(OPTIMIZERS)}")
    if timing not in TIMINGS:
        raise ValueError(f"timing = {timing!r}: allowed {' | '.join(TIMINGS)}")
    check_effort(effort)  # before any long maximal-jump stage
    seed = check_seed(seed)
    budget = DEFAULT_BUDGET if budget is None else check_budget(budget)
    if nthread is not None and (isinstance(nthread, bool) or not isinstance(nthread, int) or nthread < 0):
        raise ValueError(f"nthread = {nthread!r}: must be a non-negative integer (or None for all cores)")
    if max_height_m is not None:
        max_height_m = number_in("max_height_m", max_height_m, 0.0, 3.0, " m")
        if max_height_m <= 0:
            raise ValueError(f"max_height_m = {max_height_m!r}: must be a positive flight height in metres")
    duration = number_in("duration", duration, 0.05, 5.0, " s")
    if out is not None:
        parent = Path(out).resolve().parent
        if not parent.is_dir():
            raise ValueError(f"out = {str(out)!r}: its directory {str(parent)!r} does not exist")
        if not os.access(parent, os.W_OK):
            raise ValueError(f"out = {str(out)!r}: its directory is not writable")
    return squat, height, seed, budget, max_height_m, duration


NAIVE_LABEL = "naive squat jump"


def naive_start() -> Pattern:
    return Pattern.from_dict({"muscles": {g: dict(zip(("onset_s", "offset_s", "magnitude"), v))
                                          for g, v in NAIVE_START.items()}})


def _shipped_max_pattern(squat: float) -> Pattern | None:
    f = resources.files("jumpsim.data").joinpath(shipped_max_pattern_name(squat))
    return Pattern.from_json(f.read_text()) if f.is_file() else None


def shipped_max_squats() -> list[float]:
    """The squat percents the package ships a maximal pattern for."""
    names = (f.name for f in resources.files("jumpsim.data").iterdir())
    return sorted(float(n[len(MAX_PATTERN_PREFIX):-len(".json")]) for n in names
                  if n.startswith(MAX_PATTERN_PREFIX) and n.endswith(".json"))


BLEND_WEIGHTS = (0.25, 0.5, 0.75)  # of the upper bracketing squat's pattern in a start candidate


def _default_max_start(squat: float, objective: MaxHeight) -> tuple[Pattern, str]:
    """The start of a maximal-jump search: the best-scoring from this squat (one batch of
    simulations; on a tie the first) of the shipped maximal patterns, nearest squat first, and,
    between two shipped squats, of blends of their two patterns (each parameter (1 - w) x the lower
    one's + w x the upper one's, w in BLEND_WEIGHTS); the naive squat jump if none is shipped.
    The nearest squat's pattern alone can be a poor start, and a blend a good one: from the 95%
    squat the 100% pattern flies 0.348 m but takes off with the hip at 31 deg (score 1.130 m), the
    90% pattern is 2.1 deg beyond the flight-rotation limit (score 1.386 m), and their even blend
    scores 1.479 m, more than either scores from its own squat (1.466 and 1.469 m)."""
    shipped = [(s, p) for s in shipped_max_squats() if (p := _shipped_max_pattern(s)) is not None]
    if not shipped:
        return naive_start(), NAIVE_LABEL
    shipped.sort(key=lambda sp: (abs(sp[0] - squat), abs(sp[0] - 100.0)))
    candidates = [(p.vector(), shipped_max_pattern_name(s)) for s, p in shipped]
    below = max((sp for sp in shipped if sp[0] < squat), default=None, key=lambda sp: sp[0])
    above = min((sp for sp in shipped if sp[0] > squat), default=None, key=lambda sp: sp[0])
    if below is not None and above is not None:
        (s0, p0), (s1, p1) = below, above
        candidates += [((1 - w) * p0.vector() + w * p1.vector(),
                        f"{1 - w:g} x {shipped_max_pattern_name(s0)} + {w:g} x {shipped_max_pattern_name(s1)}")
                       for w in BLEND_WEIGHTS]
    scores = objective(np.array([x for x, _ in candidates]))
    x, label = candidates[int(np.argmin(scores))]  # argmin: the first of equal scores
    return Pattern.from_vector(x), label


def _read_stage(path: Path, expect: dict) -> Pattern | None:
    """A maximal-jump stage file written by an earlier run with the same settings, or None."""
    try:
        doc = json.loads(path.read_text())
        prov = doc.get("provenance", {})
        if all(prov.get(k) == v for k, v in expect.items()):
            return Pattern.from_dict(doc)
    except (OSError, ValueError):
        pass
    return None


def _maximal_pattern(squat, optimizer, seed, budget, out, progress, nthread, duration, popsize, directions,
                     checkpoint_every, restarts) -> Pattern:
    """The maximal jump's pattern from the squat: shipped, else an earlier run's stage file, else optimized."""
    pattern = _shipped_max_pattern(squat)
    if pattern is not None:
        return pattern
    stage = Path(str(out) + MAX_STAGE_SUFFIX) if out is not None else None
    expect = {"objective": "max_height", "squat_percent": squat, "optimizer": optimizer, "seed": seed}
    if stage is not None and stage.exists():
        pattern = _read_stage(stage, expect)
    if pattern is None:
        pattern = optimize(squat, 100.0, optimizer, seed, budget, stage, progress, nthread, duration=duration,
                           popsize=popsize, directions=directions, checkpoint_every=checkpoint_every,
                           restarts=restarts).pattern
    return pattern


def optimize(squat_percent: float = 100.0, height_percent: float = 100.0, optimizer: str = "cma",
             seed: int = 0, budget: int | None = None, out: str | os.PathLike | None = None,
             progress: bool = True, nthread: int | None = None, max_height_m: float | None = None, *,
             timing: str = DEFAULT_TIMING, effort: str = DEFAULT_EFFORT, duration: float = DEFAULT_DURATION_S,
             popsize: int | None = None, directions: int = 1, checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
             x0: Pattern | None = None, x0_label: str | None = None, restarts: bool = True) -> OptimizationResult:
    """Optimal pattern from a `squat_percent` start (80..130) for a jump of `height_percent` (50..100) of
    the maximal one; `max_height_m` = the maximal flight height (m) from that start, if known.
    `timing` (target heights only): "maximal" searches the two amplitude gains of the maximal pattern's
    motor program (space.MotorProgram: its onsets and offsets kept, as people do), "free" all 39
    parameters; `effort` (target heights only) weights the squared activations alike ("activation"),
    by F_max ("force") or by muscle volume ("volume", objectives.TargetHeight). `budget` = simulations (default
    DEFAULT_BUDGET); `nthread` = simulation threads (None: all cores); `popsize` (CMA) and
    `directions` (Bremermann) tune the optimizers; `restarts` lets CMA-ES restart a stalled maximal-jump
    search (MaxHeight.restart_stall; False: one run, as the shipped patterns were found). `x0`
    overrides the start: of a maximal search (default: the shipped maximal pattern that scores best
    from this squat, else NAIVE_START), of a "free" search
    (default: the maximal pattern, magnitudes x height_percent/100), or the program of a
    "maximal"-timing search (default: the maximal pattern; both gains start at height_percent/100);
    `x0_label` names it in the provenance."""
    squat, height, seed, budget, max_height_m, duration = _validate(
        squat_percent, height_percent, optimizer, seed, budget, out, nthread, max_height_m, duration, timing, effort)
    model = build()
    start = start_state(squat, model)
    kwargs = dict(duration=duration, model=model, nthread=nthread)
    target = None
    given = x0_label or "given pattern"
    sigma0 = DEFAULT_SIGMA0
    if height >= 100.0:
        objective = MaxHeight(start, **kwargs)
        base, start_label = (x0, given) if x0 is not None else _default_max_start(squat, objective)
        x_start = base.vector()
        if x0 is None and start_label != NAIVE_LABEL:
            sigma0 = REFINE_SIGMA0  # refining a good jump (cmaes.REFINE_SIGMA0)
    else:
        max_pattern = None
        if max_height_m is None or (timing == "maximal" and x0 is None):
            max_pattern = _maximal_pattern(squat, optimizer, seed, budget, out, progress, nthread, duration,
                                           popsize, directions, checkpoint_every, restarts)
        if max_height_m is None:
            traj = simulate_robust([max_pattern], start, duration, model, 0)[0]
            if traj is None:
                raise RuntimeError("the maximal-jump pattern's simulation went unstable")
            max_height_m = MaxHeight(start, **kwargs).score_trajectory(traj).flight_height_m
            if max_height_m <= 0:
                raise RuntimeError(f"the maximal-jump pattern does not take off within the {duration:g} s "
                                   "simulated: no target height to scale")
        gain = height / 100.0
        if timing == "maximal":
            space = MotorProgram(x0 or max_pattern)
            x_start = np.full(space.size, gain)
            start_label = f"{given if x0 is not None else 'the maximal pattern'}: its timing, amplitudes x {gain:g}"
        else:
            space = FULL
            if x0 is not None:
                x_start, start_label = x0.vector(), given
            else:
                base = max_pattern or _shipped_max_pattern(squat) or naive_start()
                x_start = Pattern(base.onset, base.offset, base.magnitude * gain).vector()
                start_label = f"maximal pattern, magnitudes x {gain:g}"
        objective = TargetHeight.from_percent(start, height, max_height_m, effort=effort, space=space, **kwargs)
        target = objective.target

    space = objective.space
    stall = objective.restart_stall if restarts and optimizer == "cma" else None
    key = {"objective": objective.name, "squat_percent": squat, "height_percent": height,
           "target_flight_height_m": target, "optimizer": optimizer, "seed": seed, "duration": duration,
           "popsize": popsize, "directions": directions, "space": space.name, "x0": x_start.tolist(),
           "version": jumpsim.__version__}
    if optimizer == "cma":
        key["sigma0"] = sigma0
    if stall is not None:
        key["stall"] = list(stall)
    if target is not None:
        key["effort"] = effort
    if isinstance(space, MotorProgram):
        key["program"] = space.program.vector().tolist()
    checkpointer = Checkpointer(checkpoint_path(out) if out is not None else None, key, checkpoint_every)
    lower, upper = space.bounds()
    common = dict(checkpointer=checkpointer, progress=progress, describe=objective.describe)
    if optimizer == "cma":
        res = minimize_cma(objective, x_start, lower, upper, budget, seed, popsize=popsize, sigma0=sigma0,
                           stall=stall, **common)
    else:
        res = minimize_bremermann(objective, x_start, lower, upper, budget, seed, directions=directions, **common)

    best = space.pattern(res.x)
    traj = simulate_robust([best], start, duration, model, 0)[0]
    if traj is None:  # possible for a maximal jump only, whose score saw the push-off alone
        raise RuntimeError(f"the best pattern's simulation goes unstable after take-off: {best.to_dict()}")
    from jumpsim.metrics import metrics
    summary = metrics(traj).to_dict()
    effort_s = objective.effort(traj) if isinstance(objective, TargetHeight) else None
    provenance = {"objective": objective.name, "squat_percent": squat, "height_percent": height,
                  "optimizer": optimizer, "seed": seed, "evaluations": res.evaluations,
                  "start": start_label, "flight_height_m": summary["flight_height_m"],
                  "version": jumpsim.__version__}
    if optimizer == "cma":
        provenance["sigma0"] = sigma0  # CMA-ES's initial step, normalised (cmaes.py)
    if stall is not None:
        provenance["restarts"] = res.restarts  # evaluations at which a new run began
    if target is not None:
        provenance.update(target_flight_height_m=target, timing=timing, effort=effort, **space.describe(res.x))
    name = {"cma": "CMA-ES", "bremermann": "Bremermann's method"}[optimizer]
    if target is None:
        what = f"Maximal jump from the {squat:g}% squat"
    else:
        what = (f"Least-effort jump to {height:g}% of the maximal flight height ({target:.4f} m of "
                f"{max_height_m:.4f} m) from the {squat:g}% squat")
        if isinstance(space, MotorProgram):
            what += ", the maximal pattern's timing with amplitudes x " + ", ".join(
                f"{g:.3f} ({group})" for group, g in provenance["gains"].items())
    restarted = f", restarted after {', '.join(map(str, res.restarts))}" if res.restarts else ""
    description = f"{what}: {name}, seed {seed}, {res.evaluations} simulations of {duration:g} s{restarted}."
    result = OptimizationResult(best, summary, res.f, res.evaluations, res.history, provenance, target, effort_s,
                                res.stop, str(out) if out is not None else None, description)
    if out is not None:
        atomic_write_json(out, result.to_dict())
        checkpointer.remove()
    return result

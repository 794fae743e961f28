"""A search plan: what one optimization runs (objective and its space, start point, step) and what
identifies it (the checkpoint key) and describes it (the provenance), both built from the plan once.

    plan = plan_search(request, max_pattern)   # max_pattern: the squat's maximal jump, if it needs one
    plan.key(), plan.provenance(result, flight_height_m), plan.description(result)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import jumpsim
from jumpsim.model import build
from jumpsim.optimize.base import OptimizerResult
from jumpsim.optimize.objectives import MaxHeight, Pull, TargetHeight, countermovement_form, simulate_robust
from jumpsim.optimize.optimizers import OPTIMIZERS
from jumpsim.optimize.request import Request
from jumpsim.optimize.space import CMJ_FULL, FULL, MotorProgram
from jumpsim.optimize import starts
from jumpsim.pattern import Pattern
from jumpsim.pose import standing_start, start_state, typical_squat

GIVEN_LABEL = "given pattern"


@dataclass
class SearchPlan:
    request: Request
    objective: MaxHeight | TargetHeight   # scores points of objective.space
    x0: np.ndarray                        # the start point, in objective.space
    start_label: str
    refine: bool = False                  # x0 is already a good jump: small first steps (CMA-ES)
    max_height_m: float | None = None     # the maximal flight height a target height scales

    @property
    def optimizer(self):
        return OPTIMIZERS[self.request.optimizer]

    @property
    def target(self) -> float | None:
        return getattr(self.objective, "target", None)

    def key(self) -> dict:
        """What makes two searches the same search (a checkpoint resumes only its own)."""
        r, space = self.request, self.objective.space
        key = {"objective": self.objective.name, **_start_fields(r), "height_percent": r.height_percent,
               "target_flight_height_m": self.target, "optimizer": r.optimizer, "seed": r.seed,
               "duration": r.duration, "space": space.name, "x0": self.x0.tolist(), "version": jumpsim.__version__,
               **self.optimizer.settings(self)}
        if self.target is not None:
            key["effort"] = r.effort
        if isinstance(space, MotorProgram):
            key["program"] = space.program.vector().tolist()
        if self.objective.pull is not None:
            key["pull"] = {"anchor": self.objective.pull.anchor.tolist(), "weight_m": self.objective.pull.weight}
        if r.maximal and r.rotation_margin_deg:
            key["rotation_margin_deg"] = r.rotation_margin_deg
        return key

    def provenance(self, result: OptimizerResult, flight_height_m: float) -> dict:
        r = self.request
        prov = {"objective": self.objective.name, **_start_fields(r), "height_percent": r.height_percent,
                "optimizer": r.optimizer, "seed": r.seed, "evaluations": result.evaluations, "start": self.start_label,
                "flight_height_m": flight_height_m, "version": jumpsim.__version__}
        settings = self.optimizer.settings(self)
        if "sigma0" in settings:
            prov["sigma0"] = settings["sigma0"]  # CMA-ES's initial step, normalised (cmaes.py)
        if settings.get("stall") is not None:
            prov["restarts"] = result.restarts  # evaluations at which a new run began
        if self.target is not None:
            prov.update(target_flight_height_m=self.target, timing=r.timing, effort=r.effort,
                        **self.objective.space.describe(result.x))
        if self.objective.pull is not None:
            prov["pull"] = {"anchor": r.anchor_label or GIVEN_LABEL, "weight_m": self.objective.pull.weight}
        if r.maximal and r.rotation_margin_deg:
            prov["rotation_margin_deg"] = r.rotation_margin_deg
        return prov

    def description(self, result: OptimizerResult) -> str:
        r = self.request
        if r.motion == "cmj":
            loosely = " (held loosely: the approach)" if r.depth_approach else ""
            start = f"countermovement jump from standing to the {r.depth_percent:g}% depth{loosely}"
        else:
            start = f"jump from the {r.squat_percent:g}% squat"
        if self.target is None:
            what = f"Maximal {start}"
        else:
            what = (f"Least-effort {start}, to {r.height_percent:g}% of the maximal flight height ({self.target:.4f} m "
                    f"of {self.max_height_m:.4f} m)")
            gains = self.objective.space.describe(result.x).get("gains")
            if gains:
                what += ", the maximal pattern's timing with amplitudes x " + ", ".join(
                    f"{g:.3f} ({group})" for group, g in gains.items())
            shift = self.objective.space.describe(result.x).get("shift_s")
            if shift is not None:
                what += f", switched on {1000 * shift:+.1f} ms"
        restarted = f", restarted after {', '.join(map(str, result.restarts))}" if result.restarts else ""
        return (f"{what}: {self.optimizer.label}, seed {r.seed}, {result.evaluations} simulations of "
                f"{r.duration:g} s{restarted}.")


def _start_fields(request: Request) -> dict:
    """What says where a search starts: the squat jump's squat (as before the countermovement jump),
    or the motion and the countermovement jump's depth."""
    if request.motion == "cmj":
        approach = {"depth_approach": True} if request.depth_approach else {}
        return {"motion": "cmj", "depth_percent": request.depth_percent, **approach}
    return {"squat_percent": request.squat_percent}


def lowest_bcm_m(depth_percent: float, model=None) -> float:
    """A countermovement jump's lowest BCM height (m) for its depth in % of the typical squat's BCM height."""
    return depth_percent / 100.0 * float(typical_squat(model).bcm[2])


def needs_maximal_pattern(request: Request) -> bool:
    """A lower jump needs its squat's (or depth's) maximal pattern: for its flight height if not given,
    and as the motor program whose timing it keeps, or (a countermovement jump's) the pattern whose
    magnitudes a free search starts from, if no other is given."""
    return not request.maximal and (request.max_height_m is None or (
        request.x0 is None and (request.timing == "maximal" or request.motion == "cmj")))


def plan_search(request: Request, max_pattern: Pattern | None = None) -> SearchPlan:
    """The plan of a request; `max_pattern` is the squat's maximal pattern where needs_maximal_pattern."""
    model = build()
    cmj = request.motion == "cmj"
    start = standing_start(model) if cmj else start_state(request.squat_percent, model)
    settings = dict(duration=request.duration, model=model, nthread=request.nthread)
    pull = Pull(request.anchor.vector(), request.pull_m) if request.anchor is not None else None
    lowest = lowest_bcm_m(request.depth_percent, model) if cmj else None
    if request.maximal:
        form = countermovement_form(lowest, maximal=True, approach=request.depth_approach) if cmj else {}
        objective = MaxHeight(start, pull=pull, rotation_margin_deg=request.rotation_margin_deg,
                              space=CMJ_FULL if cmj else FULL, **form, **settings)
        if request.x0 is not None and cmj:
            pattern, label = starts.depth_matched(request.x0, objective, request.x0_label or GIVEN_LABEL)
            return SearchPlan(request, objective, pattern.vector(), label, refine=request.refine)
        if request.x0 is not None:
            return SearchPlan(request, objective, request.x0.vector(), request.x0_label or GIVEN_LABEL,
                              refine=request.refine)
        if cmj:
            pattern, label = starts.default_cmj_start(request.depth_percent, objective)
        else:
            pattern, label = starts.default_max_start(request.squat_percent, objective)
        return SearchPlan(request, objective, pattern.vector(), label, refine=not label.startswith(starts.NAIVE_LABELS))
    form = countermovement_form(lowest, maximal=False) if cmj else {}
    max_height = request.max_height_m or maximal_flight_height(max_pattern, start, settings)
    space, x0, label = _target_start(request, max_pattern)
    objective = TargetHeight.from_percent(start, request.height_percent, max_height, effort=request.effort,
                                          space=space, pull=pull, **form, **settings)
    return SearchPlan(request, objective, x0, label, refine=request.refine, max_height_m=max_height)


def maximal_flight_height(pattern: Pattern, start, settings: dict) -> float:
    """The flight height (m) of a maximal pattern from its start, scored as the maximal search scores it."""
    traj = simulate_robust([pattern], start, settings["duration"], settings["model"])[0]
    if traj is None:
        raise RuntimeError("the maximal-jump pattern's simulation went unstable")
    height = MaxHeight(start, **settings).score_trajectory(traj).flight_height_m
    if height <= 0:
        raise RuntimeError(f"the maximal-jump pattern does not take off within the {settings['duration']:g} s "
                           "simulated: no target height to scale")
    return height


def _target_start(request: Request, max_pattern: Pattern | None) -> tuple:
    """The space, start point and its label of a lower jump's search."""
    gain = request.height_percent / 100.0
    given = request.x0_label or GIVEN_LABEL
    if request.timing == "maximal":
        space = MotorProgram(request.x0 or max_pattern)
        program = given if request.x0 is not None else "the maximal pattern"
        if request.start_gains is not None:
            x0 = np.append(request.start_gains, space.start(gain)[2:])
            return space, x0, f"{program}: its timing, from gains {request.start_gains}"
        return space, space.start(gain), f"{program}: its timing, amplitudes x {gain:g}"
    space = CMJ_FULL if request.motion == "cmj" else FULL
    if request.x0 is not None:
        return space, request.x0.vector(), given
    base = max_pattern or starts.shipped_max_pattern(request.squat_percent) or starts.naive_start()
    return space, base.with_magnitude(base.magnitude * gain).vector(), f"maximal pattern, magnitudes x {gain:g}"

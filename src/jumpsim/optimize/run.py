"""An optimal excitation pattern from a start squat, in one call.

    from jumpsim.optimize import optimize, optimize_request, Request
    res = optimize(squat_percent=100, height_percent=100, optimizer="cma", seed=0, out="max.json")
    res = optimize_request(Request(95, 60, seed=1), out="cell.json", progress=False)   # the same
    res.pattern, res.metrics, res.provenance

height_percent 100 maximises the apex height of the BCM; below 100 it finds the least-effort
pattern whose flight height is within 1 mm of height_percent % of the maximal flight height from the
same start (objectives.TargetHeight), by default keeping the maximal pattern's timing (request.Request
lists every option). The maximal pattern is the shipped grid's maximal cell of that squat, else
it is optimized first (with the same optimizer, seed and budget; with `out`, its result is kept as
`OUT.max_height.json` and reused by a rerun).

With `out`, the optimizer state is checkpointed to `OUT.checkpoint.pkl` every `checkpoint_every`
evaluations and on interruption; running the same call again resumes from it (a checkpoint of a
different problem is refused with CheckpointError), and it is deleted once the pattern file is
written (atomically: the pattern, a description and the provenance).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from threadpoolctl import threadpool_limits

from jumpsim.files import atomic_write_json
from jumpsim.metrics import metrics
from jumpsim.optimize.checkpoint import Checkpointer, checkpoint_path
from jumpsim.optimize.objectives import TargetHeight, simulate_robust
from jumpsim.optimize.plan import SearchPlan, needs_maximal_pattern, plan_search
from jumpsim.optimize.request import Request
from jumpsim.optimize import starts
from jumpsim.pattern import PATTERN_TYPES, Pattern

MAX_STAGE_SUFFIX = ".max_height.json"
APPROACH_SUFFIX = ".depth_approach.json"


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


def optimize(squat_percent: float | None = None, height_percent: float = 100.0, *, out: str | os.PathLike | None = None,
             progress: bool = True, **options) -> OptimizationResult:
    """The optimal pattern for a jump of `height_percent` from the `squat_percent` squat; `options`
    are the other fields of request.Request. `out`: the pattern file to write (and checkpoint beside);
    `progress`: a progress bar on stderr."""
    return optimize_request(Request(squat_percent, height_percent, **options), out=out, progress=progress)


def optimize_request(request: Request, out: str | os.PathLike | None = None, progress: bool = True
                     ) -> OptimizationResult:
    _check_out(out)
    if needs_approach_stage(request):
        request = approach_stage(request, out, progress)
    max_pattern = maximal_pattern(request, out, progress) if needs_maximal_pattern(request) else None
    plan = plan_search(request, max_pattern)
    checkpointer = Checkpointer(checkpoint_path(out) if out is not None else None, plan.key(),
                                request.checkpoint_every)
    with threadpool_limits(limits=1):  # pycma's linear algebra rounds alike on every machine
        found = plan.optimizer.minimize(plan, checkpointer, progress)
    result = _result(plan, found, out)
    if out is not None:
        atomic_write_json(out, result.to_dict())
        checkpointer.remove()
    return result


def _check_out(out) -> None:
    if out is None:
        return
    parent = Path(out).resolve().parent
    if not parent.is_dir():
        raise ValueError(f"out = {str(out)!r}: its directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"out = {str(out)!r}: its directory is not writable")


def _result(plan: SearchPlan, found, out) -> OptimizationResult:
    """The best point re-simulated whole, with its metrics, provenance and description."""
    objective = plan.objective
    best = objective.space.pattern(found.x)
    traj = simulate_robust([best], objective.start, objective.duration, objective.model)[0]
    if traj is None:  # possible for a maximal jump only, whose score saw the push-off alone
        raise RuntimeError(f"the best pattern's simulation goes unstable after take-off: {best.to_dict()}")
    summary = metrics(traj, model=objective.model).to_dict()
    effort = objective.effort(traj) if isinstance(objective, TargetHeight) else None
    return OptimizationResult(best, summary, found.f, found.evaluations, found.history,
                              plan.provenance(found, summary["flight_height_m"]), plan.target, effort, found.stop,
                              str(out) if out is not None else None, plan.description(found))


def _read_stage(path: Path, expect: dict, motion: str) -> Pattern | None:
    """A maximal-jump stage file written by an earlier run with the same settings, or None."""
    try:
        doc = json.loads(path.read_text())
        prov = doc.get("provenance", {})
        if all(prov.get(k) == v for k, v in expect.items()):
            return PATTERN_TYPES[motion].from_dict(doc)
    except (OSError, ValueError):
        pass
    return None


def maximal_pattern(request: Request, out=None, progress: bool = True) -> Pattern:
    """The maximal jump's pattern from the request's squat (a countermovement jump's: to its depth):
    shipped, else an earlier run's stage file (OUT.max_height.json), else optimized now (into that file)."""
    cmj = request.motion == "cmj"
    pattern = None if cmj else starts.shipped_max_pattern(request.squat_percent)
    if pattern is not None:
        return pattern
    stage = Path(str(out) + MAX_STAGE_SUFFIX) if out is not None else None
    where = {"motion": "cmj", "depth_percent": request.depth_percent} if cmj else {"squat_percent": request.squat_percent}
    expect = {"objective": "max_height", **where, "optimizer": request.optimizer, "seed": request.seed}
    if stage is not None and stage.exists():
        pattern = _read_stage(stage, expect, request.motion)
    if pattern is None:
        pattern = optimize_request(request.maximal_stage(), out=stage, progress=progress).pattern
    return pattern


def needs_approach_stage(request: Request) -> bool:
    """A maximal countermovement jump with its depth held tightly and no start given: from the naive
    start (no countermovement jump is shipped yet) such a search settles on a poor jump (0.296 m of
    flight at 100 %, docs/cmj.md), so an approach with the depth held loosely comes first."""
    return request.motion == "cmj" and request.maximal and not request.depth_approach and request.x0 is None


def approach_stage(request: Request, out=None, progress: bool = True) -> Request:
    """The request starting from its approach: a search with the depth held loosely
    (Request.depth_approach; OUT.depth_approach.json, reused by a rerun) with the request's optimizer,
    seed and budget, whose pattern the plan then moves to the depth (starts.depth_matched)."""
    stage = Path(str(out) + APPROACH_SUFFIX) if out is not None else None
    expect = {"objective": "max_height", "motion": "cmj", "depth_percent": request.depth_percent,
              "depth_approach": True, "optimizer": request.optimizer, "seed": request.seed}
    pattern = _read_stage(stage, expect, "cmj") if stage is not None and stage.exists() else None
    if pattern is None:
        loose = replace(request, depth_approach=True, anchor=None, anchor_label=None, pull_m=0.0)
        pattern = optimize_request(loose, out=stage, progress=progress).pattern
    label = f"the approach ({stage.name})" if stage is not None else "the approach"
    return replace(request, x0=pattern, x0_label=label)

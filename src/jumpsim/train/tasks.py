"""The grid as tasks: each an optimization whose start depends on cells already found.

    tasks = grid_tasks(spec)              # name -> Task, in dependency order
    request = tasks[name].request(done)   # done: name -> finished result document

The origin cell is chosen, not optimized: the best of the origin runs (ORIGIN_RUN names them). A
countermovement jump grid's origin runs start as `jumpsim optimize` does without a start (its
approach, then the depth held: run.approach_stage); its other cells as the squat jump's do, each
maximal one moved to its depth first (starts.depth_matched).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from jumpsim.optimize.request import Request
from jumpsim.optimize.starts import NAIVE_LABEL, naive_start
from jumpsim.pattern import PATTERN_TYPES, Pattern
from jumpsim.train.spec import GridSpec

THREADS_PER_TASK = 1  # one worker process per core runs one cell at a time


WARM = "origin_warm"  # the origin run that refines spec.origin_start


def origin_run(seed: int) -> str:
    return f"origin_seed{seed}"


def origin_runs(spec: GridSpec) -> list[str]:
    return [origin_run(s) for s in spec.origin_seeds] + ([WARM] if spec.origin_start is not None else [])


@dataclass(frozen=True)
class Task:
    name: str
    squat: float
    height: float
    deps: tuple[str, ...]
    spec: GridSpec
    seed: int

    @property
    def is_cell(self) -> bool:
        return not self.name.startswith("origin_")

    def request(self, done: dict[str, dict]) -> Request:
        """The optimization of this task, given the finished documents of its dependencies."""
        spec = self.spec
        common = dict(seed=self.seed, nthread=THREADS_PER_TASK, checkpoint_every=spec.checkpoint_every,
                      **spec.start_fields(self.squat))
        maximal = dict(rotation_margin_deg=spec.rotation_margin_deg)
        if self.name == WARM:  # refining a given good jump (small steps, no restarts)
            return Request(height_percent=100.0, budget=spec.origin_budget,
                           x0=PATTERN_TYPES[spec.motion].from_vector(spec.origin_start),
                           x0_label="the grid's origin_start", refine=True, restarts=False, **maximal, **common)
        naive = dict(x0=naive_start(), x0_label=NAIVE_LABEL) if spec.motion == "sj" else {}
        if not self.is_cell:  # an origin run: from the naive jump, restarting when it stalls
            return Request(height_percent=100.0, budget=spec.origin_budget, **naive, **maximal, **common)
        if self.height >= 100.0 and not self.deps:  # a maximal cell searched on its own (maximal_start naive)
            return Request(height_percent=100.0, budget=spec.maximal_budget, **naive, **maximal, **common)
        source = self.deps[0]
        pattern = Pattern.from_dict(done[source])
        if self.height >= 100.0:  # continued from the inner neighbour, pulled towards it
            return Request(height_percent=100.0, budget=spec.maximal_budget, x0=pattern, x0_label=source,
                           refine=True, anchor=pattern, anchor_label=source, pull_m=spec.pull_m,
                           restarts=False, **maximal, **common)
        # a lower cell: in its squat's maximal program, continued from the next higher height's gains
        gains = done[self.deps[1]]["provenance"].get("gains") if len(self.deps) > 1 else None
        start = None if gains is None else (gains["monoarticular"], gains["biarticular"])
        return Request(height_percent=self.height, budget=spec.lower_budget, x0=pattern, x0_label=source,
                       max_height_m=done[source]["provenance"]["flight_height_m"], start_gains=start,
                       refine=start is not None, **common)

def retry_of(request: Request) -> Request | None:
    """What a task searches if its request's result misses its height: a lower cell continued from the
    next higher height's gains is searched again from its maximal program's own start (continuing
    can lead into a dip that is never braked, a jump that never takes off); None for the others."""
    if request.start_gains is None:
        return None
    return replace(request, start_gains=None, refine=False)


def grid_tasks(spec: GridSpec) -> dict[str, Task]:
    """Every task of the grid: the origin runs, the maximal cells outwards from the origin, the
    lower cells of each squat after its maximal one, each from the next higher height's gains."""
    cell_name = spec.cell
    tasks = {origin_run(s): Task(origin_run(s), spec.origin, 100.0, (), spec, s) for s in spec.origin_seeds}
    if spec.origin_start is not None:
        tasks[WARM] = Task(WARM, spec.origin, 100.0, (), spec, spec.seed)
    for squat in sorted(spec.squats, key=lambda s: abs(s - spec.origin)):
        inner = spec.inner_neighbour(squat)
        if inner is not None:
            name = cell_name(squat, 100.0)
            deps = (cell_name(inner, 100.0),) if spec.maximal_start == "neighbour" else ()
            tasks[name] = Task(name, squat, 100.0, deps, spec, spec.seed)
    lower = sorted((h for h in spec.heights if h < 100.0), reverse=True)
    for squat in spec.squats:
        for higher, height in zip([100.0] + lower, lower):
            deps = (cell_name(squat, 100.0),) + ((cell_name(squat, higher),) if higher < 100.0 else ())
            name = cell_name(squat, height)
            tasks[name] = Task(name, squat, height, deps, spec, spec.seed)
    return tasks


def best_origin_run(spec: GridSpec, done: dict[str, dict]) -> dict:
    """The origin cell: the origin run with the best score (the maximal objective, lower is better)."""
    names = origin_runs(spec)
    best = min(names, key=lambda name: done[name]["provenance"]["score"])
    doc = done[best]
    return {**doc, "provenance": {**doc["provenance"], "procedure": f"the best of the origin runs "
                                  f"{', '.join(names)}: {best}"}}

"""Builds (or resumes) a training grid: every cell an optimization, run where the executor runs it.

    cells = build_grid("grid/", GridSpec(), make_executor())   # name -> result document

The client (this process) owns the store: it submits each task once its dependencies are finished
and a worker is idle (so the maximal family, which each lower cell of its squat waits for, goes
first), writes each result atomically as it arrives, and shows a progress bar over the cells. A task lost
with its worker is submitted again (it resumes from its checkpoint); a rerun after the whole run was
killed skips what is finished.
"""
from __future__ import annotations

import sys
from pathlib import Path

from tqdm import tqdm

from jumpsim.optimize.objectives import TOLERANCE_M
from jumpsim.optimize.run import optimize_request
from jumpsim.optimize.request import Request
from jumpsim.train.spec import GridSpec
from jumpsim.train.store import GridStore, read_result
from jumpsim.train.tasks import Task, best_origin_run, grid_tasks, retry_of

MAX_ATTEMPTS = 3  # of a task whose worker died


def run_task(request: Request, work: str | None, retry: Request | None = None) -> dict:
    """On a worker: the task's result document (pattern file, its provenance with the score). With a
    work file on a file system this worker shares, the optimization is checkpointed beside it and a
    finished one is not run again. A result that misses its target height by more than the
    objectives' tolerance is searched again by `retry` (if given; its work file beside), and the
    better of the two kept, its provenance recording the first one's score."""
    doc = _optimized(request, work)
    if retry is None or not _misses_target(doc["provenance"]):
        return doc
    again = _optimized(retry, None if work is None else str(retry_path(Path(work))))
    if again["provenance"]["score"] >= doc["provenance"]["score"]:
        return doc
    again["provenance"]["first_search_score"] = doc["provenance"]["score"]
    return again


def _misses_target(provenance: dict) -> bool:
    target = provenance.get("target_flight_height_m")
    return target is not None and abs(provenance["flight_height_m"] - target) > TOLERANCE_M


def retry_path(work: Path) -> Path:
    return work.with_name(work.stem + ".retry.json")


def _optimized(request: Request, work: str | None) -> dict:
    out = Path(work) if work is not None and Path(work).parent.is_dir() else None
    if out is not None and out.exists():
        return read_result(out)
    result = optimize_request(request, out=out, progress=False)
    doc = result.to_dict()
    doc["provenance"]["score"] = result.score
    return doc


class _Build:
    def __init__(self, store: GridStore, executor, progress: bool):
        self.store, self.executor = store, executor
        self.tasks = grid_tasks(store.spec)
        self.done = store.finished()
        self.running: dict = {}  # future -> task name
        self.attempts: dict[str, int] = {}
        self.origin = store.spec.cell(store.spec.origin, 100.0)
        self.bar = tqdm(total=len(store.spec.cells()), unit="cell", desc="grid", file=sys.stderr,
                        disable=not progress, dynamic_ncols=True)
        self._choose_origin()
        self.bar.update(sum(1 for (s, h) in store.spec.cells() if store.spec.cell(s, h) in self.done))

    def _choose_origin(self) -> None:
        runs = [t for t in self.tasks.values() if not t.is_cell]
        if self.origin not in self.done and all(t.name in self.done for t in runs):
            self._finish(self.origin, best_origin_run(self.store.spec, self.done), is_cell=True)

    def _finish(self, name: str, doc: dict, is_cell: bool) -> None:
        self.store.write(name, doc, is_cell)
        for work in (self.store.work_path(name), retry_path(self.store.work_path(name))):
            work.unlink(missing_ok=True)  # the result is in the store now
        self.done[name] = doc
        if is_cell and hasattr(self, "bar"):
            self.bar.update(1)

    def _submit_ready(self) -> None:
        """As many ready tasks as there are idle workers, in the tasks' order: the maximal family
        (the grid's critical path: each cell waits for its neighbour) before the lower cells."""
        busy = set(self.running.values())
        ready = [t for t in self.tasks.values()
                 if t.name not in self.done and t.name not in busy and all(d in self.done for d in t.deps)]
        for task in ready[:max(self.executor.slots() - len(self.running), 0)]:
            self._submit(task)

    def _submit(self, task: Task) -> None:
        self.attempts[task.name] = self.attempts.get(task.name, 0) + 1
        request = task.request(self.done)
        future = self.executor.submit(run_task, request, str(self.store.work_path(task.name)), retry_of(request))
        self.running[future] = task.name

    def _collect(self) -> None:
        lost = []
        for future in self.executor.wait_any(self.running):
            name = self.running.pop(future)
            error = future.exception()
            if error is None:
                self._finish(name, future.result(), self.tasks[name].is_cell)
                if not self.tasks[name].is_cell:
                    self._choose_origin()
            elif self.executor.lost(error) and self.attempts[name] < MAX_ATTEMPTS:
                lost.append(name)
            else:
                raise RuntimeError(f"grid task {name} failed: {error}") from error
        if lost:
            if self.executor.recover():  # the other running tasks were lost with it
                lost += list(self.running.values())
                self.running.clear()
            for name in lost:
                self._submit(self.tasks[name])

    def run(self) -> dict[str, dict]:
        cells = [self.store.spec.cell(s, h) for s, h in self.store.spec.cells()]
        try:
            while not all(c in self.done for c in cells):
                self._submit_ready()
                if not self.running:
                    raise RuntimeError("grid: nothing to run but cells missing (a dependency cycle?)")
                self._collect()
        finally:
            self.bar.close()
        return {c: self.done[c] for c in cells}


def build_grid(store: str | Path, spec: GridSpec | None = None, executor=None, progress: bool = True
               ) -> dict[str, dict]:
    """Builds the grid of `spec` (default: GridSpec()) in `store`, or finishes it; returns its cells."""
    from jumpsim.train.executors import make_executor
    own = executor is None
    executor = executor or make_executor()
    try:
        return _Build(GridStore.open(store, spec or GridSpec()), executor, progress).run()
    finally:
        if own:
            executor.close()

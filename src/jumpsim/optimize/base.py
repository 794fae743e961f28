"""What both optimizers share: the evaluation budget, the best point, the history, the progress
bar (tqdm on stderr) and the checkpoint at iteration boundaries."""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from tqdm import tqdm

from jumpsim.checks import integer_in
from jumpsim.optimize.checkpoint import Checkpointer


@dataclass
class OptimizerResult:
    x: np.ndarray                 # best point found (physical units)
    f: float                      # its score
    evaluations: int
    history: list[dict] = field(default_factory=list)  # per iteration: evaluations, best_score, elapsed_s
    stop: str = ""                # why it stopped
    restarts: list[int] = field(default_factory=list)  # evaluations at which a new run began (CMA-ES)


def check_budget(budget) -> int:
    return integer_in("budget", budget, 1)


def check_seed(seed) -> int:
    return integer_in("seed", seed, 0, 2 ** 32 - 1)


class Tracker:
    """Counts evaluations, keeps the best, shows progress, checkpoints at iteration ends."""

    def __init__(self, objective: Callable, budget: int, checkpointer: Checkpointer | None = None,
                 progress: bool = True, describe: Callable[[float], str] | None = None, label: str = ""):
        self.objective = objective
        self.budget = check_budget(budget)
        self.checkpointer = checkpointer
        self.describe = describe or (lambda f: f"best {f:.5g}")
        self.evaluations = 0
        self.best_x: np.ndarray | None = None
        self.best_f = np.inf
        self.history: list[dict] = []
        self._elapsed_before = 0.0
        self._t0 = time.perf_counter()
        self.bar = tqdm(total=self.budget, unit="sim", desc=label or None, file=sys.stderr,
                        disable=not progress, dynamic_ncols=True, leave=True)

    @property
    def remaining(self) -> int:
        return self.budget - self.evaluations

    @property
    def elapsed(self) -> float:
        return self._elapsed_before + time.perf_counter() - self._t0

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        f = np.asarray(self.objective(X), float)
        if f.shape != (len(X),) or not np.isfinite(f).all():
            raise RuntimeError(f"objective returned {f!r} for {len(X)} points: needs one finite score each")
        self.evaluations += len(X)
        i = int(np.argmin(f))
        if f[i] < self.best_f:
            self.best_f, self.best_x = float(f[i]), X[i].copy()
        self.bar.update(len(X))
        self.bar.set_postfix_str(self.describe(self.best_f), refresh=False)
        return f

    def end_iteration(self, optimizer_state: dict) -> None:
        self.history.append({"evaluations": self.evaluations, "best_score": self.best_f,
                             "elapsed_s": round(self.elapsed, 3)})
        if self.checkpointer is not None:
            self.checkpointer.snapshot({"evaluations": self.evaluations, "best_x": self.best_x,
                                        "best_f": self.best_f, "history": self.history,
                                        "elapsed_s": self.elapsed, "optimizer": optimizer_state})

    def resume(self) -> dict | None:
        """The optimizer state of a matching checkpoint (restoring the tracker), or None."""
        if self.checkpointer is None:
            return None
        state = self.checkpointer.load()
        if state is None:
            return None
        self.evaluations = state["evaluations"]
        self.best_x, self.best_f = state["best_x"], state["best_f"]
        self.history = list(state["history"])
        self._elapsed_before, self._t0 = state["elapsed_s"], time.perf_counter()
        self.bar.update(min(self.evaluations, self.budget))
        self.bar.set_postfix_str(self.describe(self.best_f), refresh=False)
        return state["optimizer"]

    def interrupted(self) -> None:
        if self.checkpointer is not None:
            self.checkpointer.flush()
        self.bar.close()

    def finish(self, stop: str, restarts: list[int] | None = None) -> OptimizerResult:
        self.bar.close()
        return OptimizerResult(self.best_x.copy(), self.best_f, self.evaluations, list(self.history), stop,
                               list(restarts or []))

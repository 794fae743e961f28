"""CMA-ES (pycma's ask/tell) on the 39 pattern parameters.

The search runs in normalised coordinates z in [0, 1]^39 (x = lower + z * (upper - lower)), so one
step size fits onsets (0..0.5 s) and magnitudes (0..1) alike; pycma's `bounds` option ([0, 1],
its BoundTransform: every asked point is mapped into the box) keeps every evaluated pattern inside
the bounds. Every random number comes from one numpy Generator seeded with `seed` (passed as
pycma's `randn`; numpy's global random state is not used), so a seed reproduces a run bit for bit,
and the whole population of a generation is evaluated in one batched call.
"""
from __future__ import annotations

import pickle
from typing import Callable

import cma
import numpy as np

from jumpsim.optimize.base import OptimizerResult, Tracker, check_budget, check_seed
from jumpsim.optimize.checkpoint import Checkpointer

DEFAULT_SIGMA0 = 0.15  # in normalised coordinates (a fraction of each parameter's range)


class SeededRandn:
    """pycma's `randn` option from a numpy Generator (picklable, so checkpoints carry its state)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


def default_popsize(n: int) -> int:
    return 4 + int(3 * np.log(n))


def minimize_cma(objective: Callable[[np.ndarray], np.ndarray], x0, lower, upper, budget: int, seed: int = 0,
                 popsize: int | None = None, sigma0: float = DEFAULT_SIGMA0,
                 checkpointer: Checkpointer | None = None, progress: bool = True,
                 describe: Callable[[float], str] | None = None) -> OptimizerResult:
    """Minimises `objective` ((m, n) points -> (m,) finite scores) from x0 within [lower, upper] with at
    most `budget` evaluations (x0 itself is the first). Resumes from `checkpointer` if it holds a
    state of the same problem."""
    budget, seed = check_budget(budget), check_seed(seed)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    span = upper - lower
    n = len(lower)
    popsize = default_popsize(n) if popsize is None else popsize
    if isinstance(popsize, bool) or not isinstance(popsize, (int, np.integer)) or popsize < 2:
        raise ValueError(f"popsize = {popsize!r}: must be an integer >= 2")
    if budget < popsize + 1:
        raise ValueError(f"budget = {budget}: CMA-ES needs at least popsize + 1 = {popsize + 1} evaluations")
    to_x = lambda z: lower + np.clip(np.asarray(z, float), 0.0, 1.0) * span  # noqa: E731

    tracker = Tracker(objective, budget, checkpointer, progress, describe, label="CMA-ES")
    try:
        state = tracker.resume()
        if state is None:
            z0 = np.clip((np.asarray(x0, float) - lower) / span, 0.0, 1.0)
            es = cma.CMAEvolutionStrategy(z0, sigma0, {
                "bounds": [0.0, 1.0], "popsize": int(popsize), "seed": np.nan, "randn": SeededRandn(seed),
                "verbose": -9, "verb_log": 0, "verb_disp": 0, "maxfevals": np.inf, "tolflatfitness": 10})
            tracker.evaluate(to_x(z0)[None, :])
            tracker.end_iteration({"es": pickle.dumps(es)})
        else:
            es = pickle.loads(state["es"])
        stop = ""
        while True:
            if es.stop():
                stop = "cma: " + ", ".join(f"{k}={v}" for k, v in es.stop().items())
                break
            if tracker.remaining < es.popsize:
                stop = "budget"
                break
            Z = es.ask()
            f = tracker.evaluate(np.array([to_x(z) for z in Z]))
            es.tell(Z, f.tolist())
            tracker.end_iteration({"es": pickle.dumps(es)})
    except BaseException:
        tracker.interrupted()
        raise
    return tracker.finish(stop)

"""CMA-ES (pycma's ask/tell) on the 39 pattern parameters.

The search runs in normalised coordinates z in [0, 1]^39 (x = lower + z * (upper - lower)), so one
step size fits onsets (0..0.5 s) and magnitudes (0..1) alike; pycma's `bounds` option ([0, 1],
its BoundTransform: every asked point is mapped into the box) keeps every evaluated pattern inside
the bounds. Every random number comes from one numpy Generator seeded with `seed` (passed as
pycma's `randn`; numpy's global random state is not used), so a seed reproduces a run bit for bit,
and the whole population of a generation is evaluated in one batched call.

Restarts (`stall`): a run that settles in a local optimum stays there (some seeds of the maximal
jump from the naive start do; docs/optimal-jumps.md). With stall = (evaluations, tolerance), when the current run's best has improved by less than
`tolerance` over its last `evaluations` evaluations, or pycma stops it, a new run starts from x0 with
sigma0, the same population size and the random stream continued: an independent restart (as in
IPOP-CMA-ES, Auger & Hansen 2005, without its growing population, which costs more evaluations
than a short budget has). The best point over all runs is the result.
"""
from __future__ import annotations

import pickle
from typing import Callable

import cma
import numpy as np

from jumpsim.checks import integer_in, number_in
from jumpsim.optimize.base import OptimizerResult, Tracker, check_budget, check_seed
from jumpsim.optimize.checkpoint import Checkpointer

DEFAULT_SIGMA0 = 0.15  # in normalised coordinates (a fraction of each parameter's range)
# From a start that is already a good jump (a shipped optimum or a blend of two) a step of 0.15
# leaves its basin and finds nothing better; small steps refine it (docs/optimal-jumps.md).
REFINE_SIGMA0 = 0.02
# A countermovement jump's search from its naive start: measured when its times spanned 1 s, 0.15 of the
# range moved every switch by 150 ms and 5000 simulations found nothing better than the start; 0.03 rose
# 11 cm in 3000 (docs/cmj.md)
CMJ_SIGMA0 = 0.03


class SeededRandn:
    """pycma's `randn` option from a numpy Generator (picklable, so checkpoints carry its state)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


def default_popsize(n: int) -> int:
    return 4 + int(3 * np.log(n))


def check_stall(stall) -> tuple[int, float] | None:
    if stall is None:
        return None
    try:
        evaluations, tolerance = stall
    except (TypeError, ValueError):
        raise ValueError(f"stall = {stall!r}: must be None or (evaluations, tolerance)") from None
    return (integer_in("stall evaluations", evaluations, 1),
            number_in("stall tolerance", tolerance, 0.0, float("inf")))


def stalled(run_best: list[tuple[int, float]], evaluations: int, tolerance: float) -> bool:
    """Whether a run's best (its (evaluations, best score) after each generation) improved by less
    than `tolerance` over its last `evaluations` evaluations."""
    now, best = run_best[-1]
    before = [f for e, f in run_best if e <= now - evaluations]
    return bool(before) and before[-1] - best < tolerance


def minimize_cma(objective: Callable[[np.ndarray], np.ndarray], x0, lower, upper, budget: int, seed: int = 0,
                 popsize: int | None = None, sigma0: float = DEFAULT_SIGMA0,
                 checkpointer: Checkpointer | None = None, progress: bool = True,
                 describe: Callable[[float], str] | None = None,
                 stall: tuple[int, float] | None = None) -> OptimizerResult:
    """Minimises `objective` ((m, n) points -> (m,) finite scores) from x0 within [lower, upper] with at
    most `budget` evaluations (x0 itself is the first), restarting from x0 when a run stalls (`stall`,
    see the module). Resumes from `checkpointer` if it holds a state of the same problem."""
    budget, seed = check_budget(budget), check_seed(seed)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    span = upper - lower
    n = len(lower)
    popsize = default_popsize(n) if popsize is None else popsize
    popsize = integer_in("popsize", popsize, 2)
    if budget < popsize + 1:
        raise ValueError(f"budget = {budget}: CMA-ES needs at least popsize + 1 = {popsize + 1} evaluations")
    stall = check_stall(stall)
    to_x = lambda z: lower + np.clip(np.asarray(z, float), 0.0, 1.0) * span  # noqa: E731
    z0 = np.clip((np.asarray(x0, float) - lower) / span, 0.0, 1.0)

    def new_run(randn: SeededRandn) -> cma.CMAEvolutionStrategy:
        return cma.CMAEvolutionStrategy(z0, sigma0, {
            "bounds": [0.0, 1.0], "popsize": int(popsize), "seed": np.nan, "randn": randn,
            "verbose": -9, "verb_log": 0, "verb_disp": 0, "maxfevals": np.inf, "tolflatfitness": 10})

    tracker = Tracker(objective, budget, checkpointer, progress, describe, label="CMA-ES")
    try:
        state = tracker.resume()
        if state is None:
            es = new_run(SeededRandn(seed))
            tracker.evaluate(to_x(z0)[None, :])
            run_best, restarts = [], []  # the current run's (evaluations, best score); restart evaluations
            tracker.end_iteration({"es": pickle.dumps(es), "run_best": run_best, "restarts": restarts})
        else:
            es = pickle.loads(state["es"])
            run_best, restarts = state.get("run_best", []), state.get("restarts", [])  # none before restarts
        stop = ""
        while True:
            ended = es.stop() or (stall is not None and run_best and stalled(run_best, *stall))
            if ended and stall is None:
                stop = "cma: " + ", ".join(f"{k}={v}" for k, v in es.stop().items())
                break
            if tracker.remaining < es.popsize:
                stop = "budget"
                break
            if ended:
                es, run_best = new_run(es.opts["randn"]), []
                restarts.append(tracker.evaluations)
            Z = es.ask()
            f = tracker.evaluate(np.array([to_x(z) for z in Z]))
            es.tell(Z, f.tolist())
            run_best.append((tracker.evaluations, min(f.min(), run_best[-1][1]) if run_best else f.min()))
            tracker.end_iteration({"es": pickle.dumps(es), "run_best": run_best, "restarts": restarts})
    except BaseException:
        tracker.interrupted()
        raise
    if restarts:
        stop += "; restarted after " + ", ".join(map(str, restarts)) + " evaluations"
    return tracker.finish(stop, restarts)

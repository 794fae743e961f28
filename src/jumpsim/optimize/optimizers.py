"""The optimizers behind one interface, chosen by name from OPTIMIZERS.

    optimizer = OPTIMIZERS["cma"]
    optimizer.settings(plan)                          # its settings for this search (key, provenance)
    optimizer.minimize(plan, checkpointer, progress)  # -> base.OptimizerResult

A plan (plan.SearchPlan) gives the objective (with its search space), the start point and the
request (budget, seed and the optimizer's options).
"""
from __future__ import annotations

from jumpsim.optimize.base import OptimizerResult
from jumpsim.optimize.bremermann import minimize_bremermann
from jumpsim.optimize.checkpoint import Checkpointer
from jumpsim.optimize.cmaes import CMJ_SIGMA0, DEFAULT_SIGMA0, REFINE_SIGMA0, minimize_cma


class CMAES:
    """pycma's CMA-ES (cmaes.py); small first steps when refining a good jump (a countermovement
    jump's: always smaller, its times span 1.5 s), restarts when stalled."""
    name = "cma"
    label = "CMA-ES"

    def settings(self, plan) -> dict:
        stall = plan.objective.restart_stall if plan.request.restarts else None
        full_cmj = plan.request.motion == "cmj" and plan.objective.space.name == "free"
        sigma0 = REFINE_SIGMA0 if plan.refine else CMJ_SIGMA0 if full_cmj else DEFAULT_SIGMA0
        return {"popsize": plan.request.popsize, "sigma0": sigma0,
                "stall": None if stall is None else list(stall)}

    def minimize(self, plan, checkpointer: Checkpointer | None, progress: bool) -> OptimizerResult:
        s = self.settings(plan)
        lower, upper = plan.objective.space.bounds()
        return minimize_cma(plan.objective, plan.x0, lower, upper, plan.request.budget, plan.request.seed,
                            popsize=s["popsize"], sigma0=s["sigma0"], stall=s["stall"], checkpointer=checkpointer,
                            progress=progress, describe=plan.objective.describe)


class Bremermann:
    """Bremermann's method (bremermann.py), the paper's optimizer."""
    name = "bremermann"
    label = "Bremermann's method"

    def settings(self, plan) -> dict:
        return {"directions": plan.request.directions}

    def minimize(self, plan, checkpointer: Checkpointer | None, progress: bool) -> OptimizerResult:
        lower, upper = plan.objective.space.bounds()
        return minimize_bremermann(plan.objective, plan.x0, lower, upper, plan.request.budget, plan.request.seed,
                                   directions=plan.request.directions, checkpointer=checkpointer,
                                   progress=progress, describe=plan.objective.describe)


OPTIMIZERS = {o.name: o for o in (CMAES(), Bremermann())}

"""Optimal muscle excitation patterns: objectives, CMA-ES, Bremermann's method.

    from jumpsim.optimize import optimize
    result = optimize(squat_percent=100, height_percent=100, optimizer="cma", seed=0, out="max.json")

request: what is asked (validated); plan: what a search runs and how it is identified; run: the one
call; objectives and form: the scores; optimizers: CMA-ES (cmaes) and Bremermann's method
(bremermann) behind one interface; space: what they search (all 39 parameters, or a motor program's
amplitudes); starts: where a search starts; checkpoint: the resumable state.
"""
from jumpsim.optimize.base import OptimizerResult
from jumpsim.optimize.bremermann import minimize_bremermann
from jumpsim.optimize.checkpoint import CheckpointError
from jumpsim.optimize.cmaes import minimize_cma
from jumpsim.optimize.objectives import EFFORT_WEIGHTS, MaxHeight, TargetHeight
from jumpsim.optimize.optimizers import OPTIMIZERS
from jumpsim.optimize.request import DEFAULT_BUDGET, HEIGHT_RANGE, SQUAT_RANGE, TIMINGS, Request
from jumpsim.optimize.run import OptimizationResult, optimize, optimize_request
from jumpsim.optimize.space import FULL, MotorProgram

__all__ = ["optimize", "optimize_request", "Request", "OptimizationResult", "OptimizerResult", "MaxHeight",
           "TargetHeight", "minimize_cma", "minimize_bremermann", "CheckpointError", "FULL", "MotorProgram",
           "DEFAULT_BUDGET", "SQUAT_RANGE", "HEIGHT_RANGE", "OPTIMIZERS", "TIMINGS", "EFFORT_WEIGHTS"]

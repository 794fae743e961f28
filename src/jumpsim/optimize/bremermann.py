"""Bremermann's method (1970), as REFERENCE.md section 5 describes it.

One iteration from the current point x (score f(x) known):

1. draw a random direction r with independent standard Gaussian components (normalised to unit
   length, so the step size s is a distance);
2. evaluate f at x + lambda_i r for the four step sizes lambda = -2s, -s, +s, +2s (one batch);
3. fit the quartic polynomial in lambda through those four values and f(x) (exact interpolation of
   the five points);
4. solve its derivative, a cubic, for its real roots and evaluate f there (a second batch; the roots
   that repeat an already evaluated lambda are not evaluated again);
5. move to the best point seen in this iteration if it improves on f(x), else stay;
6. adapt s (`adapt_step`): after an improving iteration s moves to the scale of the successful
   move, s <- max(SHRINK s, sqrt(s * EXPAND |lambda*|)) (the geometric mean of the old step and the
   expanded successful one, shrinking no faster than after a failure); after a failed iteration
   s <- SHRINK s; always within [S_MIN, S_MAX].

Coordinates: the search runs in normalised coordinates z in [0, 1]^39 (x = lower + z (upper -
lower)), so a direction weighs onsets (0..0.5 s) and magnitudes (0..1) by their ranges.
Bounds: every trial point is projected onto the box (clipped), i.e. f is searched along the
projected path lambda -> clip(x + lambda r), which is continuous and piecewise linear; the quartic
models f along that path. Every evaluated point is therefore inside the bounds, and so is x.

`directions` > 1 runs that many independent line searches from the same x per iteration (their
evaluations share the two batches, which keeps more cores busy) and moves to the best of all; the
default 1 is the method as described. Randomness: one numpy Generator seeded with `seed`.
"""
from __future__ import annotations

from typing import Callable

import math

import numpy as np

from jumpsim.checks import integer_in, number_in
from jumpsim.optimize.base import OptimizerResult, Tracker, check_budget, check_seed
from jumpsim.optimize.checkpoint import Checkpointer

STEPS = np.array([-2.0, -1.0, 1.0, 2.0])   # lambda_i / s
NODES = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
S0 = 0.5                # initial step, normalised units (the box [0, 1]^39 has a diagonal of 6.2)
S_MIN, S_MAX = 1e-3, 2.0
EXPAND, SHRINK = 1.5, 0.9
_COEF_RTOL = 1e-12


def quartic_coefficients(f5) -> np.ndarray:
    """Coefficients (highest power first) of the quartic in t through f at t = -2, -1, 0, 1, 2."""
    return np.linalg.solve(np.vander(NODES, 5), np.asarray(f5, float))


def stationary_points(f5) -> np.ndarray:
    """Real roots t of the derivative (a cubic) of the quartic through f at t = -2, -1, 0, 1, 2,
    sorted by the quartic's value there (most promising first). Coefficients below 1e-12 of the
    largest are treated as zero (so a quadratic along the line gives its one vertex)."""
    c = quartic_coefficients(f5)
    d = np.polyder(c)
    scale = np.abs(d).max()
    if not np.isfinite(scale) or scale == 0.0:
        return np.empty(0)
    d = np.where(np.abs(d) < _COEF_RTOL * scale, 0.0, d)
    nz = np.flatnonzero(d)
    if nz.size == 0 or nz[0] == len(d) - 1:  # constant derivative: no stationary point
        return np.empty(0)
    roots = np.roots(d[nz[0]:])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots))].real
    real = np.unique(real)
    return real[np.argsort(np.polyval(c, real), kind="stable")]


def adapt_step(s: float, lam_best: float | None) -> float:
    """The next step size: lam_best = the lambda of the improving move, or None if none improved."""
    s = max(SHRINK * s, math.sqrt(s * EXPAND * abs(lam_best))) if lam_best is not None else SHRINK * s
    return min(S_MAX, max(S_MIN, s))


def minimize_bremermann(objective: Callable[[np.ndarray], np.ndarray], x0, lower, upper, budget: int,
                        seed: int = 0, s0: float = S0, directions: int = 1,
                        checkpointer: Checkpointer | None = None, progress: bool = True,
                        describe: Callable[[float], str] | None = None) -> OptimizerResult:
    """Minimises `objective` ((m, n) points -> (m,) finite scores) from x0 within [lower, upper] with at
    most `budget` evaluations (x0 itself is the first). Resumes from `checkpointer` if it holds a
    state of the same problem."""
    budget, seed = check_budget(budget), check_seed(seed)
    directions = integer_in("directions", directions, 1)
    s0 = number_in("s0", s0, S_MIN, S_MAX)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    span = upper - lower
    to_x = lambda z: lower + z * span  # noqa: E731

    tracker = Tracker(objective, budget, checkpointer, progress, describe, label="Bremermann")
    try:
        state = tracker.resume()
        if state is None:
            rng = np.random.default_rng(seed)
            z = np.clip((np.asarray(x0, float) - lower) / span, 0.0, 1.0)
            fz = float(tracker.evaluate(to_x(z)[None, :])[0])
            s = float(s0)
            iteration = 0
            tracker.end_iteration({"z": z, "fz": fz, "s": s, "rng": rng, "iteration": iteration})
        else:
            z, fz, s, rng, iteration = (state[k] for k in ("z", "fz", "s", "rng", "iteration"))
        stop = "budget"
        while tracker.remaining >= len(STEPS):
            k = min(directions, tracker.remaining // len(STEPS))
            r = rng.standard_normal((k, len(z)))
            r /= np.linalg.norm(r, axis=1, keepdims=True)
            # 2. four step sizes along each direction, one batch
            trial = np.clip(z[None, None, :] + (s * STEPS)[None, :, None] * r[:, None, :], 0.0, 1.0)
            f4 = tracker.evaluate(to_x(trial.reshape(-1, len(z)))).reshape(k, len(STEPS))
            points = [(float(f), p, s * t) for fs, ps in zip(f4, trial) for f, p, t in zip(fs, ps, STEPS)]
            # 3.-4. the quartic through the five values, its stationary points, one batch
            roots = []
            for j in range(k):
                f5 = [f4[j, 0], f4[j, 1], fz, f4[j, 2], f4[j, 3]]
                for t in stationary_points(f5):
                    if np.min(np.abs(t - NODES)) > 1e-9:
                        roots.append((j, float(t)))
            roots = roots[:tracker.remaining]
            if roots:
                cand = np.array([np.clip(z + s * t * r[j], 0.0, 1.0) for j, t in roots])
                fr = tracker.evaluate(to_x(cand))
                points += [(float(f), p, s * t) for f, p, (_, t) in zip(fr, cand, roots)]
            # 5. move to the best if it improves; 6. adapt the step size
            i = int(np.argmin([f for f, _, _ in points]))
            if points[i][0] < fz:
                fz, z = points[i][0], points[i][1].copy()
                s = adapt_step(s, points[i][2])
            else:
                s = adapt_step(s, None)
            iteration += 1
            tracker.end_iteration({"z": z, "fz": fz, "s": s, "rng": rng, "iteration": iteration})
    except BaseException:
        tracker.interrupted()
        raise
    return tracker.finish(stop)

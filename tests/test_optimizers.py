"""The optimizers on analytic functions: Bremermann's quartic line search, CMA-ES's restarts, bounds,
checkpoint and resume (jumpsim.optimize.bremermann, cmaes, base, checkpoint)."""
import pickle

import numpy as np
import pytest

from jumpsim.optimize import CheckpointError, minimize_bremermann, minimize_cma
from jumpsim.optimize.bremermann import quartic_coefficients, stationary_points
from jumpsim.optimize.checkpoint import Checkpointer
from jumpsim.optimize.cmaes import check_stall, stalled


def bowl(m):
    return lambda X: ((np.atleast_2d(X) - m) ** 2).sum(axis=1)


# ---------------- Bremermann's quartic step ----------------


def test_quartic_through_five_values_is_exact():
    c = np.array([0.7, -0.2, -1.5, 0.3, 2.0])
    f5 = np.polyval(c, np.array([-2.0, -1.0, 0.0, 1.0, 2.0]))
    np.testing.assert_allclose(quartic_coefficients(f5), c, atol=1e-12)
    roots = stationary_points(f5)
    np.testing.assert_allclose(np.polyval(np.polyder(c), roots), 0, atol=1e-10)
    assert len(roots) == 3  # the cubic has three real roots here, the global minimum first
    grid = np.linspace(-5, 5, 200001)
    assert abs(roots[0] - grid[np.argmin(np.polyval(c, grid))]) < 1e-4


def test_quadratic_along_the_line_gives_its_vertex():
    f5 = [(t - 0.37) ** 2 for t in (-2, -1, 0, 1, 2)]
    np.testing.assert_allclose(stationary_points(f5), [0.37], atol=1e-12)
    assert stationary_points([1.0] * 5).size == 0  # flat: nothing to move to


def test_one_iteration_finds_the_minimum_of_a_quartic_exactly():
    # 1D: the direction is the axis; one iteration = x0 + 4 steps + up to 3 stationary points
    f = lambda X: np.array([(x - 0.7) ** 2 * (x + 1.1) ** 2 + 0.3 * x for x in np.atleast_2d(X)[:, 0]])
    grid = np.linspace(-3, 3, 600001)
    x_true = grid[np.argmin(f(grid[:, None]))]
    res = minimize_bremermann(f, [0.0], [-10.0], [10.0], budget=8, seed=0, s0=0.05, progress=False)
    assert res.evaluations <= 8 and len(res.history) == 2
    # the exact stationary point, not a grid neighbour: f'(x) = 0 to rounding
    x = res.x[0]
    df = 2 * (x - 0.7) * (x + 1.1) ** 2 + 2 * (x - 0.7) ** 2 * (x + 1.1) + 0.3
    assert abs(df) < 1e-9 and abs(x - x_true) < 1e-4


def test_bremermann_improves_a_quadratic_bowl():
    m = np.array([0.2, 0.8, 0.35, 0.6, 0.5])
    x0 = np.full(5, 0.95)
    f = bowl(m)
    res = minimize_bremermann(f, x0, np.zeros(5), np.ones(5), budget=400, seed=3, progress=False)
    assert res.f < 1e-3 * f(x0)[0]
    best = [h["best_score"] for h in res.history]
    assert all(b1 <= b0 for b0, b1 in zip(best, best[1:]))  # moves only when it improves


@pytest.mark.parametrize("minimize", [minimize_cma, minimize_bremermann])
def test_bounds_are_respected(minimize):
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([0.5, 0.5, 1.0])
    seen = []

    def f(X):
        seen.append(np.array(X))
        return bowl(np.array([-1.0, 0.25, 2.0]))(X)  # minimum outside the box: pushes on the bounds

    kwargs = {"popsize": 6} if minimize is minimize_cma else {"directions": 2}
    res = minimize(f, [0.4, 0.1, 0.5], lo, hi, budget=300, seed=1, progress=False, **kwargs)
    X = np.vstack(seen)
    assert res.evaluations == len(X) <= 300
    assert (X >= lo).all() and (X <= hi).all()
    np.testing.assert_allclose(res.x, [0.0, 0.25, 1.0], atol=0.03)


@pytest.mark.parametrize("minimize", [minimize_cma, minimize_bremermann])
def test_analytic_checkpoint_resume_equals_uninterrupted(minimize, tmp_path):
    f = bowl(np.array([0.3, 0.6, 0.2, 0.9]))
    lo, hi = np.zeros(4), np.ones(4)
    args = (np.full(4, 0.5), lo, hi, 200)
    whole = minimize(f, *args, seed=5, progress=False)
    calls = []

    def flaky(X):
        calls.append(1)
        if len(calls) == 9:
            raise KeyboardInterrupt
        return f(X)

    key = {"problem": "bowl"}
    path = tmp_path / "state.pkl"
    with pytest.raises(KeyboardInterrupt):
        minimize(flaky, *args, seed=5, progress=False, checkpointer=Checkpointer(path, key, every=50))
    assert path.exists()
    resumed = minimize(f, *args, seed=5, progress=False, checkpointer=Checkpointer(path, key, every=50))
    assert resumed.f == whole.f and np.array_equal(resumed.x, whole.x)
    assert [h["best_score"] for h in resumed.history] == [h["best_score"] for h in whole.history]
    with pytest.raises(CheckpointError, match="different problem"):
        minimize(f, *args, seed=5, progress=False, checkpointer=Checkpointer(path, {"problem": "other"}))


def test_a_run_stalls_when_its_best_improved_less_than_the_tolerance_over_its_last_evaluations():
    run_best = [(1, 5.0), (7, 4.0), (13, 3.9), (19, 3.85)]  # (evaluations, best score) per generation
    assert stalled(run_best, 12, 0.2)  # since evaluation 7: 4.0 -> 3.85
    assert not stalled(run_best, 12, 0.1)
    assert not stalled(run_best, 18, 0.2)  # since evaluation 1: 5.0 -> 3.85
    assert not stalled(run_best, 19, 1e9)  # younger than the window: never judged
    for bad in [(0, 0.1), (10, -1.0), (10, float("nan")), 5, (True, 0.1)]:
        with pytest.raises(ValueError, match="stall"):
            check_stall(bad)


def test_cma_restarts_a_stalled_run_from_x0_and_keeps_the_best():
    seen = []

    def plateau(X):  # improves up to x[0] = 0.5, flat beyond: a run gets there and stalls
        X = np.atleast_2d(X)
        seen.append(X.copy())
        return -np.minimum(X[:, 0], 0.5)

    x0, lo, hi = np.array([0.05, 0.5, 0.5]), np.zeros(3), np.ones(3)
    stall = (60, 1e-6)
    res = minimize_cma(plateau, x0, lo, hi, budget=600, seed=4, popsize=6, progress=False, stall=stall)
    assert res.restarts and res.evaluations == sum(len(X) for X in seen) <= 600
    ends = np.cumsum([len(X) for X in seen])
    for r in res.restarts:
        before, after = seen[int(np.searchsorted(ends, r))], seen[int(np.searchsorted(ends, r)) + 1]
        assert before[:, 0].mean() > 0.4  # the stalled run sat on the plateau
        assert abs(after[:, 0].mean() - x0[0]) < 0.15  # the new run samples around x0 (sigma0 0.15)
    assert np.all(np.diff([0] + res.restarts) >= stall[0])
    assert res.f == -0.5 and res.f == min(-np.minimum(X[:, 0], 0.5).min() for X in seen)
    assert "restarted after" in res.stop
    plain = minimize_cma(plateau, x0, lo, hi, budget=600, seed=4, popsize=6, progress=False)
    assert not plain.restarts  # without stall: one run, bit-identical up to the first restart
    first = next(i for i, h in enumerate(res.history) if h["evaluations"] > res.restarts[0])
    assert [h["best_score"] for h in res.history[:first]] == [h["best_score"] for h in plain.history[:first]]


def test_cma_resumes_across_a_restart(tmp_path):
    f = lambda X: -np.minimum(np.atleast_2d(X)[:, 0], 0.5)  # noqa: E731
    args = (np.array([0.05, 0.5]), np.zeros(2), np.ones(2), 300)
    kwargs = dict(seed=1, popsize=6, progress=False, stall=(40, 1e-6))
    whole = minimize_cma(f, *args, **kwargs)
    calls = []

    def flaky(X):
        calls.append(1)
        if len(calls) == 2 + (whole.restarts[0] + 12) // 6:  # after the first restart
            raise KeyboardInterrupt
        return f(X)

    path, key = tmp_path / "state.pkl", {"problem": "plateau"}
    with pytest.raises(KeyboardInterrupt):
        minimize_cma(flaky, *args, checkpointer=Checkpointer(path, key, every=1), **kwargs)
    resumed = minimize_cma(f, *args, checkpointer=Checkpointer(path, key, every=1), **kwargs)
    assert resumed.restarts == whole.restarts and len(whole.restarts) >= 2
    assert resumed.f == whole.f and np.array_equal(resumed.x, whole.x)
    assert [h["best_score"] for h in resumed.history] == [h["best_score"] for h in whole.history]


# ---------------- on the jump ----------------

"""The network and its Levenberg-Marquardt fit (jumpsim.train.network, training) on known functions:
the exact Jacobian, the fit, the choice of the hidden size, bounds, the weights file."""
import json

import numpy as np
import pytest

from jumpsim.pattern import Pattern
from jumpsim.train.network import (Network, NetworkError, _initial_theta, _Projection, _scale_inputs,
                                   cross_validate, fit_network, rmse)
from jumpsim.train.training import choose_hidden

GRID = np.array([(s, h) for s in range(80, 131, 5) for h in range(50, 101, 5)], float)


def smooth_patterns(X) -> np.ndarray:
    """A smooth family of pattern vectors over the inputs, well inside the bounds."""
    u = _scale_inputs(X)
    lo, hi = Pattern.bounds()
    z = 0.5 + 0.25 * np.sin(0.8 * u[:, :1] * np.linspace(0.5, 1.5, 39) + 0.6 * u[:, 1:])
    return lo + (hi - lo) * z


def test_the_jacobian_of_the_projected_fit_is_exact():
    rng = np.random.default_rng(3)
    problem = _Projection(4, rng.uniform(-1, 1, (15, 2)), rng.uniform(0, 1, (15, 39)), 1e-3, "sj")
    theta = _initial_theta(4, rng)
    eps = 1e-6
    numeric = np.stack([(problem.fun(theta + eps * e) - problem.fun(theta - eps * e)) / (2 * eps)
                        for e in np.eye(len(theta))], axis=1)
    assert np.abs(problem.jac(theta) - numeric).max() < 1e-7


def test_the_fit_learns_a_smooth_family_and_predicts_cells_it_did_not_see():
    held = np.isin(GRID[:, 0], (85.0, 115.0))  # two whole squat columns left out
    net = fit_network(GRID[~held], smooth_patterns(GRID[~held]), hidden=8)
    assert net.meta["training"]["rmse_train"] < 0.005
    assert rmse(net, GRID[held], smooth_patterns(GRID[held])) < 0.01  # 1% of each parameter's range


def test_the_hidden_size_is_chosen_by_held_out_error():
    table = cross_validate(GRID, smooth_patterns(GRID), (1, 8), folds=3)
    assert table[8]["rmse_heldout"] < 0.2 * table[1]["rmse_heldout"]  # one unit cannot bend 39 ways
    assert choose_hidden(table) == 8
    assert choose_hidden({2: {"rmse_heldout": 0.0102}, 4: {"rmse_heldout": 0.0100}}) == 2  # parsimony


def test_patterns_stay_inside_the_bounds_everywhere():
    rng = np.random.default_rng(0)
    net = Network.from_theta(rng.normal(0, 3, 42 * 6 + 39), 6)  # wild weights
    X = np.column_stack([rng.uniform(80, 130, 500), rng.uniform(50, 100, 500)])
    lo, hi = Pattern.bounds()
    V = net.vectors(X)
    assert np.all((V >= lo) & (V <= hi))
    Pattern.from_vector(V[0])


def test_weights_round_trip_and_another_models_are_refused(tmp_path):
    net = fit_network(GRID, smooth_patterns(GRID), hidden=3, restarts=1)
    path = net.save(tmp_path / "net.json")
    again = Network.load(path)
    assert np.array_equal(again.vectors(GRID), net.vectors(GRID)) and again.meta == net.meta
    doc = json.loads(path.read_text())
    doc["model"] = "0123456789abcdef"
    (tmp_path / "old.json").write_text(json.dumps(doc))
    with pytest.raises(NetworkError, match="another model.*0123456789abcdef.*retrain"):
        Network.load(tmp_path / "old.json")
    (tmp_path / "other.json").write_text('{"muscles": {}}')
    with pytest.raises(NetworkError, match="not a jumpsim network"):
        Network.load(tmp_path / "other.json")


def test_a_killed_cross_validation_resumes_from_its_checkpoint(tmp_path):
    """Each hidden size's errors are kept as they are found; a rerun of the same grid, folds and seed
    takes them from the file (here one planted there) and computes only the others."""
    from jumpsim.shipped import GRID
    from jumpsim.train.training import train_network
    checkpoint = tmp_path / "net.cv.json"
    _, first = train_network(GRID, (1, 2), folds=2, checkpoint=checkpoint)
    doc = json.loads(checkpoint.read_text())
    assert sorted(doc["table"]) == ["1", "2"]
    planted = {"rmse_train": 9.0, "rmse_heldout": 1e-9}
    doc["table"] = {"2": planted}                      # as if killed after size 2, with other numbers
    checkpoint.write_text(json.dumps(doc))
    net, again = train_network(GRID, (1, 2), folds=2, checkpoint=checkpoint)
    assert again == {1: first[1], 2: planted} and net.hidden == 2
    _, other = train_network(GRID, (1, 2), folds=2, seed=1, checkpoint=checkpoint)  # another key
    assert other[2] != planted

"""The network fitted to a grid: its hidden size chosen by held-out error, its metadata recorded.

    net, table = train_network("grid/")   # table: hidden size -> mean training and held-out RMSE
    net.save("network.json")
    train_network("grid/", checkpoint="network.cv.json")   # resumable: the table kept as it grows
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import jumpsim
from jumpsim.checks import integer_in
from jumpsim.files import atomic_write_json
from jumpsim.pattern import Pattern
from jumpsim.train.network import Network, cross_validate, fit_network, rmse
from jumpsim.train.store import GridStore, GridStoreError

HIDDEN_SIZES = (2, 4, 6, 8, 10, 12, 16, 20, 24)
PARSIMONY = 1.05  # the smallest hidden layer whose held-out error is within 5% of the best


def grid_samples(store: GridStore, exclude=()) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (squat %, height %) and pattern vectors of the store's cells, but those in `exclude`."""
    cells = store.cells()
    missing = [store.spec.cell(s, h) for s, h in store.spec.cells() if store.spec.cell(s, h) not in cells]
    if missing:
        raise GridStoreError(f"store {str(store.path)!r} is not finished: {len(missing)} cells missing "
                             f"(e.g. {missing[0]}); run jumpsim train-grid on it first")
    keep = [(s, h) for s, h in store.spec.cells() if (s, h) not in set(exclude)]
    X = np.array(keep, float)
    Y = np.array([Pattern.from_dict(cells[store.spec.cell(s, h)]).vector() for s, h in keep])
    return X, Y


def choose_hidden(table: dict[int, dict]) -> int:
    best = min(v["rmse_heldout"] for v in table.values())
    return min(h for h, v in table.items() if v["rmse_heldout"] <= PARSIMONY * best)


def _validated(X, Y, hidden_sizes, folds: int, seed: int, key: dict, checkpoint: Path | None) -> dict:
    """cross_validate, one hidden size at a time (each size's folds do not depend on the others), each
    written to `checkpoint` as it is done: a rerun with the same key keeps those and does the rest."""
    done = {}
    if checkpoint is not None and checkpoint.is_file():
        doc = json.loads(checkpoint.read_text())
        done = {int(h): v for h, v in doc["table"].items()} if doc.get("key") == key else {}
    for hidden in hidden_sizes:
        if hidden not in done:
            done |= cross_validate(X, Y, [hidden], folds=folds, seed=seed)
            if checkpoint is not None:
                atomic_write_json(checkpoint, {"key": key, "table": {str(h): v for h, v in done.items()}})
    return {h: done[h] for h in hidden_sizes}


def train_network(store: str | Path, hidden_sizes=HIDDEN_SIZES, folds: int = 5, seed: int = 0,
                  exclude=(), checkpoint: str | Path | None = None) -> tuple[Network, dict[int, dict]]:
    """The network of the grid in `store` (its cells but `exclude`), with the cross-validation table
    its hidden size was chosen by; with `checkpoint`, the table is kept in that file as it grows, so a
    killed run resumes from it (the caller removes it once the weights are saved)."""
    grid = GridStore.open(store)
    X, Y = grid_samples(grid, exclude)
    folds, seed = integer_in("folds", folds, 2, len(X)), integer_in("seed", seed, 0)
    key = {"model": grid.model, "spec_digest": grid.spec.digest(), "excluded": [list(c) for c in exclude],
           "folds": folds, "seed": seed}
    checkpoint = Path(checkpoint) if checkpoint is not None else None
    table = _validated(X, Y, hidden_sizes, folds, seed, key, checkpoint)
    hidden = choose_hidden(table)
    net = fit_network(X, Y, hidden, seed=seed)
    net.meta = {"version": jumpsim.__version__,
                "grid": {"store": Path(store).name, "spec": grid.spec.to_dict(), "spec_digest": grid.spec.digest(),
                         "cells": len(X), "excluded": [list(c) for c in exclude]},
                "training": {**net.meta["training"], "rmse_train": rmse(net, X, Y), "folds": folds,
                             "cross_validation": {str(h): v for h, v in table.items()}, "chosen_by":
                             f"the smallest hidden size within {PARSIMONY:g} x the best held-out RMSE"}}
    return net, table

"""Benchmark of the training grid on a Dask LocalCluster: prints one JSON line.

    python bench/train_grid.py [--budget N]

A small grid (squats 95, 100, 105 x heights 80, 90, 100: 9 cells, two origin runs) built from
scratch twice, on a LocalCluster of 1 worker process and of 2: `seconds_1_worker`,
`seconds_2_workers` and `speedup_2_workers` (their ratio; at most 2, less where the maximal family's
continuation leaves one worker waiting). Every cell simulates up to `--budget` jumps.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from jumpsim.train import GridSpec, build_grid, make_executor


def timed_build(spec: GridSpec, workers: int) -> float:
    executor = make_executor(dask_local=workers)
    try:
        with tempfile.TemporaryDirectory() as store:
            t = time.perf_counter()
            build_grid(Path(store) / "grid", spec, executor, progress=False)
            return time.perf_counter() - t
    finally:
        executor.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", type=int, default=150)
    args = ap.parse_args()
    spec = GridSpec(squats=(95.0, 100.0, 105.0), heights=(80.0, 90.0, 100.0), origin_seeds=(0, 1),
                    origin_budget=args.budget, maximal_budget=args.budget, lower_budget=args.budget)
    one = timed_build(spec, 1)
    two = timed_build(spec, 2)
    print(json.dumps({"cells": len(spec.cells()), "budget": args.budget, "seconds_1_worker": round(one, 2),
                      "seconds_2_workers": round(two, 2), "speedup_2_workers": round(one / two, 2)}))


if __name__ == "__main__":
    main()

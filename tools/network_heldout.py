"""The network's accuracy on grid cells it was not trained on, against the directly optimized cells.

    python tools/network_heldout.py [--store src/jumpsim/data/grid] [--columns 85 115] [--random 10]
                                    [--seed 0] [--json out.json]
    python tools/network_heldout.py --store src/jumpsim/data/grid_cmj --columns 90 110   # the CMJ's

Trains a network (the shipped network's hidden size) on the grid without the held-out cells (whole
squat columns, or a countermovement jump grid's depth columns, and random cells), then for every held-out cell: the network-only flight height
against its target (the cell's height percent of the directly optimized maximal flight from that
squat; at 100% against that maximal flight), the generator's refined result (miss and simulations:
the refinement's, and the maximal jump's rotation rounds, `form`)
and the joint-angle RMS (hip, knee, ankle, right leg; deg) between the generated jump and the
directly optimized cell's, over the push-off and the first 100 ms of flight. Prints a table and a
JSON summary line.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from jumpsim.generate import generate
from jumpsim.metrics import Analysis
from jumpsim.model import build
from jumpsim.pattern import Pattern
from jumpsim.pose import standing_start, start_state
from jumpsim.shipped import GRID, NETWORKS
from jumpsim.simulate import simulate
from jumpsim.train.network import Network, fit_network
from jumpsim.train.store import GridStore
from jumpsim.train.training import grid_samples

JOINTS = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")


def held_out_cells(store: GridStore, columns, n_random: int, seed: int) -> list[tuple[float, float]]:
    cells = [c for c in store.spec.cells() if c[0] in columns]
    rest = [c for c in store.spec.cells() if c[0] not in columns and c[0] != store.spec.origin]
    rng = np.random.default_rng(seed)
    cells += [rest[i] for i in rng.choice(len(rest), n_random, replace=False)]
    return sorted(cells)


def joint_rms_deg(a, b, model) -> float:
    """RMS over the joints of JOINTS between two jumps, from the start to 100 ms after the earlier take-off."""
    ja, jb = Analysis(a, model), Analysis(b, model)
    end = min(min(ja.ground_end, jb.ground_end) + int(round(0.1 / a.timestep)), len(a.time), len(b.time))
    diff = [np.degrees(ja.qpos(j)[:end] - jb.qpos(j)[:end]) for j in JOINTS]
    return float(np.sqrt(np.mean(np.square(diff))))


def evaluate(store: GridStore, net: Network, cells, model) -> list[dict]:
    rows = []
    docs, spec = store.cells(), store.spec
    for squat, height in cells:
        direct_doc = docs[spec.cell(squat, height)]
        start = standing_start(model) if spec.motion == "cmj" else start_state(squat, model)
        direct = simulate(Pattern.from_dict(direct_doc), start, model=model)
        target = height / 100.0 * docs[spec.cell(squat, 100.0)]["provenance"]["flight_height_m"]
        jump = generate(height_percent=height, network=net, **spec.start_fields(squat))
        rows.append({"squat": squat, "height": height, "target_m": target,
                     "network_m": jump.network_flight_height_m,
                     "network_miss_pct": 100.0 * (jump.network_flight_height_m - target) / target,
                     "refined_m": Analysis(jump.trajectory, model).flight_height_m,
                     "refined_miss_mm": 1000.0 * (Analysis(jump.trajectory, model).flight_height_m
                                                  - jump.target_flight_height_m),
                     "simulations": jump.refinement_simulations, "form_simulations": jump.form_simulations,
                     "joint_rms_deg": joint_rms_deg(jump.trajectory, direct, model)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--store", type=Path, default=GRID)
    ap.add_argument("--columns", type=float, nargs="*", default=[85.0, 115.0])
    ap.add_argument("--random", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    store, model = GridStore.open(args.store), build()
    cells = held_out_cells(store, args.columns, args.random, args.seed)
    X, Y = grid_samples(store, exclude=cells)
    net = fit_network(X, Y, Network.load(NETWORKS[store.spec.motion]).hidden, seed=args.seed)
    rows = evaluate(store, net, cells, model)
    print("squat height  target_m network_m miss%  refined_mm sims form joint_rms_deg")
    for r in rows:
        print(f"{r['squat']:5g} {r['height']:6g}  {r['target_m']:.4f}  {r['network_m']:.4f}  {r['network_miss_pct']:+5.1f}"
              f"  {r['refined_miss_mm']:+6.2f}  {r['simulations']:3d}  {r['form_simulations']:3d}  {r['joint_rms_deg']:.2f}")
    at_max = [abs(r["network_miss_pct"]) for r in rows if r["height"] >= 100]
    summary = {"held_out": len(rows), "columns": args.columns, "random": args.random,
               "network_miss_pct_max": max(abs(r["network_miss_pct"]) for r in rows),
               "network_miss_pct_max_at_100": max(at_max) if at_max else None,
               "refined_miss_mm_max": max(abs(r["refined_miss_mm"]) for r in rows),
               "simulations_max": max(r["simulations"] for r in rows),
               "form_simulations_max": max(r["form_simulations"] for r in rows),
               "joint_rms_deg_median": float(np.median([r["joint_rms_deg"] for r in rows])),
               "joint_rms_deg_max": max(r["joint_rms_deg"] for r in rows)}
    print(json.dumps(summary))
    if args.json:
        args.json.write_text(json.dumps({"summary": summary, "cells": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()

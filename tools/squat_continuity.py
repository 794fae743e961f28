"""One pattern from a fine sweep of start squats: does the jump change smoothly with the squat?

    python tools/squat_continuity.py [--cell 95 100] [--squats 90:100:0.5] [--pattern FILE]

Simulates one pattern (a shipped grid cell's, or a pattern file) up to take-off from every start
squat of the sweep and prints one JSON line: the flight height and the hip angle at take-off per
squat, and the largest change of each between neighbouring squats. A jump whose flight changes by
centimetres between squats 0.5 % apart while its pattern stays the same crosses a discontinuity of
the model, not of the optimizer.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from jumpsim.metrics import Analysis
from jumpsim.model import build
from jumpsim.pattern import Pattern
from jumpsim.pose import start_state
from jumpsim.shipped import shipped_cell
from jumpsim.simulate import simulate_many
from jumpsim.ranges import SQUAT_RANGE
from jumpsim.train.spec import parse_range


def sweep(pattern: Pattern, squats) -> tuple[list[float], list[float]]:
    model = build()
    flights, hips = [], []
    for squat in squats:
        traj = simulate_many([pattern], start_state(float(squat), model), model=model, until_takeoff=True)[0]
        jump = Analysis(traj, model)
        flights.append(jump.flight_height_m)
        hips.append(math.degrees(jump.qpos("hip_flexion_r")[jump.takeoff_index]))
    return flights, hips


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", nargs=2, type=float, default=(95.0, 100.0), metavar=("SQUAT", "HEIGHT"))
    parser.add_argument("--squats", default="90:100:0.5")
    parser.add_argument("--pattern", help="a pattern file instead of a grid cell")
    args = parser.parse_args()
    squats = parse_range("squats", args.squats, *SQUAT_RANGE)
    pattern = Pattern.from_json(Path(args.pattern).read_text()) if args.pattern else Pattern.from_dict(shipped_cell(*args.cell))
    flights, hips = sweep(pattern, squats)
    print(json.dumps({"squats": squats, "flight_height_m": [round(f, 4) for f in flights],
                      "hip_at_takeoff_deg": [round(h, 1) for h in hips],
                      "largest_flight_step_m": round(float(np.abs(np.diff(flights)).max()), 4),
                      "largest_hip_step_deg": round(float(np.abs(np.diff(hips)).max()), 1)}))


if __name__ == "__main__":
    main()

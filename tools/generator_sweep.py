"""The generator, refined, over a sweep of both inputs: does every jump reach its height and keep the
optimizer's form limits?

    python tools/generator_sweep.py [--squat-step 0.5] [--height-step 10]

Generates a jump at every (squat, height) of the mesh (the shipped start squats, so no posture is
solved) and prints one JSON line: how many jumps, the largest miss of the target flight (mm), every
jump over a form limit (optimize.form.FORM_LIMITS) with its measures, and the squats whose maximal
jump was scaled down to keep the flight-rotation limit (with the largest cost in maximal flight, mm).
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from jumpsim.generate import generate
from jumpsim.metrics import Analysis
from jumpsim.optimize.form import FORM_LIMITS, form_excess
from jumpsim.ranges import HEIGHT_RANGE, SQUAT_RANGE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--squat-step", type=float, default=0.5)
    ap.add_argument("--height-step", type=float, default=10.0)
    args = ap.parse_args()
    misses, over, scaled_down = [], [], {}
    for squat in np.arange(SQUAT_RANGE[0], SQUAT_RANGE[1] + 1e-9, args.squat_step):
        for height in np.arange(HEIGHT_RANGE[0], HEIGHT_RANGE[1] + 1e-9, args.height_step):
            jump = generate(float(squat), float(height))
            analysis = Analysis(jump.trajectory)
            misses.append(abs(analysis.flight_height_m - jump.target_flight_height_m))
            if jump.form_simulations and height >= 100.0:  # the network's own 100 % flight, and the kept one
                scaled_down[float(squat)] = jump.network_flight_height_m - jump.max_flight_height_m
            measured, excess = form_excess(analysis, FORM_LIMITS)
            if excess > 0:
                over.append({"squat": float(squat), "height": float(height),
                             **{k: round(v, 2) for k, v in measured.items()}})
    print(json.dumps({"jumps": len(misses), "miss_mm_max": round(1000 * max(misses), 3),
                      "over_form_limits": len(over), "limits": FORM_LIMITS, "over": over,
                      "maximal_scaled_down": sorted(scaled_down),
                      "maximal_cost_mm_max": round(1000 * max(scaled_down.values(), default=0.0), 2)}))


if __name__ == "__main__":
    main()

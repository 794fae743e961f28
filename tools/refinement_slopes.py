"""How the generator's two measures grow with the amplitude gain near the network's patterns: the
first slopes of its refinement (generate.FLIGHT_EXPONENT, generate.ROTATION_EXPONENT).

    python tools/refinement_slopes.py [--inputs 12]

For bench/generate.py's inputs, the flight height's exponent d ln(flight) / d ln(gain) of the
requested pattern, and the flight rotation's of the 100 % pattern from the same squat, each from
gains 0.97 and 1.03 up to take-off. Prints one JSON line: each exponent's median and range.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from jumpsim.generate import load_network, scaled
from jumpsim.metrics import Analysis
from jumpsim.model import build
from jumpsim.pose import start_state
from jumpsim.simulate import simulate_many

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from generate import inputs  # noqa: E402  (the benchmark's inputs)

STEP = 0.03


def exponent(pattern, start, model, what: str) -> float:
    """d ln(what) / d ln(gain) at gain 1, by central differences over gains 1 -+ STEP."""
    trajs = simulate_many([scaled(pattern, 1 - STEP), scaled(pattern, 1 + STEP)], start, model=model,
                          until_takeoff=True)
    low, high = (getattr(Analysis(t, model), what) for t in trajs)
    return float(np.log(high / low) / np.log((1 + STEP) / (1 - STEP)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inputs", type=int, default=12)
    args = ap.parse_args()
    network, model = load_network(), build()
    flight, rotation = [], []
    for squat, height in inputs(args.inputs):
        start = start_state(squat, model)
        flight.append(exponent(network.pattern(squat, height), start, model, "flight_height_m"))
        rotation.append(exponent(network.pattern(squat, 100.0), start, model, "flight_rotation_deg"))
    summary = lambda v: {"median": round(float(np.median(v)), 2), "min": round(min(v), 2),  # noqa: E731
                         "max": round(max(v), 2)}
    print(json.dumps({"inputs": args.inputs, "flight_exponent": summary(flight),
                      "rotation_exponent": summary(rotation)}))


if __name__ == "__main__":
    main()

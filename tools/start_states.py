"""Solves the start squats every 0.5 % from 80 to 130 % and writes them as the package's table, so that
a jump (or a posture preview) from any of them starts at once; and the countermovement jump's
standing start (jumpsim.pose.standing_start) into its own file.

    python tools/start_states.py [--step 0.5] [--workers 2] [--out src/jumpsim/data/start_states.json]
                                 [--standing-out src/jumpsim/data/standing_start.json]

A rerun keeps the squats already in --out (solved for this model) and solves the others; each is
written as soon as it is solved. Each entry is what jumpsim.pose's solver finds from scratch (the
same numbers, bit for bit, as `start_state` computes without the table), with the model
fingerprint the table was solved for.
"""
from __future__ import annotations

import argparse
import json
import concurrent.futures as cf
import multiprocessing
from pathlib import Path

import numpy as np

from jumpsim.files import atomic_write_json
from jumpsim.model import model_fingerprint
from jumpsim.pose import STANDING_FILE, STANDING_KNEE_FLEXION_DEG, solve_standing_start, solve_start_state
from jumpsim.ranges import SQUAT_RANGE

OUT = Path(__file__).resolve().parents[1] / "src/jumpsim/data/start_states.json"
STANDING_OUT = OUT.with_name(STANDING_FILE)


def solve(squat: float) -> dict:
    return solve_start_state(squat).to_dict()


def _solved(path: Path) -> dict[str, dict]:
    """The squats already in `path`, if it was solved for this model (a rerun resumes it)."""
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    return doc["states"] if doc.get("model") == model_fingerprint() else {}


def _write(path: Path, step: float, states: dict[str, dict]) -> None:
    ordered = dict(sorted(states.items(), key=lambda kv: float(kv[0])))
    atomic_write_json(path, {"format": "jumpsim-start-states/1", "model": model_fingerprint(),
                             "step_percent": step, "states": ordered})


def write_standing(path: Path) -> bool:
    """Solves the standing start into `path` unless it holds this model's already; whether it solved."""
    if path.is_file() and json.loads(path.read_text()).get("model") == model_fingerprint():
        return False
    atomic_write_json(path, {"format": "jumpsim-standing-start/1", "model": model_fingerprint(),
                             "knee_flexion_deg": STANDING_KNEE_FLEXION_DEG, "state": solve_standing_start().to_dict()})
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--step", type=float, default=0.5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--standing-out", type=Path, default=STANDING_OUT)
    args = ap.parse_args()
    solved = write_standing(args.standing_out)
    print(f"standing start in {args.standing_out} ({'solved now' if solved else 'already solved'})")
    lo, hi = SQUAT_RANGE
    states = _solved(args.out)
    todo = [s for s in (round(float(s), 6) for s in np.arange(lo, hi + 1e-9, args.step)) if f"{s:g}" not in states]
    with cf.ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(solve, s): s for s in todo}
        for future in cf.as_completed(futures):  # each written at once: a killed run loses nothing
            states[f"{futures[future]:g}"] = future.result()
            _write(args.out, args.step, states)
    print(f"{len(states)} start squats in {args.out} ({len(todo)} solved now)")


if __name__ == "__main__":
    main()

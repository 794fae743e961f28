"""Benchmark of the generator: prints one JSON line.

    python bench/generate.py [--inputs N] [--repeats R] [--cold C] [--motion sj|cmj] [--landing]

Medians over N (squat %, height %) inputs spread over both ranges (and R calls each, after a warm-up
call per input): `network_us` (the network's two patterns), `refine_ms` (the refinement: the
network's patterns and the gains simulated up to take-off, batched on all cores), `simulate_ms` (the
whole jump) and `generate_ms` (the whole call), with the refinement's simulations (median and
largest). Then C cold calls, each once with no warm-up of its own (one call before them all), at
squats off the shipped table of start squats: `cold_generate_ms` (median), `cold_generate_max_ms`
and `cold_miss_max_mm` (the largest miss of a target height). The goal: the whole call under 50 ms
on 2 cores, cold or not, and no cold call over 150 ms.

`--motion cmj`: the countermovement jump's generator, its inputs over the depth range (it has one
start, standing, so no cold calls); `--landing`: every call with the landing (the whole jump). A
countermovement jump's goal: the median call under 50 ms, or 100 ms with the landing.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from jumpsim.generate import generate, load_network
from jumpsim.metrics import metrics
from jumpsim.ranges import HEIGHT_RANGE, MOTIONS, SQUAT_RANGE, START_RANGES


def inputs(n: int, starts: tuple[float, float] = SQUAT_RANGE) -> list[tuple[float, float]]:
    """n inputs on a low-discrepancy (Halton 2, 3) sequence over the start's (default: the squat's)
    and the height's ranges."""
    def halton(i, base):
        f, r = 1.0, 0.0
        while i:
            f /= base
            r += f * (i % base)
            i //= base
        return r
    (s0, s1), (h0, h1) = starts, HEIGHT_RANGE
    return [(s0 + (s1 - s0) * halton(i + 1, 2), h0 + (h1 - h0) * halton(i + 1, 3)) for i in range(n)]


def cold_inputs(n: int, seed: int = 38) -> list[tuple[float, float]]:
    """n random inputs whose squats are off the shipped table (not a multiple of 0.5 %)."""
    rng = np.random.default_rng(seed)
    squats = np.round(rng.uniform(80.0, 130.0, n), 2)
    squats[squats % 0.5 == 0] += 0.01
    return list(zip(squats.tolist(), np.round(rng.uniform(50.0, 100.0, n), 2).tolist()))


def cold_calls(network, n: int) -> dict:
    generate(100.0, 80.0, network=network)  # the one warm-up: the model, the network, the typical squat
    times, misses = [], []
    for squat, height in cold_inputs(n):
        t = time.perf_counter()
        jump = generate(squat, height, network=network)
        times.append(time.perf_counter() - t)
        misses.append(abs(metrics(jump.trajectory).flight_height_m - jump.target_flight_height_m))
    return {"cold_generate_ms": round(1e3 * float(np.median(times)), 2),
            "cold_generate_max_ms": round(1e3 * max(times), 2), "cold_miss_max_mm": round(1e3 * max(misses), 3),
            "cold_inputs": n}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inputs", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cold", type=int, default=40, help="cold calls off the table of start squats (squat jump)")
    ap.add_argument("--motion", choices=MOTIONS, default="sj")
    ap.add_argument("--landing", action="store_true", help="every call with the landing")
    args = ap.parse_args()
    network = load_network(motion=args.motion)
    cold = cold_calls(network, args.cold) if args.motion == "sj" and not args.landing else {}
    start = "depth_percent" if args.motion == "cmj" else "squat_percent"

    def call(at: float, height: float):
        return generate(**{start: at}, height_percent=height, network=network, motion=args.motion,
                        landing=args.landing)
    rows = []
    for at, height in inputs(args.inputs, START_RANGES[args.motion]):
        call(at, height)  # warm up: the start squat is solved once and cached
        for _ in range(args.repeats):
            t = time.perf_counter()
            jump = call(at, height)
            rows.append((time.perf_counter() - t, jump.timings_s, jump.refinement_simulations))
    med = lambda values: float(np.median(values))  # noqa: E731
    print(json.dumps({
        "network_us": round(1e6 * med([r[1]["network"] for r in rows]), 1),
        "refine_ms": round(1e3 * med([r[1]["refine"] for r in rows]), 2),
        "simulate_ms": round(1e3 * med([r[1]["simulate"] for r in rows]), 2),
        "generate_ms": round(1e3 * med([r[0] for r in rows]), 2),
        "refinement_simulations_median": med([r[2] for r in rows]),
        "refinement_simulations_max": int(max(r[2] for r in rows)),
        "motion": args.motion, "landing": args.landing, "inputs": args.inputs, "repeats": args.repeats, **cold,
        "cores": os.cpu_count(),
    }))


if __name__ == "__main__":
    main()

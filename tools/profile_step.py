"""Runs the example jump on one thread, for a profiler: prints one JSON line.

    python tools/profile_step.py [--jumps N] [--steps S] [--start FILE] [--timers] [--builtin]
    perf record -F 2000 python tools/profile_step.py --jumps 150 && perf report --sort dso,symbol
    valgrind --tool=callgrind --collect-atstart=no --toggle-collect=mj_step \
        python tools/profile_step.py --jumps 1 --start /tmp/start.npz      # instructions per step

N rollouts of S steps (default 1200: 0.6 s) of the typical squat's maximal jump, the way
simulate_many runs them (MuJoCo's profiling timers off unless --timers). --start caches the start
state and the excitations in FILE (solved once; under valgrind the solve takes minutes).
--builtin runs bench/simulate.py's model with MuJoCo's own muscles and contacts instead.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from jumpsim import native
from jumpsim.model import build, stepped

NSTEP = 1200


def start_and_controls(model: mujoco.MjModel, cache: str | None) -> tuple[np.ndarray, np.ndarray]:
    """The typical squat's physics state (1, nstate) and the example jump's excitations (1, NSTEP, nu)."""
    if cache and Path(cache).exists():
        z = np.load(cache)
        return z["init"], z["control"]
    from jumpsim.pose import typical_squat
    from jumpsim.shipped import example_pattern
    start = typical_squat(model)
    init = start.physics_state(model)[None]
    control = example_pattern().excitation(np.arange(NSTEP) * model.opt.timestep, start.holding)[None]
    if cache:
        np.savez(cache, init=init, control=control)
    return init, control


def builtin(model: mujoco.MjModel, init: np.ndarray) -> tuple[mujoco.MjModel, np.ndarray]:
    """bench/simulate.py's model with MuJoCo's muscles, in the same posture."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    from simulate import builtin_model
    ref = builtin_model()
    data = mujoco.MjData(ref)
    data.qpos[:] = init[0, 1:1 + model.nq]  # a full-physics state starts with the time
    mujoco.mj_forward(ref, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    ref_init = np.empty((1, mujoco.mj_stateSize(ref, spec)))
    mujoco.mj_getState(ref, data, ref_init[0], spec)
    return ref, ref_init


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jumps", type=int, default=100)
    ap.add_argument("--steps", type=int, default=NSTEP)
    ap.add_argument("--start", help="cache of the start state and excitations (.npz)")
    ap.add_argument("--timers", action="store_true", help="keep MuJoCo's profiling timers on")
    ap.add_argument("--builtin", action="store_true", help="the model with MuJoCo's own muscles")
    args = ap.parse_args(argv)
    model = build()
    init, control = start_and_controls(model, args.start)
    if args.builtin:
        model, init = builtin(model, init)
    else:
        model = stepped(model)  # what simulate_many steps
    control = control[:, :min(args.steps, NSTEP)]
    data = [mujoco.MjData(model)]
    with rollout.Rollout(nthread=0) as pool, contextlib.nullcontext() if args.timers else native.timers_off():
        t = time.perf_counter()
        for _ in range(args.jumps):
            pool.rollout(model, data, init, control, nstep=control.shape[1])
        seconds = time.perf_counter() - t
    print(json.dumps({"jumps": args.jumps, "steps": control.shape[1], "builtin": args.builtin, "timers": args.timers,
                      "us_per_step": round(seconds / args.jumps / control.shape[1] * 1e6, 2)}))


if __name__ == "__main__":
    main()

"""Scratch MjData per model and thread, made once and reused: for kinematic evaluations of recorded
states and for the rollouts' threads (allocating one takes about 0.5 ms, ten times such an
evaluation; one set per thread keeps threads apart).

Only the SCRATCH_MODELS models a thread used last keep theirs: an MjData holds its model, and a
tuning run makes a model per candidate, so an unbounded cache would keep every one of them alive.
"""
from __future__ import annotations

import threading

import mujoco

SCRATCH_MODELS = 4
_local = threading.local()


def scratch_datas(model: mujoco.MjModel, n: int) -> list[mujoco.MjData]:
    """This thread's n scratch MjData of `model` (their contents are whatever the last user left)."""
    cache = _local.__dict__.setdefault("datas", {})
    datas = cache.pop(model, [])
    cache[model] = datas  # the most recently used last
    datas.extend(mujoco.MjData(model) for _ in range(n - len(datas)))
    while len(cache) > SCRATCH_MODELS:
        del cache[next(iter(cache))]
    return datas[:n]


def scratch_data(model: mujoco.MjModel) -> mujoco.MjData:
    """This thread's scratch MjData of `model` (the first of scratch_datas)."""
    return scratch_datas(model, 1)[0]

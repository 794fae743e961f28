"""A scratch MjData per model and thread, for kinematic evaluations of recorded states (allocating
one takes about 0.5 ms, ten times such an evaluation; one per thread keeps threads apart)."""
from __future__ import annotations

import threading

import mujoco

_local = threading.local()


def scratch_data(model: mujoco.MjModel) -> mujoco.MjData:
    """This thread's scratch MjData of `model` (its contents are whatever the last user left)."""
    datas = _local.__dict__.setdefault("datas", {})
    if model not in datas:
        datas[model] = mujoco.MjData(model)
    return datas[model]

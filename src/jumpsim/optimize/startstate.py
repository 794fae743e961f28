"""Start postures for the optimization: `jumpsim.pose.start_state(squat_percent)` where the package has
it, else the typical squat for 100% only. (Once pose.start_state ships, this adapter is one line.)"""
from __future__ import annotations

import mujoco

from jumpsim import pose


def start_state(squat_percent: float, model: mujoco.MjModel | None = None):
    if hasattr(pose, "start_state"):
        try:
            return pose.start_state(squat_percent, model=model)
        except TypeError:
            return pose.start_state(squat_percent)
    if float(squat_percent) != 100.0:
        raise ValueError(f"squat_percent = {squat_percent!r}: this jumpsim has only the typical squat (100%); "
                         "other start squats need jumpsim.pose.start_state")
    return pose.typical_squat(model)

"""CSV tables of a trajectory at the simulation's full rate: one header row, units in brackets
("knee_angle_r [deg]"), comma separated, readable by pandas.read_csv.

    coordinates.csv  time, the free joint (position m, quaternion), every hinge angle (deg)
    bcm.csv          time, BCM position (m) and velocity (m/s), MuJoCo world (X anterior, Y left, Z up)
    grf.csv          time, per foot GRF (N) and centre of pressure (m), MuJoCo world
    muscles.csv      time, per muscle excitation, activation (0..1) and tendon force (N)
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from jumpsim.model import SIDES
from jumpsim.simulate import Trajectory

TABLES = ("coordinates", "bcm", "grf", "muscles")


def tables(traj: Trajectory, model: mujoco.MjModel) -> dict[str, tuple[list[str], np.ndarray]]:
    t = traj.time[:, None]
    out = {}
    names = ["time [s]", "root_x [m]", "root_y [m]", "root_z [m]",
             "root_qw [1]", "root_qx [1]", "root_qy [1]", "root_qz [1]"]
    cols = [t, traj.qpos[:, :7]]
    for j in range(1, model.njnt):
        names.append(f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)} [deg]")
        cols.append(np.degrees(traj.qpos[:, model.jnt_qposadr[j]])[:, None])
    out["coordinates"] = (names, np.hstack(cols))
    out["bcm"] = (["time [s]"] + [f"bcm_{a} [m]" for a in "xyz"] + [f"bcm_v{a} [m/s]" for a in "xyz"],
                  np.hstack([t, traj.bcm_pos, traj.bcm_vel]))
    names, cols = ["time [s]"], [t]
    for i, s in enumerate(SIDES):
        names += [f"grf_{s}_{a} [N]" for a in "xyz"] + [f"cop_{s}_{a} [m]" for a in "xyz"]
        cols += [traj.grf[:, i], traj.cop[:, i]]
    out["grf"] = (names, np.hstack(cols))
    names, cols = ["time [s]"], [t]
    for what, arr, unit in (("excitation", traj.excitation, "1"), ("activation", traj.activation, "1"),
                            ("force", traj.muscle_force, "N")):
        names += [f"{m}_{what} [{unit}]" for m in traj.muscle_names]
        cols.append(arr)
    out["muscles"] = (names, np.hstack(cols))
    return out


def write_csv(path: Path, names: list[str], values: np.ndarray) -> None:
    with open(path, "w", newline="") as f:
        f.write(",".join(names) + "\n")
        np.savetxt(f, values, delimiter=",", fmt="%.9g")

"""Segmental energy and power of a jump (the paper's figure 3): what the exports plot and store.

    power = segment_power(traj, model)   # {"HAT": (n,), "thighs": ..., "shanks": ..., "feet": ...} W

A segment's mechanical energy is 1/2 m v_com^2 + 1/2 w^T I w + m g z_com; its power is the rate of
change of that energy (numerical derivative over the trajectory's steps).
"""
from __future__ import annotations

import mujoco
import numpy as np

from jumpsim.simulate import Trajectory

SEGMENT_GROUPS = {"HAT": ("HAT",), "thighs": ("thigh_l", "thigh_r"), "shanks": ("shank_l", "shank_r"),
                  "feet": ("foot_l", "foot_r", "toes_l", "toes_r")}


def segment_energy(traj: Trajectory, model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Mechanical energy (J) of every body, per step."""
    data = mujoco.MjData(model)
    energy = np.zeros((len(traj.time), model.nbody))
    vel = np.zeros(6)
    for k in range(len(traj.time)):
        data.qpos[:] = traj.qpos[k]
        data.qvel[:] = traj.qvel[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        for b in range(1, model.nbody):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)  # at the COM, world axes
            w, v = vel[:3], vel[3:]
            rot = data.ximat[b].reshape(3, 3)
            i_world = rot @ np.diag(model.body_inertia[b]) @ rot.T
            m = model.body_mass[b]
            energy[k, b] = 0.5 * m * v @ v + 0.5 * w @ i_world @ w + m * traj.gravity * data.xipos[b, 2]
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    return {names[b]: energy[:, b] for b in range(1, model.nbody)}


def segment_power(traj: Trajectory, model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Power (W) per segment group (HAT, thighs, shanks, feet incl. toes)."""
    e = segment_energy(traj, model)
    return {grp: np.gradient(sum(e[b] for b in bodies), traj.time) for grp, bodies in SEGMENT_GROUPS.items()}

"""The figures of a jump, from its Trajectory.

Take-off: the first time the total vertical GRF falls below 1% of body weight. Push-off: from the
first 1 mm of BCM movement to take-off. Flight height: v_takeoff^2 / 2g; apex: BCM height at
take-off plus the flight height (the paper's objective, m g h + m hdot^2 / 2, as a height).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from jumpsim.model import GROUPS
from jumpsim.simulate import Trajectory

TAKEOFF_GRF_FRACTION = 0.01
MOVEMENT_THRESHOLD_M = 0.001
FORCE_ONSET_FRACTION = 0.25
SEGMENT_GROUPS = {"HAT": ("HAT",), "thighs": ("thigh_l", "thigh_r"), "shanks": ("shank_l", "shank_r"),
                  "feet": ("foot_l", "foot_r", "toes_l", "toes_r")}


@dataclass
class JumpMetrics:
    took_off: bool
    takeoff_time_s: float | None
    pushoff_duration_s: float | None
    flight_height_m: float
    apex_bcm_height_m: float
    start_bcm_height_m: float
    standing_bcm_height_m: float
    takeoff_vertical_velocity_mps: float | None
    peak_vertical_grf_bw: float
    bcm_height_at_peak_grf_m: float
    force_onset_order: list[str]

    def to_dict(self) -> dict:
        return asdict(self)


def takeoff_index(traj: Trajectory) -> int | None:
    """Index of the first sample with total vertical GRF below 1% of body weight, or None."""
    fz = traj.grf[:, :, 2].sum(axis=1)
    below = np.nonzero(fz < TAKEOFF_GRF_FRACTION * traj.body_weight_n)[0]
    return int(below[0]) if below.size else None


def apex_height(traj: Trajectory) -> float:
    """The jump's objective: apex BCM height if it took off (ballistic from take-off), else the
    highest BCM reached on the ground (so a failed jump still scores finitely)."""
    k = takeoff_index(traj)
    if k is None:
        return float(traj.bcm_pos[:, 2].max())
    vz = traj.bcm_vel[k, 2]
    return float(traj.bcm_pos[k, 2] + max(vz, 0.0) ** 2 / (2 * traj.gravity))


def force_onset_order(traj: Trajectory, end: int | None = None) -> list[str]:
    """Muscle groups (right leg; the legs are alike) sorted by when their force first rises above 25%
    of its push-off peak."""
    force = traj.muscle_force[:end if end else None, len(GROUPS):]
    onset = [int(np.argmax(f >= FORCE_ONSET_FRACTION * f.max())) if f.max() > 0 else len(f) for f in force.T]
    return [GROUPS[i] for i in np.argsort(onset, kind="stable")]


def metrics(traj: Trajectory, standing_bcm_height_m: float | None = None) -> JumpMetrics:
    if standing_bcm_height_m is None:
        from jumpsim.pose import standing_bcm_height
        standing_bcm_height_m = standing_bcm_height()
    k = takeoff_index(traj)
    end = k if k is not None else len(traj.time)
    z = traj.bcm_pos[:, 2]
    moved = np.nonzero(np.linalg.norm(traj.bcm_pos - traj.bcm_pos[0], axis=1) > MOVEMENT_THRESHOLD_M)[0]
    fz = traj.grf[:end, :, 2].sum(axis=1)
    peak = int(np.argmax(fz))
    vz = float(traj.bcm_vel[k, 2]) if k is not None else None
    flight = max(vz, 0.0) ** 2 / (2 * traj.gravity) if vz is not None else 0.0
    return JumpMetrics(
        took_off=k is not None,
        takeoff_time_s=float(traj.time[k]) if k is not None else None,
        pushoff_duration_s=float(traj.time[k] - traj.time[moved[0]]) if k is not None and moved.size else None,
        flight_height_m=float(flight),
        apex_bcm_height_m=apex_height(traj),
        start_bcm_height_m=float(z[0]),
        standing_bcm_height_m=float(standing_bcm_height_m),
        takeoff_vertical_velocity_mps=vz,
        peak_vertical_grf_bw=float(fz[peak] / traj.body_weight_n),
        bcm_height_at_peak_grf_m=float(z[peak]),
        force_onset_order=force_onset_order(traj, end),
    )


def segment_energy(traj: Trajectory, model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Mechanical energy (J) of every body, per step: 1/2 m v_com^2 + 1/2 w^T I w + m g z_com."""
    data = mujoco.MjData(model)
    g = traj.gravity
    n = len(traj.time)
    energy = np.zeros((n, model.nbody))
    vel = np.zeros(6)
    for k in range(n):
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
            energy[k, b] = 0.5 * m * v @ v + 0.5 * w @ i_world @ w + m * g * data.xipos[b, 2]
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    return {names[b]: energy[:, b] for b in range(1, model.nbody)}


def segment_power(traj: Trajectory, model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Power (W) per segment group (HAT, thighs, shanks, feet incl. toes): the rate of change of its
    mechanical energy (the paper's segmental power; its figure 3)."""
    e = segment_energy(traj, model)
    return {grp: np.gradient(sum(e[b] for b in bodies), traj.time) for grp, bodies in SEGMENT_GROUPS.items()}

"""The figures of a jump, from its Trajectory.

Take-off: the first time the total vertical GRF falls below 1% of body weight. Push-off: from the
first 1 mm of BCM movement to take-off. Flight height: v_takeoff^2 / 2g; apex: BCM height at
take-off plus the flight height (the paper's objective, m g h + m hdot^2 / 2, as a height).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from jumpsim.model import GROUPS
from jumpsim.simulate import Trajectory

TAKEOFF_GRF_FRACTION = 0.01
MOVEMENT_THRESHOLD_M = 0.001
FORCE_ONSET_FRACTION = 0.25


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

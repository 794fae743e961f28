"""The figures of a jump, from its Trajectory: one analysis that finds the take-off once.

    from jumpsim.metrics import Analysis, metrics
    jump = Analysis(traj)            # or Analysis(traj, model): the model that simulated it
    jump.takeoff, jump.flight_height_m, jump.apex_m, jump.countermovement_m
    summary = metrics(traj)          # JumpMetrics: what `jumpsim simulate --json` prints

Take-off: when the total vertical GRF falls to 1% of body weight (between samples, by linear
interpolation; the windows "on the ground" end at the first sample below it). Push-off: from the
first departure of the total vertical GRF from its start value by 2% of body weight to take-off, as
force plates time it (onset when the force leaves body weight by a few SD of quiet standing, e.g.
5 SD in Owen et al. 2014, J Strength Cond Res 28:1552; a simulated stance has no noise, so a fixed
2% BW). Flight height: v_takeoff^2 / 2g; apex: BCM height at take-off plus the flight height (the
paper's objective, m g h + m hdot^2 / 2, as a height).
Countermovement: how far the BCM sinks below its start height before take-off (0 for a squat jump
that only rises; a countermovement jump's dip, its depth as in countermovement-jump studies); the
lowest BCM height also on the squat's scale (lowest_bcm_percent: % of the typical squat's BCM height, a
countermovement jump's depth); the unloading, the least vertical GRF before the lowest BCM (a
countermovement jump's unloading phase, below body weight; a squat jump's stays at it).
Off-sagittal excursion: the largest change, on the ground, of hip adduction, hip rotation or subtalar
angle (either leg) from the start squat (how far the legs twist or the knees move in or out).
Flight rotation: how far the whole body turns in the flight (take-off to landing at take-off
height), |angular momentum about the BCM| / moment of inertia x flight time 2 v/g, about the
lateral axis: a jump that takes off spinning backwards or forwards lands on its back or face.
Joint extension timing (hip, knee, ankle; right leg, the legs are alike): per joint, the extension
onset, the first time it extends faster than 30 deg/s (clearly moving, where a held squat has 0; a
countermovement jump's: the start of the extension that reaches the peak, as a dip's first
moments can extend a joint briefly), its peak extension velocity on the ground and when it is reached (the joint sequence of squat-jump
studies: proximal to distal in people, REFERENCE.md section 6).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import cached_property

import mujoco
import numpy as np

from jumpsim.model import GROUPS, PATTERN_GROUPS, SIDES, build, scratch_data
from jumpsim.muscles import MuscleTable
from jumpsim.simulate import TAKEOFF_GRF_FRACTION, Trajectory, takeoff_sample

PUSHOFF_GRF_FRACTION = 0.02
FORCE_ONSET_FRACTION = 0.25   # of a muscle's rise from its holding force to its push-off peak
FORCE_RISE_MIN_FRACTION = 0.02  # of F_max: a smaller rise is no onset (the muscle was not used)
OFF_SAGITTAL_DOFS = ("hip_adduction", "hip_rotation", "subtalar_angle")
HEEL_EVERY_S = 0.0025  # the heels' height is computed at this interval
EXTENSION_ONSET_DPS = 30.0  # deg/s: a joint extending faster has started to extend
EXTENDING_JOINTS = {"hip": ("hip_flexion_r", -1.0), "knee": ("knee_angle_r", 1.0),  # joint, sign of extension
                    "ankle": ("ankle_angle_r", -1.0)}


@dataclass(frozen=True)
class Takeoff:
    """The body's state at the instant of take-off."""
    time_s: float
    bcm_height_m: float
    vertical_velocity_mps: float
    flight_height_m: float  # v^2 / 2g (0 if it leaves the ground moving down)


@dataclass
class JumpMetrics:
    motion: str
    took_off: bool
    takeoff_time_s: float | None
    pushoff_duration_s: float | None
    flight_height_m: float
    apex_bcm_height_m: float
    start_bcm_height_m: float
    countermovement_m: float
    lowest_bcm_height_m: float
    lowest_bcm_percent: float
    unloading_grf_bw: float
    standing_bcm_height_m: float
    takeoff_vertical_velocity_mps: float | None
    peak_vertical_grf_bw: float
    bcm_height_at_peak_grf_m: float
    force_onset_order: list[str]
    force_onset_s: dict[str, float | None]
    off_sagittal_excursion_deg: float
    flight_rotation_deg: float
    extension_onset_s: dict[str, float | None]
    peak_extension_time_s: dict[str, float]
    peak_extension_velocity_dps: dict[str, float]

    def to_dict(self) -> dict:
        return asdict(self)


class Analysis:
    """The events and measures of one simulated jump, each computed once, on demand."""

    def __init__(self, traj: Trajectory, model: mujoco.MjModel | None = None):
        self.traj = traj
        self.model = build(traj.timestep) if model is None else model

    def qpos(self, joint: str) -> np.ndarray:
        """A joint's angle (rad) over the trajectory."""
        return self.traj.qpos[:, self.model.jnt_qposadr[self.model.joint(joint).id]]

    def qvel(self, joint: str) -> np.ndarray:
        return self.traj.qvel[:, self.model.jnt_dofadr[self.model.joint(joint).id]]

    @cached_property
    def vertical_grf(self) -> np.ndarray:
        """Both feet's vertical GRF (N) per sample."""
        return self.traj.grf[:, :, 2].sum(axis=1)

    @cached_property
    def takeoff_index(self) -> int | None:
        """The first sample with total vertical GRF below 1% of body weight (a countermovement jump's:
        with the BCM rising), or None."""
        return takeoff_sample(self.traj)

    @property
    def ground_end(self) -> int:
        """End of the samples on the ground: the take-off sample, or all if it never takes off."""
        return len(self.traj.time) if self.takeoff_index is None else self.takeoff_index

    @cached_property
    def takeoff(self) -> Takeoff | None:
        """The instant the total vertical GRF falls to 1% of body weight (None if it never does), linear
        between the two samples around it, with the BCM height and vertical velocity there. Why not the
        first sample below: in the last push v still grows by up to g dt per 0.5 ms step, so a crossing
        moving by one step would change v^2/2g by ~1 mm, and the 1 mm tolerance of a target height
        could then be met or missed by rounding; interpolated, the flight height moves continuously."""
        k, traj = self.takeoff_index, self.traj
        if k is None:
            return None
        fz, threshold = self.vertical_grf, TAKEOFF_GRF_FRACTION * traj.body_weight_n
        below = 1.0 if k == 0 else (fz[k - 1] - threshold) / (fz[k - 1] - fz[k])
        at = lambda x: float(x[k] if k == 0 else x[k - 1] + below * (x[k] - x[k - 1]))  # noqa: E731
        vz = at(traj.bcm_vel[:, 2])
        return Takeoff(at(traj.time), at(traj.bcm_pos[:, 2]), vz, max(vz, 0.0) ** 2 / (2 * traj.gravity))

    @property
    def flight_height_m(self) -> float:
        """v_takeoff^2 / 2g (0 if it never takes off or leaves the ground moving down)."""
        return 0.0 if self.takeoff is None else self.takeoff.flight_height_m

    @property
    def apex_m(self) -> float:
        """Apex BCM height if it took off (ballistic from take-off), else the highest BCM reached on
        the ground (so a failed jump still has a finite height; a countermovement jump's: after its
        lowest, as its standing start is already high)."""
        if self.takeoff is None:
            z = self.traj.bcm_pos[:, 2]
            return float(z[int(np.argmin(z)):].max() if self.traj.motion == "cmj" else z.max())
        return self.takeoff.bcm_height_m + self.takeoff.flight_height_m

    @cached_property
    def pushoff_onset_index(self) -> int | None:
        """The first sample whose vertical GRF departs from the start's by 2% of body weight."""
        fz = self.vertical_grf[:self.ground_end]
        moved = np.nonzero(np.abs(fz - fz[0]) > PUSHOFF_GRF_FRACTION * self.traj.body_weight_n)[0]
        return int(moved[0]) if moved.size else None

    @property
    def pushoff_duration_s(self) -> float | None:
        if self.takeoff is None or self.pushoff_onset_index is None:
            return None
        return self.takeoff.time_s - float(self.traj.time[self.pushoff_onset_index])

    @cached_property
    def lowest_bcm_index(self) -> int:
        """The sample of the lowest BCM on the ground."""
        return int(np.argmin(self.traj.bcm_pos[:self.ground_end, 2]))

    @property
    def lowest_bcm_m(self) -> float:
        """The lowest BCM height (m) on the ground: a countermovement jump's depth."""
        return float(self.traj.bcm_pos[self.lowest_bcm_index, 2])

    @cached_property
    def heel_lift_m(self) -> float:
        """How far (m) the heels' contact points rise above their start height from the start to the
        lowest BCM (every HEEL_EVERY_S, and at the lowest): a countermovement jump's heels stay down
        in its dip, where a lift lets them slam down (docs/cmj.md)."""
        traj, model, lowest = self.traj, self.model, self.lowest_bcm_index
        every = max(1, int(round(HEEL_EVERY_S / traj.timestep)))
        heels = [model.site(f"contact_{s}_heel_{m}").id for s in "lr" for m in ("medial", "lateral")]
        data = scratch_data(model)
        heights = []
        for k in [*range(0, lowest, every), lowest]:
            data.qpos[:] = traj.qpos[k]
            mujoco.mj_kinematics(model, data)
            heights.append(data.site_xpos[heels, 2].copy())
        return float((np.array(heights) - heights[0]).max())

    @property
    def unloading_grf_bw(self) -> float:
        """The least vertical GRF (body weights) from the start to the lowest BCM on the ground."""
        return float(self.vertical_grf[:self.lowest_bcm_index + 1].min() / self.traj.body_weight_n)

    @property
    def countermovement_m(self) -> float:
        """How far (m) the BCM sinks below its start height on the ground: 0 for a jump that only rises."""
        return float(self.traj.bcm_pos[0, 2]) - self.lowest_bcm_m

    @property
    def off_sagittal_excursion_deg(self) -> float:
        """Largest |q(t) - q(0)| (deg) on the ground of hip adduction, hip rotation and subtalar angle,
        both legs."""
        q = np.stack([self.qpos(f"{dof}_{side}")[:self.ground_end] for dof in OFF_SAGITTAL_DOFS for side in SIDES])
        return float(np.degrees(np.abs(q - q[:, :1]).max()))

    @cached_property
    def flight_rotation_deg(self) -> float:
        """Whole-body pitch over the flight (deg; 0 if it never takes off), from the lateral (y) angular
        momentum about the BCM and the body's moment of inertia about the BCM at take-off."""
        k, traj, model = self.takeoff_index, self.traj, self.model
        vz = float(traj.bcm_vel[k, 2]) if k is not None else 0.0
        if vz <= 0.0:
            return 0.0
        data = scratch_data(model)
        data.qpos[:] = traj.qpos[k]
        data.qvel[:] = traj.qvel[k]
        for stage in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_comVel, mujoco.mj_subtreeVel):
            stage(model, data)  # positions and velocities only: no forces needed
        r = data.xipos[1:] - data.subtree_com[0]
        # each body's inertia about the lateral axis through its centre: (R diag(I) R^T)_yy = sum_k R_yk^2 I_k
        inertia = float((data.ximat[1:, 3:6] ** 2 * model.body_inertia[1:]).sum())
        inertia += float(model.body_mass[1:] @ (r[:, 0] ** 2 + r[:, 2] ** 2))
        return math.degrees(abs(data.subtree_angmom[0, 1]) / inertia * 2.0 * vz / traj.gravity)

    def force_onsets(self) -> dict[str, float | None]:
        """Per muscle group of the pattern (right leg; the legs are alike), the time (s) its force has
        risen by 25% of its rise from the start squat's holding force to its push-off peak; None for
        groups whose force never rises by 2% of F_max (held or switched off: not used to push)."""
        n = len(GROUPS)
        force = self.traj.muscle_force[:self.ground_end, n:]
        rise = force.max(axis=0) - force[0]
        used = rise > FORCE_RISE_MIN_FRACTION * MuscleTable.of(self.model).f_max[n:]
        onset = np.argmax(force - force[0] >= FORCE_ONSET_FRACTION * rise, axis=0)
        return {g: float(self.traj.time[onset[i]]) if used[i] else None for i, g in enumerate(PATTERN_GROUPS)}

    def joint_extension(self) -> tuple[dict, dict, dict]:
        """Per joint of EXTENDING_JOINTS, on the ground: extension onset (s; None if it never extends
        faster than EXTENSION_ONSET_DPS), time of the peak extension velocity (s) and that peak (deg/s)."""
        onset, when, peak = {}, {}, {}
        for name, (joint, sign) in EXTENDING_JOINTS.items():
            v = sign * np.degrees(self.qvel(joint)[:self.ground_end])
            top, first = int(np.argmax(v)), int(np.argmax(v > EXTENSION_ONSET_DPS))
            if self.traj.motion == "cmj":  # the extension that reaches the peak, not the dip's first moments
                slow = np.nonzero(v[:top + 1] <= EXTENSION_ONSET_DPS)[0]
                first = int(slow[-1]) + 1 if slow.size and slow[-1] < top else first
            onset[name] = float(self.traj.time[first]) if v[first] > EXTENSION_ONSET_DPS else None
            when[name], peak[name] = float(self.traj.time[top]), float(v[top])
        return onset, when, peak

    def range_excess_deg(self) -> dict[str, float]:
        """Per limited joint, how far (deg, >= 0) it went past its range over the whole trajectory,
        flight included: MuJoCo's joint stops are soft, so a joint hitting one fast goes a little beyond."""
        out = {}
        for j in np.nonzero(self.model.jnt_limited)[0]:
            q = self.traj.qpos[:, self.model.jnt_qposadr[j]]
            lo, hi = self.model.jnt_range[j]
            out[self.model.joint(j).name] = math.degrees(max(float((q - hi).max()), float((lo - q).max()), 0.0))
        return out


def force_onset_order(onsets: dict[str, float | None]) -> list[str]:
    """The groups by force onset; the unused ones follow in PATTERN_GROUPS order."""
    never = float("inf")
    return sorted(onsets, key=lambda g: never if onsets[g] is None else onsets[g])


def metrics(traj: Trajectory, standing_bcm_height_m: float | None = None,
            model: mujoco.MjModel | None = None) -> JumpMetrics:
    """The summary of a jump (model: the one that simulated it; default: the jump model)."""
    jump = Analysis(traj, model)
    from jumpsim.pose import standing_bcm_height, typical_squat
    if standing_bcm_height_m is None:
        standing_bcm_height_m = standing_bcm_height(jump.model)
    state = jump.takeoff
    fz = jump.vertical_grf[:jump.ground_end]
    peak = int(np.argmax(fz))
    onsets = jump.force_onsets()
    extension_onset, peak_time, peak_velocity = jump.joint_extension()
    return JumpMetrics(
        motion=traj.motion,
        took_off=state is not None,
        takeoff_time_s=state.time_s if state else None,
        pushoff_duration_s=jump.pushoff_duration_s,
        flight_height_m=jump.flight_height_m,
        apex_bcm_height_m=jump.apex_m,
        start_bcm_height_m=float(traj.bcm_pos[0, 2]),
        countermovement_m=jump.countermovement_m,
        lowest_bcm_height_m=jump.lowest_bcm_m,
        lowest_bcm_percent=100.0 * jump.lowest_bcm_m / float(typical_squat(jump.model).bcm[2]),
        unloading_grf_bw=jump.unloading_grf_bw,
        standing_bcm_height_m=float(standing_bcm_height_m),
        takeoff_vertical_velocity_mps=state.vertical_velocity_mps if state else None,
        peak_vertical_grf_bw=float(fz[peak] / traj.body_weight_n),
        bcm_height_at_peak_grf_m=float(traj.bcm_pos[peak, 2]),
        force_onset_order=force_onset_order(onsets),
        force_onset_s=onsets,
        off_sagittal_excursion_deg=jump.off_sagittal_excursion_deg,
        flight_rotation_deg=jump.flight_rotation_deg,
        extension_onset_s=extension_onset,
        peak_extension_time_s=peak_time,
        peak_extension_velocity_dps=peak_velocity,
    )

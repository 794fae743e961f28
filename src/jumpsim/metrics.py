"""The figures of a jump, from its Trajectory.

Take-off: when the total vertical GRF falls to 1% of body weight (between samples, by linear
interpolation; the windows "up to take-off" end at the first sample below it). Push-off: from the
first departure of the total vertical GRF from its start value by 2% of body weight to take-off, as
force plates time it (onset when the force leaves body weight by a few SD of quiet standing, e.g.
5 SD in Owen et al. 2014, J Strength Cond Res 28:1552; a simulated stance has no noise, so a fixed
2% BW). Flight height: v_takeoff^2 / 2g; apex: BCM height at
take-off plus the flight height (the paper's objective, m g h + m hdot^2 / 2, as a height).
Countermovement: how far the BCM sinks below its start height before take-off (0 for a squat jump
that only rises; a countermovement jump's dip, its depth as in countermovement-jump studies).
Off-sagittal excursion: the largest change, on the ground, of hip adduction, hip rotation or subtalar
angle (either leg) from the start squat (how far the legs twist or the knees move in or out).
Flight rotation: how far the whole body turns in the flight (take-off to landing at take-off
height), |angular momentum about the BCM| / moment of inertia x flight time 2 v/g, about the
lateral axis: a jump that takes off spinning backwards or forwards lands on its back or face.
Joint extension timing (hip, knee, ankle; right leg, the legs are alike): per joint, the extension
onset, the first time it extends faster than 30 deg/s (clearly moving, where a held squat has 0), its
peak extension velocity on the ground and when it is reached (the joint sequence of squat-jump
studies: proximal to distal in people, REFERENCE.md section 6).
"""
from __future__ import annotations

import math
import threading
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from jumpsim.model import GROUPS, SIDES, build
from jumpsim.muscles import MuscleTable
from jumpsim.simulate import TAKEOFF_GRF_FRACTION, Trajectory, first_takeoff_sample

PUSHOFF_GRF_FRACTION = 0.02
FORCE_ONSET_FRACTION = 0.25   # of a muscle's rise from its holding force to its push-off peak
FORCE_RISE_MIN_FRACTION = 0.02  # of F_max: a smaller rise is no onset (the muscle was not used)
OFF_SAGITTAL_DOFS = ("hip_adduction", "hip_rotation", "subtalar_angle")
EXTENSION_ONSET_DPS = 30.0  # deg/s: a joint extending faster has started to extend
EXTENDING_JOINTS = {"hip": ("hip_flexion_r", -1.0), "knee": ("knee_angle_r", 1.0),  # joint, sign of extension
                    "ankle": ("ankle_angle_r", -1.0)}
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
    countermovement_m: float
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


def takeoff_index(traj: Trajectory) -> int | None:
    """Index of the first sample with total vertical GRF below 1% of body weight, or None."""
    return first_takeoff_sample(traj.grf[:, :, 2].sum(axis=1), traj.body_weight_n)


@dataclass(frozen=True)
class Takeoff:
    """The body's state at the instant of take-off."""
    time_s: float
    bcm_height_m: float
    vertical_velocity_mps: float
    flight_height_m: float  # v^2 / 2g (0 if it leaves the ground moving down)


def takeoff(traj: Trajectory) -> Takeoff | None:
    """The instant the total vertical GRF falls to 1% of body weight (None if it never does), linear
    between the two samples around it, with the BCM height and vertical velocity there. Why not the
    first sample below: in the last push v still grows by up to g dt per 0.5 ms step, so a crossing
    moving by one step would change v^2/2g by ~1 mm, and the 1 mm tolerance of a target height
    could then be met or missed by rounding; interpolated, the flight height moves continuously."""
    k = takeoff_index(traj)
    if k is None:
        return None
    fz = traj.grf[:, :, 2].sum(axis=1)
    below = 1.0 if k == 0 else (fz[k - 1] - TAKEOFF_GRF_FRACTION * traj.body_weight_n) / (fz[k - 1] - fz[k])
    at = lambda x: float(x[k] if k == 0 else x[k - 1] + below * (x[k] - x[k - 1]))  # noqa: E731
    vz = at(traj.bcm_vel[:, 2])
    return Takeoff(at(traj.time), at(traj.bcm_pos[:, 2]), vz, max(vz, 0.0) ** 2 / (2 * traj.gravity))


def flight_height(traj: Trajectory) -> float:
    """v_takeoff^2 / 2g (0 if it never takes off or leaves the ground moving down)."""
    state = takeoff(traj)
    return 0.0 if state is None else state.flight_height_m


def apex_height(traj: Trajectory) -> float:
    """The jump's objective: apex BCM height if it took off (ballistic from take-off), else the
    highest BCM reached on the ground (so a failed jump still scores finitely)."""
    state = takeoff(traj)
    if state is None:
        return float(traj.bcm_pos[:, 2].max())
    return state.bcm_height_m + state.flight_height_m


def countermovement(traj: Trajectory, end: int | None = None) -> float:
    """How far (m) the BCM sinks below its start height up to `end` (default: take-off, or the whole
    trajectory if it never takes off): 0 for a jump that only rises."""
    z = traj.bcm_pos[:takeoff_index(traj) if end is None else end, 2]  # as off_sagittal_excursion_deg
    return float(z[0] - z.min())


def force_onsets(traj: Trajectory, end: int | None = None, f_max: np.ndarray | None = None) -> dict[str, float | None]:
    """Per muscle group (right leg; the legs are alike), the time (s) its force has risen by 25% of its
    rise from the start squat's holding force to its push-off peak (up to `end`); None for groups
    whose force never rises by 2% of F_max (held or switched off: not used to push)."""
    if f_max is None:
        f_max = MuscleTable.of(build()).f_max
    n = len(GROUPS)
    force = traj.muscle_force[:end, n:]
    rise = force.max(axis=0) - force[0]
    used = rise > FORCE_RISE_MIN_FRACTION * np.asarray(f_max)[n:]
    onset = np.argmax(force - force[0] >= FORCE_ONSET_FRACTION * rise, axis=0)
    return {g: float(traj.time[onset[i]]) if used[i] else None for i, g in enumerate(GROUPS)}


def force_onset_order(onsets: dict[str, float | None]) -> list[str]:
    """The groups by force onset; the unused ones follow in GROUPS order."""
    never = float("inf")
    return sorted(onsets, key=lambda g: never if onsets[g] is None else onsets[g])


def off_sagittal_excursion_deg(traj: Trajectory, end: int | None = None) -> float:
    """Largest |q(t) - q(0)| (deg) of hip adduction, hip rotation and subtalar angle, both legs, up to
    `end` (default: take-off, or the whole trajectory if it never takes off)."""
    model = build()
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{dof}_{side}")]
           for dof in OFF_SAGITTAL_DOFS for side in SIDES]
    q = traj.qpos[:takeoff_index(traj) if end is None else end, adr]
    return float(np.degrees(np.abs(q - q[0]).max()))


def flight_rotation_deg(traj: Trajectory) -> float:
    """Whole-body pitch over the flight (deg; 0 if it never takes off), from the lateral (y) angular
    momentum about the BCM and the body's moment of inertia about the BCM at take-off."""
    k = takeoff_index(traj)
    vz = float(traj.bcm_vel[k, 2]) if k is not None else 0.0
    if vz <= 0.0:
        return 0.0
    model = build()
    data = _kinematics_data(model)
    data.qpos[:] = traj.qpos[k]
    data.qvel[:] = traj.qvel[k]
    for stage in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_comVel, mujoco.mj_subtreeVel):
        stage(model, data)  # positions and velocities only: no forces needed
    r = data.xipos[1:] - data.subtree_com[0]
    # each body's inertia about the lateral axis through its centre: (R diag(I) R^T)_yy = sum_k R_yk^2 I_k
    inertia = float((data.ximat[1:, 3:6] ** 2 * model.body_inertia[1:]).sum())
    inertia += float(model.body_mass[1:] @ (r[:, 0] ** 2 + r[:, 2] ** 2))
    return math.degrees(abs(data.subtree_angmom[0, 1]) / inertia * 2.0 * vz / traj.gravity)


_scratch = threading.local()


def _kinematics_data(model: mujoco.MjModel) -> mujoco.MjData:
    """A scratch MjData per model and thread for kinematic evaluations (allocating one took 0.5 ms,
    ten times the evaluation)."""
    datas = _scratch.__dict__.setdefault("datas", {})
    if model not in datas:
        datas[model] = mujoco.MjData(model)
    return datas[model]


def range_excess_deg(traj: Trajectory, model: mujoco.MjModel | None = None) -> dict[str, float]:
    """Per limited joint, how far (deg, >= 0) it went past its range over the whole trajectory, flight
    included: MuJoCo's joint stops are soft, so a joint hitting one fast goes a little beyond."""
    model = build() if model is None else model
    out = {}
    for j in np.nonzero(model.jnt_limited)[0]:
        q = traj.qpos[:, model.jnt_qposadr[j]]
        lo, hi = model.jnt_range[j]
        out[model.joint(j).name] = math.degrees(max(float((q - hi).max()), float((lo - q).max()), 0.0))
    return out


def joint_extension(traj: Trajectory, end: int | None = None) -> tuple[dict, dict, dict]:
    """Per joint of EXTENDING_JOINTS, up to `end` (default: take-off): extension onset (s; None if it
    never extends faster than EXTENSION_ONSET_DPS), time of the peak extension velocity (s) and that
    peak (deg/s)."""
    model = build()
    qvel = traj.qvel[:takeoff_index(traj) if end is None else end]  # as off_sagittal_excursion_deg
    onset, when, peak = {}, {}, {}
    for name, (joint, sign) in EXTENDING_JOINTS.items():
        v = sign * np.degrees(qvel[:, model.jnt_dofadr[model.joint(joint).id]])
        top, first = int(np.argmax(v)), int(np.argmax(v > EXTENSION_ONSET_DPS))
        onset[name] = float(traj.time[first]) if v[first] > EXTENSION_ONSET_DPS else None
        when[name], peak[name] = float(traj.time[top]), float(v[top])
    return onset, when, peak


def metrics(traj: Trajectory, standing_bcm_height_m: float | None = None) -> JumpMetrics:
    if standing_bcm_height_m is None:
        from jumpsim.pose import standing_bcm_height
        standing_bcm_height_m = standing_bcm_height()
    k = takeoff_index(traj)
    end = k if k is not None else len(traj.time)
    z = traj.bcm_pos[:, 2]
    fz = traj.grf[:end, :, 2].sum(axis=1)
    moved = np.nonzero(np.abs(fz - fz[0]) > PUSHOFF_GRF_FRACTION * traj.body_weight_n)[0]
    peak = int(np.argmax(fz))
    state = takeoff(traj)
    onsets = force_onsets(traj, end)
    extension_onset, peak_time, peak_velocity = joint_extension(traj, end)
    return JumpMetrics(
        took_off=k is not None,
        takeoff_time_s=state.time_s if state else None,
        pushoff_duration_s=state.time_s - float(traj.time[moved[0]]) if state and moved.size else None,
        flight_height_m=flight_height(traj),
        apex_bcm_height_m=apex_height(traj),
        start_bcm_height_m=float(z[0]),
        countermovement_m=countermovement(traj, end),
        standing_bcm_height_m=float(standing_bcm_height_m),
        takeoff_vertical_velocity_mps=state.vertical_velocity_mps if state else None,
        peak_vertical_grf_bw=float(fz[peak] / traj.body_weight_n),
        bcm_height_at_peak_grf_m=float(z[peak]),
        force_onset_order=force_onset_order(onsets),
        force_onset_s=onsets,
        off_sagittal_excursion_deg=off_sagittal_excursion_deg(traj, end),
        flight_rotation_deg=flight_rotation_deg(traj),
        extension_onset_s=extension_onset,
        peak_extension_time_s=peak_time,
        peak_extension_velocity_dps=peak_velocity,
    )


def hip_push_lead_s(traj: Trajectory, model: mujoco.MjModel, window_s: float) -> float | None:
    """How long before take-off (s) the muscles' net hip moment (right leg; the legs are alike) last
    extended the hip, looked for in the last `window_s` up to take-off: `window_s` if it did not
    extend there, None if the jump never takes off."""
    k = takeoff_index(traj)
    if k is None:
        return None
    steps = np.nonzero(traj.time[:k + 1] >= traj.time[k] - window_s)[0]
    moment = traj.muscle_moment[steps, model.jnt_dofadr[model.joint("hip_flexion_r").id]]
    extending = steps[moment < 0]  # hip flexion is positive
    return float(traj.time[k] - traj.time[extending[-1]]) if len(extending) else window_s


def hip_flexion_at_takeoff_deg(traj: Trajectory, model: mujoco.MjModel) -> float | None:
    """Right hip flexion (deg) at take-off, None if the jump never takes off."""
    k = takeoff_index(traj)
    return None if k is None else math.degrees(traj.qpos[k, model.jnt_qposadr[model.joint("hip_flexion_r").id]])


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

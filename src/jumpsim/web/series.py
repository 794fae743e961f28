"""What the page draws, in the glTF's terms (its axes, metres, its joint names): a jump's time series
and a start posture.

    jump_series(traj, model, summary)   # plots at the simulation step; BCM path and muscle
                                        # activations at the glTF's frame rate; the muscle lines;
                                        # a countermovement jump's time of its lowest BCM
    posture(state, model)               # a start squat as the glTF joints' local transforms

The muscle lines are gait2392's origin-to-insertion lines of the video (export.render), each end
given in the frame of the glTF joint its segment is skinned to, so the page moves them with the
skeleton: world = joint.matrixWorld x offset.
"""
from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from jumpsim.export.gltf import MJ_TO_GLTF, Rig
from jumpsim.export.motion import DEFAULT_FPS, Motion, interpolate, sample_times
from jumpsim.export.render import muscle_lines
from jumpsim.model import build, muscle_names
from jumpsim.muscles import both_legs
from jumpsim.pose import StartState
from jumpsim.simulate import Trajectory

PLOTTED_JOINTS = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")   # gait2392 signs, as in the CSV


def _rounded(values, digits: int = 5) -> list:
    return np.round(np.asarray(values, float), digits).tolist()


def muscle_anchors(model: mujoco.MjModel) -> list[dict]:
    """Every muscle line's origin and insertion as a glTF joint's name and an offset in its frame."""
    rig = Rig(model)
    rest = Motion.from_qpos(rig.rest_qpos(), model)
    pos, rot = rig.frames(rest)
    lines = []
    for name, line in muscle_lines().items():
        ends = {}
        for end in ("origin", "insertion"):
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, line[end]["body"])
            joint = rig.skeleton.segment_bone[body]
            world = (rest.xmat[0, body] @ np.asarray(line[end]["pos"]) + rest.xpos[0, body]) @ MJ_TO_GLTF.T
            ends[end] = {"joint": rig.names[joint], "offset": _rounded(rot[0, joint].T @ (world - pos[0, joint]))}
        lines.append({"muscle": name, **ends})
    return lines


def lowest_bcm_s(traj: Trajectory, takeoff_s: float | None) -> float:
    """The time (s from the start) of the lowest BCM before take-off (the whole jump without one)."""
    t = traj.time - traj.time[0]
    ground = t <= takeoff_s if takeoff_s is not None else np.ones(len(t), bool)
    return float(t[int(np.argmin(np.where(ground, traj.bcm_pos[:, 2], np.inf)))])


def jump_series(traj: Trajectory, model: mujoco.MjModel, summary: dict, fps: float = DEFAULT_FPS) -> dict:
    """The plots' series (time from the start, s), and per animation frame the BCM (glTF axes, m)
    and each muscle's activation (0..1); the motion, and a countermovement jump's time of its
    lowest BCM (the page marks it; None for a squat jump)."""
    t0 = traj.time[0]
    motion = summary.get("motion", "sj")
    frames = sample_times(float(traj.time[-1] - t0), fps)
    activation = interpolate(traj, frames + t0, traj.activation)
    angles = {f"{j}_deg": np.degrees(traj.qpos[:, model.jnt_qposadr[model.joint(j).id]]) for j in PLOTTED_JOINTS}
    return {
        "fps": fps,
        "duration_s": float(traj.time[-1] - t0),
        "takeoff_s": summary.get("takeoff_time_s"),
        "motion": motion,
        "lowest_bcm_s": lowest_bcm_s(traj, summary.get("takeoff_time_s")) if motion == "cmj" else None,
        "plots": {"time_s": _rounded(traj.time - t0, 6),
                  "vertical_grf_bw": _rounded(traj.grf[:, :, 2].sum(axis=1) / traj.body_weight_n, 4),
                  "bcm_height_m": _rounded(traj.bcm_pos[:, 2]),
                  **{k: _rounded(v, 3) for k, v in angles.items()}},
        "frames": {"time_s": _rounded(frames, 6),
                   "bcm": _rounded(interpolate(traj, frames + t0, traj.bcm_pos) @ MJ_TO_GLTF.T),
                   "activation": {m: _rounded(activation[:, i], 4) for i, m in enumerate(traj.muscle_names)}},
        "muscle_lines": muscle_anchors(model),
    }


def posture(state: StartState, model: mujoco.MjModel | None = None) -> dict:
    """The start posture as every glTF joint's translation (m) and rotation (quaternion x, y, z, w)
    relative to its parent, the BCM (glTF axes) and the muscles' holding activations."""
    model = model or build()
    rig = Rig(model)
    trans, rots = rig.local(*rig.frames(Motion.from_qpos(state.qpos, model)))
    quats = Rotation.from_matrix(rots[0]).as_quat()   # scalar last, as glTF
    return {"joints": {name: {"translation": _rounded(trans[0, j], 6), "rotation": _rounded(quats[j], 6)}
                       for j, name in enumerate(rig.names)},
            "bcm": _rounded(np.asarray(state.bcm) @ MJ_TO_GLTF.T),
            "activation": dict(zip(muscle_names(), _rounded(both_legs(state.holding), 4)))}

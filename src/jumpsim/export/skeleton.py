"""The animation skeleton read off the MuJoCo model: joint centres, segment frames and end sites.

A BVH joint must rotate its segment about a fixed point, so the skeleton is built on MuJoCo's joint
anchors: hip centre (thigh origin), knee hinge (offset from the shank origin, gait2392's tibia origin),
ankle (foot origin; the talus), subtalar axis point (the calcaneus) and MTP (toes origin). The talus is
not a MuJoCo body: its frame is the shank's turned by the ankle angle alone.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources

import mujoco
import numpy as np

from jumpsim.model import SIDES


@dataclass
class Bone:
    name: str                  # BVH joint name
    parent: int                # index in the skeleton, -1 for the root
    offset: np.ndarray         # joint point in the parent's frame, from the parent's joint point (MuJoCo axes)
    body: int                  # the MuJoCo body whose frame the bone's follows (-1: the talus, no body)
    end_site: np.ndarray | None = None   # an end site in this joint's frame, if it ends a chain


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) about a unit axis by angles (n,)."""
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def _capsule_tip(model: mujoco.MjModel, body: int, direction: np.ndarray) -> np.ndarray:
    """The point of the body's visual geoms farthest along direction (in the body frame)."""
    best, best_d = np.zeros(3), -np.inf
    for g in np.nonzero(model.geom_bodyid == body)[0]:
        pos, size = model.geom_pos[g], model.geom_size[g]
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, model.geom_quat[g])
        ends = [pos]
        if int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
            ax = mat.reshape(3, 3)[:, 2] * size[1]
            ends = [pos + ax, pos - ax]
        for e in ends:
            p = e + size[0] * direction
            if p @ direction > best_d:
                best, best_d = p, p @ direction
    return best


def torso_origin_mj() -> np.ndarray:
    body = tomllib.loads(resources.files("jumpsim.model").joinpath("body.toml").read_text())
    x, y, z = body["bodies"]["torso"]["origin_in_pelvis"]
    return np.array([x, -z, y])


class Skeleton:
    """Root (pelvis), a locked lumbar joint ending at the head top, and per leg hip, knee, ankle,
    subtalar, mtp (toe tip end site). Left leg first."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        bid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        jid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        hat = bid("HAT")
        torso = torso_origin_mj()
        head_top = _capsule_tip(model, hat, np.array([0.0, 0.0, 1.0]))
        self.bones = [Bone("pelvis", -1, np.zeros(3), hat),
                      Bone("lumbar", 0, torso, hat, end_site=head_top - torso)]
        self.hat = hat
        self.segment_bone = {hat: 1}     # the bone each segment's drawing moves with: the trunk's
        self.legs = {}
        for s in SIDES:
            thigh, shank, foot, toes = (bid(f"{n}_{s}") for n in ("thigh", "shank", "foot", "toes"))
            knee, ankle, sub = (jid(f"{n}_{s}") for n in ("knee_angle", "ankle_angle", "subtalar_angle"))
            i = len(self.bones)
            knee_pos = model.jnt_pos[knee]
            sub_pos = model.jnt_pos[sub]
            tip = _capsule_tip(model, toes, np.array([1.0, 0.0, 0.0]))
            self.bones += [Bone(f"hip_{s}", 0, model.body_pos[thigh].copy(), thigh),
                           Bone(f"knee_{s}", i, model.body_pos[shank] + knee_pos, shank),
                           Bone(f"ankle_{s}", i + 1, model.body_pos[foot] - knee_pos, -1),
                           Bone(f"subtalar_{s}", i + 2, sub_pos.copy(), foot),
                           Bone(f"mtp_{s}", i + 3, model.body_pos[toes] - sub_pos, toes, end_site=tip)]
            self.segment_bone.update({thigh: i, shank: i + 1, foot: i + 3, toes: i + 4})
            self.legs[s] = {"bodies": (thigh, shank, foot, toes), "ankle": ankle,
                            "anchors": (jid(f"hip_flexion_{s}"), knee, ankle, sub, jid(f"mtp_angle_{s}"))}
        for b in self.bones:
            b.offset = np.asarray(b.offset, float)

    def frames(self, motion) -> tuple[np.ndarray, np.ndarray]:
        """World positions (m, nbones, 3) of the joint points and world rotations (m, nbones, 3, 3)
        of the bones' frames, MuJoCo axes."""
        m = len(motion)
        pos = np.empty((m, len(self.bones), 3))
        rot = np.empty((m, len(self.bones), 3, 3))
        hat = self.hat
        pos[:, 0] = motion.xpos[:, hat]
        rot[:, 0] = motion.xmat[:, hat]
        rot[:, 1] = motion.xmat[:, hat]
        pos[:, 1] = motion.xpos[:, hat] + np.einsum("kij,j->ki", motion.xmat[:, hat], self.bones[1].offset)
        i = 2
        for s in SIDES:
            leg = self.legs[s]
            thigh, shank, foot, toes = leg["bodies"]
            j = leg["ankle"]
            q = motion.qpos[:, self.model.jnt_qposadr[j]]
            talus = motion.xmat[:, shank] @ _axis_rotation(self.model.jnt_axis[j], q)
            for n, r in enumerate((motion.xmat[:, thigh], motion.xmat[:, shank], talus,
                                   motion.xmat[:, foot], motion.xmat[:, toes])):
                rot[:, i + n] = r
                pos[:, i + n] = motion.anchor[:, leg["anchors"][n]]
            i += 5
        return pos, rot

"""BVH (Biovision hierarchy) for Blender, Maya and MotionBuilder.

Conventions, stated once: Y up, X anterior, Z to the subject's right (OpenSim's ground frame);
metres by default (Blender reads BVH units as its own, metres; Maya and MotionBuilder work in
centimetres: units="cm"); the root (pelvis) has channels Xposition Yposition Zposition Zrotation Xrotation Yrotation,
every other joint Zrotation Xrotation Yrotation, degrees, intrinsic order (a vertex v of a joint is
moved by Rz Rx Ry v), the same Z-X-Y order as gait2392's hip and pelvis coordinates. The rest pose
(all angles 0) is the model's reference pose: upright, legs straight. The lumbar joint is locked at 0
(its channels stay 0); the head top and toe tips are end sites. The frame time is written with
every digit of 1 / fps (as the shortest text that reads back as the same double), so that a reader
computing the rate as 1 / frame time gets the rate exactly: 120, not 120.00005.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from jumpsim.checks import one_of
from jumpsim.export.motion import MJ_TO_YUP, Motion
from jumpsim.export.skeleton import Skeleton

UNITS_PER_M = {"m": 1.0, "cm": 100.0}
DEFAULT_UNITS = "m"


def _fmt(v) -> str:
    return " ".join(f"{x:.6f}" for x in v)


def bvh_text(motion: Motion, model, units: str = DEFAULT_UNITS) -> str:
    scale = UNITS_PER_M[one_of("--bvh-units", units, tuple(UNITS_PER_M))]
    sk = Skeleton(model)
    C = MJ_TO_YUP
    pos, rot = sk.frames(motion)
    ry = np.einsum("ij,kbjl,ml->kbim", C, rot, C)        # rotations in Y-up axes
    children = {i: [j for j, b in enumerate(sk.bones) if b.parent == i] for i in range(len(sk.bones))}
    lines = []

    def write(i: int, depth: int) -> None:
        b = sk.bones[i]
        ind = "  " * depth
        lines.append(f"{ind}{'ROOT' if b.parent < 0 else 'JOINT'} {b.name}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}  OFFSET {_fmt(C @ b.offset * scale)}")
        if b.parent < 0:
            lines.append(f"{ind}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{ind}  CHANNELS 3 Zrotation Xrotation Yrotation")
        for c in children[i]:
            write(c, depth + 1)
        if b.end_site is not None:
            lines.extend([f"{ind}  End Site", f"{ind}  {{",
                          f"{ind}    OFFSET {_fmt(C @ b.end_site * scale)}", f"{ind}  }}"])
        lines.append(f"{ind}}}")

    lines.append("HIERARCHY")
    write(0, 0)
    # channel values in the order the hierarchy lists the joints (depth first)
    order = []

    def walk(i):
        order.append(i)
        for c in children[i]:
            walk(c)
    walk(0)
    cols = []
    for i in order:
        b = sk.bones[i]
        local = ry[:, i] if b.parent < 0 else np.swapaxes(ry[:, b.parent], 1, 2) @ ry[:, i]
        euler = Rotation.from_matrix(local).as_euler("ZXY", degrees=True)
        euler = np.degrees(np.unwrap(np.radians(euler), axis=0))
        if b.parent < 0:
            cols.append(pos[:, i] @ C.T * scale)
        cols.append(euler)
    values = np.hstack(cols)
    lines += ["MOTION", f"Frames: {len(motion)}", f"Frame Time: {float(1.0 / motion.fps)!r}"]
    lines += [" ".join(f"{x:.5f}" for x in row) for row in values]
    return "\n".join(lines) + "\n"


def write_bvh(path: Path, motion: Motion, model, units: str = DEFAULT_UNITS) -> None:
    Path(path).write_text(bvh_text(motion, model, units))

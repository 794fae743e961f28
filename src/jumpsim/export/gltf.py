"""glTF 2.0 binary (.glb): one node per segment (the MuJoCo bodies, in their parent-child hierarchy),
one animation with a translation and a rotation channel per node (linear interpolation, frames at the
Motion's rate), and simple meshes (the model's capsules and head sphere, triangulated).

glTF axes: +Y up, +Z forward (the subject's anterior), +X the subject's left; metres. A node's
translation/rotation are its body frame relative to its parent's body frame.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pygltflib as gl

from jumpsim.export.motion import Motion

# MuJoCo world (X anterior, Y left, Z up) -> glTF (X left, Y up, Z anterior); a proper rotation
MJ_TO_GLTF = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
SIDE_COLOURS = {"l": (0.45, 0.6, 0.85, 1.0), "r": (0.85, 0.55, 0.45, 1.0), "": (0.8, 0.75, 0.65, 1.0)}


def _capsule_mesh(radius: float, half: float, n_around: int = 12, n_cap: int = 4):
    """Vertices, normals and triangles of a capsule along z (a sphere if half = 0)."""
    rings = []  # (z offset of the ring centre, polar angle)
    for i in range(n_cap + 1):
        rings.append((half, np.pi / 2 * i / n_cap))
    for i in range(n_cap + 1):
        rings.append((-half, np.pi / 2 + np.pi / 2 * i / n_cap))
    verts, norms = [], []
    for zc, th in rings:
        for j in range(n_around):
            ph = 2 * np.pi * j / n_around
            n = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
            verts.append(n * radius + [0, 0, zc])
            norms.append(n)
    tris = []
    for r in range(len(rings) - 1):
        for j in range(n_around):
            a, b = r * n_around + j, r * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            tris += [(a, c, b), (b, c, d)]
    verts, norms, tris = np.array(verts), np.array(norms), np.array(tris)
    # drop triangles with repeated positions (poles)
    keep = []
    for t in tris:
        p = verts[t]
        if np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])) > 1e-12:
            keep.append(t)
    return verts, norms, np.array(keep)


def _body_mesh(model: mujoco.MjModel, body: int):
    vs, ns, ts, off = [], [], [], 0
    for g in np.nonzero(model.geom_bodyid == body)[0]:
        kind = int(model.geom_type[g])
        if kind not in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_SPHERE)):
            continue
        size = model.geom_size[g]
        v, n, t = _capsule_mesh(size[0], size[1] if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE) else 0.0)
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, model.geom_quat[g])
        rot = MJ_TO_GLTF @ mat.reshape(3, 3)
        vs.append((v @ rot.T) + MJ_TO_GLTF @ model.geom_pos[g])
        ns.append(n @ rot.T)
        ts.append(t + off)
        off += len(v)
    if not vs:
        return None
    return (np.vstack(vs).astype(np.float32), np.vstack(ns).astype(np.float32),
            np.vstack(ts).astype(np.uint16))


def _quat_xyzw(mat: np.ndarray) -> np.ndarray:
    """Rotation matrices (m, 3, 3) -> unit quaternions (m, 4) x, y, z, w, sign-continuous in time."""
    q = np.empty((len(mat), 4))
    for k, r in enumerate(mat):
        w = np.empty(4)
        mujoco.mju_mat2Quat(w, r.reshape(9))
        q[k] = [w[1], w[2], w[3], w[0]]
    for k in range(1, len(q)):
        if q[k] @ q[k - 1] < 0:
            q[k] = -q[k]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


class _Blob:
    def __init__(self):
        self.data = bytearray()
        self.views: list[gl.BufferView] = []
        self.accessors: list[gl.Accessor] = []

    def add(self, arr: np.ndarray, kind: str, component: int, target: int | None = None,
            minmax: bool = False) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        raw = np.ascontiguousarray(arr).tobytes()
        self.views.append(gl.BufferView(buffer=0, byteOffset=len(self.data), byteLength=len(raw),
                                        target=target))
        self.data += raw
        acc = gl.Accessor(bufferView=len(self.views) - 1, componentType=component, count=len(arr),
                          type=kind)
        if minmax:
            a = arr.reshape(len(arr), -1)
            acc.min = [float(x) for x in a.min(axis=0)]
            acc.max = [float(x) for x in a.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def local_poses(motion: Motion, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Per frame and body (1..nbody-1): translation (glTF axes) and rotation matrix relative to the parent."""
    m, nb = len(motion), model.nbody
    trans = np.zeros((m, nb, 3))
    rots = np.zeros((m, nb, 3, 3))
    for b in range(1, nb):
        p = model.body_parentid[b]
        rp = motion.xmat[:, p]
        d = motion.xpos[:, b] - motion.xpos[:, p]
        local_t = np.einsum("kji,kj->ki", rp, d)
        local_r = np.swapaxes(rp, 1, 2) @ motion.xmat[:, b]
        trans[:, b] = local_t @ MJ_TO_GLTF.T
        rots[:, b] = MJ_TO_GLTF @ local_r @ MJ_TO_GLTF.T
    return trans, rots


def write_glb(path: Path, motion: Motion, model: mujoco.MjModel) -> None:
    blob = _Blob()
    names = motion.body_names
    materials = {}
    for side, rgba in SIDE_COLOURS.items():
        materials[side] = len(materials)
    gltf = gl.GLTF2(asset=gl.Asset(version="2.0", generator="jumpsim"),
                    materials=[gl.Material(name=f"segment{('_' + s) if s else ''}", doubleSided=False,
                                           pbrMetallicRoughness=gl.PbrMetallicRoughness(
                                               baseColorFactor=list(c), metallicFactor=0.0,
                                               roughnessFactor=0.8))
                               for s, c in SIDE_COLOURS.items()])
    trans, rots = local_poses(motion, model)
    nodes, meshes = [], []
    for b in range(1, model.nbody):
        node = gl.Node(name=names[b], translation=[float(x) for x in trans[0, b]],
                       rotation=[float(x) for x in _quat_xyzw(rots[:1, b])[0]])
        mesh = _body_mesh(model, b)
        if mesh is not None:
            v, n, t = mesh
            side = names[b][-1] if names[b][-2:] in ("_l", "_r") else ""
            pos = blob.add(v, "VEC3", gl.FLOAT, gl.ARRAY_BUFFER, minmax=True)
            nrm = blob.add(n, "VEC3", gl.FLOAT, gl.ARRAY_BUFFER)
            idx = blob.add(t.reshape(-1), "SCALAR", gl.UNSIGNED_SHORT, gl.ELEMENT_ARRAY_BUFFER)
            meshes.append(gl.Mesh(name=f"{names[b]}_mesh", primitives=[gl.Primitive(
                attributes=gl.Attributes(POSITION=pos, NORMAL=nrm), indices=idx,
                material=materials[side])]))
            node.mesh = len(meshes) - 1
        nodes.append(node)
    for b in range(1, model.nbody):
        p = model.body_parentid[b]
        if p > 0:
            nodes[p - 1].children.append(b - 1)
    times = (motion.time - motion.time[0]).astype(np.float32)
    t_acc = blob.add(times, "SCALAR", gl.FLOAT, minmax=True)
    samplers, channels = [], []
    for b in range(1, model.nbody):
        tr = blob.add(trans[:, b].astype(np.float32), "VEC3", gl.FLOAT)
        rq = blob.add(_quat_xyzw(rots[:, b]).astype(np.float32), "VEC4", gl.FLOAT)
        for acc, what in ((tr, "translation"), (rq, "rotation")):
            samplers.append(gl.AnimationSampler(input=t_acc, output=acc, interpolation="LINEAR"))
            channels.append(gl.AnimationChannel(sampler=len(samplers) - 1,
                                                target=gl.AnimationChannelTarget(node=b - 1, path=what)))
    gltf.nodes = nodes
    gltf.meshes = meshes
    gltf.scenes = [gl.Scene(name="jump", nodes=[i for i in range(len(nodes))
                                                 if model.body_parentid[i + 1] == 0])]
    gltf.scene = 0
    gltf.animations = [gl.Animation(name="jump", samplers=samplers, channels=channels)]
    while len(blob.data) % 4:
        blob.data.append(0)
    gltf.buffers = [gl.Buffer(byteLength=len(blob.data))]
    gltf.bufferViews = blob.views
    gltf.accessors = blob.accessors
    gltf.set_binary_blob(bytes(blob.data))
    gltf.save_binary(str(path))

"""Imports jump.glb and jump.bvh into Blender as an animator would (the glTF and BVH importers that
ship with Blender, default options but for the BVH's "Update Scene FPS") and reports what came in.

    blender -b --factory-startup --python tools/blender_check.py -- jump.glb jump.bvh FPS FRAME [FRAME ...]

Prints one line, "RESULT {json}": per file the objects, armatures, meshes and actions created, the
bones with their parents, and each bone's head in Blender's world (Z up, metres: Blender units)
at the given animation frames (frame k is at k / FPS s); for the BVH also the scene's frame rate.
Debian's Blender 3.4 runs on Python 3.11 and numpy 1.24, which dropped two things its importers
use (open()'s "U" mode, numpy.bool); both are put back here, in this process only.
"""
import builtins
import json
import sys

import bpy
import numpy

numpy.bool = bool


def _open_without_u(file, mode="r", *args, **kwargs):
    return builtins.open(file, mode.replace("U", ""), *args, **kwargs)


def _report(first_frame: int, frames: list[int]) -> dict:
    scene = bpy.context.scene
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    out = {"objects": len(scene.objects), "armatures": len(armatures),
           "meshes": [o.name for o in scene.objects if o.type == "MESH"],
           "actions": [a.name for a in bpy.data.actions], "fps": scene.render.fps,
           "fps_base": scene.render.fps_base, "bones": {}, "heads": {}}
    if armatures:
        arm = armatures[0]
        out["bones"] = {b.name: b.parent.name if b.parent else None for b in arm.data.bones}
        for k in frames:
            scene.frame_set(first_frame + k)
            out["heads"][k] = {p.name: list(arm.matrix_world @ p.head) for p in arm.pose.bones}
    return out


def main(glb: str, bvh: str, fps: int, frames: list[int]) -> dict:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.fps = fps        # the glTF importer keys seconds at the scene's rate
    bpy.ops.import_scene.gltf(filepath=glb)
    result = {"glb": _report(0, frames)}      # glTF time 0 at frame 0
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import io_anim_bvh.import_bvh
    io_anim_bvh.import_bvh.open = _open_without_u
    bpy.ops.import_anim.bvh(filepath=bvh, update_scene_fps=True)
    result["bvh"] = _report(1, frames)        # the importer's default start frame: BVH frame 0 at 1
    return result


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:]
    print("RESULT " + json.dumps(main(args[0], args[1], int(args[2]), [int(a) for a in args[3:]])))

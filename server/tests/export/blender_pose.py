"""Run by Blender's Python (the `bpy` wheel in .venv-blender, not our .venv): imports a BVH or
GLB the way a user would (File > Import with its defaults; for glTF the scene's frame rate set
from the file's `extras.fps` first, as Blender's glTF importer places keys at t * scene fps) and
writes what Blender made of it to an .npz: the armature's bone names, the scene's frame rate and
frame range, the keyframe count, and per frame every bone's world matrix and head.

    .venv-blender/bin/python blender_pose.py IN.bvh|IN.glb OUT.npz
"""

import json
import struct
import sys

import bpy
import numpy as np


def main(path: str, out: str) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if path.endswith(".bvh"):
        bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=True, update_scene_duration=True)
        first = scene.frame_start
    else:
        with open(path, "rb") as fh:
            fh.read(12)
            length, _ = struct.unpack("<I4s", fh.read(8))
            doc = json.loads(fh.read(length))
        scene.render.fps = round(doc["animations"][0]["extras"]["fps"])
        scene.render.fps_base = 1.0
        bpy.ops.import_scene.gltf(filepath=path)
        first = 0
    arm = next(o for o in scene.objects if o.type == "ARMATURE")
    action = arm.animation_data.action
    keys = max(len(fc.keyframe_points) for fc in action.fcurves)
    key_frames = sorted({round(k.co[0], 6) for fc in action.fcurves for k in fc.keyframe_points})
    names = [b.name for b in arm.data.bones]
    W = np.array(arm.matrix_world)
    rest = np.array([W @ np.array(b.matrix_local) for b in arm.data.bones])
    posed, heads = [], []
    for f in range(keys):
        scene.frame_set(first + f)
        posed.append([W @ np.array(pb.matrix) for pb in (arm.pose.bones[n] for n in names)])
        heads.append([np.array(arm.matrix_world @ arm.pose.bones[n].head) for n in names])
    np.savez(
        out,
        names=np.array(names),
        fps=scene.render.fps / scene.render.fps_base,
        frame_start=scene.frame_start,
        frame_end=scene.frame_end,
        keys=keys,
        key_frames=np.array(key_frames),
        rest=rest,
        posed=np.array(posed),
        heads=np.array(heads),
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

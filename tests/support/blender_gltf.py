"""Run inside Blender (``blender -b --factory-startup --python blender_gltf.py -- SPEC OUT``).

SPEC is a JSON file: ``{"imports": [{"path": ..., "fps": 120, "frames": [0, 5]}], "export":
{"path": ..., "fps": 30}}`` (either part may be missing). For each import, Blender's glTF
add-on opens the file at that scene rate and the head of every pose bone is taken at each
frame (Blender's frame f is the file's time f / fps). The export builds an armature with an
action (two root bones, a branching spine, keyed turns and moves), writes it as GLB with the
add-on and takes the heads of its frames. OUT gets ``{"imports": [{frame: {bone: [x, y, z]}}],
"export": {frame: {bone: [x, y, z]}}}``: world positions in glTF's axes (metres, y up).
"""

import json
import math
import sys

import bpy
import numpy

# Debian's Blender 3.4 add-on calls numpy.bool, which Debian's numpy 1.24 no longer has
# (it fails on every mesh with normals); the alias it meant is the builtin bool.
if not hasattr(numpy, "bool"):
    numpy.bool = bool


def heads(armature, frames) -> dict:
    """Each pose bone's head at each frame, glTF axes: Blender's (x, y, z) is glTF's (x, -z, y)."""
    scene = bpy.context.scene
    found = {}
    for frame in frames:
        scene.frame_set(frame)
        found[frame] = {}
        for bone in armature.pose.bones:
            x, y, z = armature.matrix_world @ bone.head
            found[frame][bone.name] = [x, z, -y]
    return found


def import_heads(item: dict) -> dict:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.fps = item["fps"]
    bpy.ops.import_scene.gltf(filepath=item["path"])
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    return heads(armatures[0], item["frames"])


def keyed_armature(fps: int, frames: int):
    """An armature with an action of ``frames`` keyed frames from frame 1."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = fps
    scene.frame_start, scene.frame_end = 1, frames
    data = bpy.data.armatures.new("Rig")
    armature = bpy.data.objects.new("Rig", data)
    scene.collection.objects.link(armature)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    bones = (
        ("hips", (0, 0, 1.0), (0, 0, 1.1), None),
        ("spine", (0, 0, 1.1), (0, 0.02, 1.4), "hips"),
        ("head", (0, 0.02, 1.4), (0, 0.02, 1.6), "spine"),
        ("upperarm.L", (0.2, 0, 1.35), (0.45, 0, 1.3), "spine"),
        ("forearm.L", (0.45, 0, 1.3), (0.7, -0.05, 1.3), "upperarm.L"),
        ("hand.L", (0.7, -0.05, 1.3), (0.8, -0.05, 1.3), "forearm.L"),
        ("thigh.L", (0.1, 0, 0.95), (0.1, 0.02, 0.5), "hips"),
        ("shin.L", (0.1, 0.02, 0.5), (0.1, 0, 0.08), "thigh.L"),
        ("prop", (0.5, 0.3, 0.2), (0.5, 0.3, 0.4), None),
    )
    for name, head, tail, parent in bones:
        bone = data.edit_bones.new(name)
        bone.head, bone.tail = head, tail
        if parent:
            bone.parent = data.edit_bones[parent]
    bpy.ops.object.mode_set(mode="POSE")
    pose = armature.pose.bones
    for bone in pose:
        bone.rotation_mode = "XYZ"
    pose["upperarm.L"].rotation_mode = "QUATERNION"
    for frame in range(1, frames + 1):
        t = (frame - 1) / (frames - 1)
        pose["hips"].location = (0.1 * t, 0.3 * t, 0.05 * math.sin(6 * t))
        pose["hips"].rotation_euler = (0.1 * t, 0.2 * t, 0.5 * t)
        pose["spine"].rotation_euler = (0.3 * math.sin(4 * t), 0, 0.2)
        pose["upperarm.L"].rotation_quaternion = (math.cos(t), 0, math.sin(t), 0)
        pose["forearm.L"].rotation_euler = (0, 0, 1.2 * t)
        pose["hand.L"].rotation_euler = (0.5 * t, 0, 0)
        pose["thigh.L"].rotation_euler = (-0.8 * t, 0, 0)
        pose["shin.L"].rotation_euler = (1.0 * t, 0, 0)
        pose["prop"].location = (0, 0, 0.2 * t)
        for bone in pose:
            rotation = "rotation_quaternion" if bone.rotation_mode == "QUATERNION" else None
            bone.keyframe_insert("location", frame=frame)
            bone.keyframe_insert(rotation or "rotation_euler", frame=frame)
    bpy.ops.object.mode_set(mode="OBJECT")
    return armature


def export_heads(item: dict) -> dict:
    frames = item.get("frames", 20)
    armature = keyed_armature(item["fps"], frames)
    bpy.ops.export_scene.gltf(filepath=item["path"], export_format="GLB", export_animations=True)
    return heads(armature, range(1, frames + 1))


def main() -> None:
    spec_path, out_path = sys.argv[sys.argv.index("--") + 1 :]
    with open(spec_path, encoding="utf-8") as stream:
        spec = json.load(stream)
    result = {"imports": [import_heads(item) for item in spec.get("imports", [])]}
    if "export" in spec:
        result["export"] = export_heads(spec["export"])
    with open(out_path, "w", encoding="utf-8") as stream:
        json.dump(result, stream)


main()

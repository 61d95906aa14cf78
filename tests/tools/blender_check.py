# Imports a .glb or .fbx into an empty Blender scene and prints one JSON line: the armatures, their
# bone counts, the animation's frame range, every bone's head at rest (the armature's rest
# pose, which Blender's FBX importer builds from the file's bind pose) and, at the frames
# listed after the file, every bone's head in world space (Blender's: metres, Z up). Run headless:
#   blender -b --factory-startup --python blender_check.py -- FILE.glb|FILE.fbx [FRAME ...]
# Debian 12's Blender 3.4 add-ons predate Python 3.11 and NumPy 1.24; two shims let the
# glTF importer run there (the test applies them, not mtk).
import builtins
import json
import sys
import warnings

import numpy

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    if not isinstance(getattr(numpy, "bool", None), type):
        numpy.bool = numpy.bool_
_open = builtins.open


def _open_without_U(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", "") if isinstance(mode, str) else mode, *args, **kwargs)


builtins.open = _open_without_U

import bpy  # noqa: E402

arguments = sys.argv[sys.argv.index("--") + 1:]
path = arguments[0]
sampled_frames = [int(f) for f in arguments[1:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
if path.lower().endswith(".fbx"):
    bpy.ops.import_scene.fbx(filepath=path)
else:
    bpy.ops.import_scene.gltf(filepath=path)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
actions = [a for a in bpy.data.actions]
ranges = [list(a.frame_range) for a in actions]
heads = {}
rest_heads = {}
if armatures:
    for bone in armatures[0].data.bones:
        rest_heads[bone.name] = list(armatures[0].matrix_world @ bone.head_local)
if armatures and sampled_frames:
    armature = armatures[0]
    start = int(round(ranges[0][0])) if ranges else 0
    for frame in sampled_frames:
        bpy.context.scene.frame_set(start + frame)
        for bone in armature.pose.bones:
            heads.setdefault(bone.name, []).append(list(armature.matrix_world @ bone.head))
print("MTK_BLENDER " + json.dumps({
    "armatures": len(armatures),
    "bones": [len(a.data.bones) for a in armatures],
    "meshes": len([o for o in bpy.data.objects if o.type == "MESH"]),
    "actions": len(actions),
    "frame_ranges": ranges,
    "fps": bpy.context.scene.render.fps / bpy.context.scene.render.fps_base,
    "heads": heads,
    "rest_heads": rest_heads,
}))

# Imports a .bvh (scale 0.01, the scene's rate and range set from it) or a .gltf into an
# empty Blender scene and exports it as FBX with baked keys, simplified by SIMPLIFY
# (Blender's bake_anim_simplify_factor: 0 keeps a key per frame, 1 is Blender's default):
#   blender -b --factory-startup --python blender_export_fbx.py -- SOURCE OUT.fbx SIMPLIFY
# Blender 3.4's add-ons predate Python 3.11 ('rU' file modes) and NumPy 1.24 (numpy.bool):
# two shims, applied here and not by mtk.
import builtins
import sys

import numpy

if not isinstance(getattr(numpy, "bool", None), type):
    numpy.bool = numpy.bool_
_open = builtins.open
builtins.open = lambda f, m="r", *a, **k: _open(f, m.replace("U", "") if isinstance(m, str) else m, *a, **k)

import bpy  # noqa: E402

source, out, simplify = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
if source.lower().endswith(".bvh"):
    bpy.ops.import_anim.bvh(filepath=source, global_scale=0.01, update_scene_fps=True, update_scene_duration=True)
else:
    bpy.ops.import_scene.gltf(filepath=source)
bpy.ops.export_scene.fbx(filepath=out, bake_anim=True, bake_anim_simplify_factor=float(simplify))

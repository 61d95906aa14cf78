#!/usr/bin/env bash
# mtk's FBX reader against Assimp's on the same files (`mtk bench import`: medians of
# --repeat runs, interleaved, peak resident growth): CMU 02_01 (344 frames) and 14_19
# (2,139 frames) from ../shared/data as Blender 3.4 exports them (baked keys; with and
# without its default key reduction), and as mtk's own writer does.
#   bench/fbx_import.sh [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
repeat="${1:-7}"
shared="${MTK_SHARED_DATA:-../shared/data}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat >"$work/export.py" <<'PY'
import builtins, sys
_open = builtins.open
builtins.open = lambda f, m="r", *a, **k: _open(f, m.replace("U", "") if isinstance(m, str) else m, *a, **k)
import bpy
src, dst, simplify = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=src, global_scale=0.01, update_scene_fps=True, update_scene_duration=True)
bpy.ops.export_scene.fbx(filepath=dst, bake_anim=True, bake_anim_simplify_factor=float(simplify))
PY
for trial in 02/02_01 14/14_19; do
  bvh="$shared/cmu-bvh/cgspeed-daz/$trial.bvh"
  stem="$(basename "$trial")"
  [ -f "$bvh" ] || { echo "skipped $stem: $bvh is not there" >&2; continue; }
  if command -v blender >/dev/null; then
    blender -b --factory-startup --python "$work/export.py" -- "$bvh" "$work/${stem}_blender_baked.fbx" 0 >/dev/null 2>&1
    blender -b --factory-startup --python "$work/export.py" -- "$bvh" "$work/${stem}_blender_reduced.fbx" 1 >/dev/null 2>&1
  fi
  build/bin/mtk -q convert "$bvh" "$work/${stem}_mtk.fbx"
done
for f in "$work"/*.fbx; do
  build/bin/mtk bench import "$f" --repeat "$repeat"
done

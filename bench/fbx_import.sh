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
for trial in 02/02_01 14/14_19; do
  bvh="$shared/cmu-bvh/cgspeed-daz/$trial.bvh"
  stem="$(basename "$trial")"
  [ -f "$bvh" ] || { echo "skipped $stem: $bvh is not there" >&2; continue; }
  if command -v blender >/dev/null; then
    blender -b --factory-startup --python tests/tools/blender_export_fbx.py -- "$bvh" "$work/${stem}_blender_baked.fbx" 0 >/dev/null 2>&1
    blender -b --factory-startup --python tests/tools/blender_export_fbx.py -- "$bvh" "$work/${stem}_blender_reduced.fbx" 1 >/dev/null 2>&1
  fi
  build/bin/mtk -q convert "$bvh" "$work/${stem}_mtk.fbx"
done
for f in "$work"/*.fbx; do
  build/bin/mtk bench import "$f" --repeat "$repeat"
done

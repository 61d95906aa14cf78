#!/usr/bin/env bash
# How fast mtk view pages of 10-minute clips at 120 fps (72,000 frames) open and play in
# headless chromium, in real time: CMU 01_01 (31 joints) repeated to 72,000 frames, and a
# 10-minute VRNN generation resampled to 120 fps (19 joints, no repeats for deflate to find).
# Prints the glb and page sizes and one JSON line per page from bench/view_open.mjs.
#   bench/view_long_clip.sh [RUNS]      (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-3}"
MTK_DEPS_EXTRA="chromium" scripts/install-deps.sh
scripts/build.sh >/dev/null
mtk="build/bin/mtk -q"
work=build/bench/view
rm -rf "$work" && mkdir -p "$work"

$mtk convert examples/data/01_01.amc "$work/01_01.bvh"
# The motion lines again and again up to 72,000 frames (the root jumps back at each repeat).
awk 'motion { lines[n++] = $0; next } /^Frames:/ { print "Frames: 72000"; next } { print } /^Frame Time/ { motion = 1 }
     END { for (i = 0; i < 72000; ++i) print lines[i % n] }' "$work/01_01.bvh" >"$work/cmu_10min.bvh"
$mtk synth vrnn --frames 18000 --seed 3 -o "$work/vrnn_30fps.bvh"
$mtk convert "$work/vrnn_30fps.bvh" "$work/vrnn_10min.bvh" --filter resample:fps=120

for clip in cmu_10min vrnn_10min; do
  $mtk convert "$work/$clip.bvh" "$work/$clip.glb"
  $mtk view "$work/$clip.bvh" -o "$work/$clip.html"
  echo "$clip: $(stat -c %s "$work/$clip.glb") bytes of glb, $(stat -c %s "$work/$clip.html") bytes of page"
done
node bench/view_open.mjs "$work/cmu_10min.html" "$work/vrnn_10min.html" --runs "$runs"

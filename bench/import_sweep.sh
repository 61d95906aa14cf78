#!/usr/bin/env bash
# Import speed across file sizes, 100 KB to 400 MB, for BVH and AMC: CMU 01_01's motion
# (the MotionBuilder BVH from ../shared/data when present, else examples/data/01_01.amc
# converted; the AMC from examples/data) cut or repeated to each size. For each file,
# `mtk bench import` (mtk against Assimp and a bare from_chars scan of the same bytes, in the
# same run, interleaved; peak memory), then the whole `mtk info --timings` process, cold.
# Prints a Markdown table; raw JSON lines go to build/bench/import_sweep.jsonl.
#   bench/import_sweep.sh [SIZES_MB]     (default "0.1 1 10 41 100 400")
set -euo pipefail
cd "$(dirname "$0")/.."
sizes="${1:-0.1 1 10 41 100 400}"
scripts/build.sh >/dev/null
mtk="build/bin/mtk -q"
work=build/bench/sweep
rm -rf "$work" && mkdir -p "$work"
out=build/bench/import_sweep.jsonl
: >"$out"

bvh_source=../shared/data/cmu-bvh/cgspeed-motionbuilder/01/01_01.bvh
if [ ! -f "$bvh_source" ]; then
  bvh_source="$work/01_01.bvh"
  $mtk convert examples/data/01_01.amc "$bvh_source"
fi
cp examples/data/01.asf "$work/01.asf"

for size in $sizes; do
  bytes=$(awk -v s="$size" 'BEGIN { printf "%d", s * 1000000 }')
  # BVH: the header, then motion rows (again and again) until the file has `bytes`.
  awk -v want="$bytes" 'motion { rows[n++] = $0; next } { head = head $0 "\n" } /^Frame Time/ { motion = 1 }
    END { size = length(head); for (i = 0; size < want; ++i) { size += length(rows[i % n]) + 1 }; frames = i
          sub(/Frames:[^\n]*/, "Frames: " frames, head); printf "%s", head
          for (i = 0; i < frames; ++i) print rows[i % n] }' "$bvh_source" >"$work/01_01_${size}MB.bvh"
  # AMC: the header, then frames (renumbered) until the file has `bytes`.
  awk -v want="$bytes" '/^[0-9]+[ \t\r]*$/ { frame = n++; body[frame] = ""; next }
    n == 0 { head = head $0 "\n"; next } { body[frame] = body[frame] $0 "\n" }
    END { size = length(head); printf "%s", head
          for (i = 0; size < want; ++i) { text = (i + 1) "\n" body[i % n]; size += length(text); printf "%s", text } }' \
    examples/data/01_01.amc >"$work/01_01_${size}MB.amc"
done

for size in $sizes; do
  repeat=$(awk -v s="$size" 'BEGIN { r = int(60 / (s + 2)); if (r < 3) r = 3; if (r > 51) r = 51; print r }')
  for ext in bvh amc; do
    file="$work/01_01_${size}MB.$ext"
    echo "$ext $size MB: mtk bench import --repeat $repeat" >&2
    bench=$($mtk bench import "$file" --repeat "$repeat")
    # The whole process, cold: reading, the FK of every frame for the bounds, the text.
    whole_ms=$($mtk info "$file" --timings 2>&1 >/dev/null | awk '$1 == "total" { print $2 }')
    echo "{\"format\":\"$ext\",\"size_mb\":$size,\"bench\":$bench,\"info_ms\":$whole_ms}" >>"$out"
  done
done

python3 - "$out" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("| file | size | mtk | from_chars scan | share of scan | Assimp | x Assimp | peak memory / file | `mtk info` process |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for r in rows:
    b = r["bench"]
    mb = b["bytes"] / 1e6
    assimp = b.get("assimp")
    print(f"| {r['format'].upper()} | {mb:.1f} MB | {b['mb_per_s']:.0f} MB/s | {b['from_chars_scan']['mb_per_s']:.0f} MB/s | "
          f"{b['share_of_scan_speed']:.2f} | {assimp['mb_per_s']:.0f} MB/s | {b['speedup_vs_assimp']:.1f}x | " if assimp else
          f"| {r['format'].upper()} | {mb:.1f} MB | {b['mb_per_s']:.0f} MB/s | {b['from_chars_scan']['mb_per_s']:.0f} MB/s | "
          f"{b['share_of_scan_speed']:.2f} | (no AMC reader) | - | ", end="")
    print(f"{b['peak_memory_per_file_byte']:.2f} | {r['info_ms']:.0f} ms, {mb / r['info_ms'] * 1e3:.0f} MB/s |")
print(f"\nraw: {sys.argv[1]}")
PY

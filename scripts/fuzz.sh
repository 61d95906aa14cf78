#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (build-san/, see test-sanitized.sh) and runs each for SECONDS
# (default 60) from a seed corpus of the repo's real files, the hostile shapes in
# tests/fuzz/seeds and the kept regressions, then for SECONDS/2 from an empty corpus (a
# seeded-only run once missed an Assimp over-read an empty start finds in 20 s), with the
# format's dictionary. A crash, a sanitizer report, a timeout (10 s on one input) or
# more than 2 GB of memory (or one allocation over 512 MB) fails the run; the input that did it is copied to
# tests/fuzz/regressions/<target>/ so it becomes a test. Prints one line per target.
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(bvh asf amc vrnn_model exr glb gltf scene_checks positions fbx c3d)
scripts/test-sanitized.sh --build-only >/dev/null

seeds() {  # the real files of the repo each target reads
  case "$1" in
    bvh) ls examples/data/*.bvh ;;
    asf) ls examples/data/*.asf ;;
    amc) ls examples/data/*.amc ;;
    vrnn_model) ls plugins/vrnn/models/*.vrnn ;;
    exr | glb | gltf | scene_checks) ls build-san/fuzz/seeds/*."$1" ;;
    positions) ls tests/fuzz/seeds/*.npy tests/fuzz/seeds/*.npz tests/fuzz/seeds/*.csv ;;
    fbx) ls build-san/fuzz/seeds/tiny*.fbx tests/data/fbx/*.fbx ;;
    c3d) ls tests/data/c3d/*.c3d ;;
  esac
  ls tests/fuzz/seeds/*."${1/vrnn_model/vrnn}" 2>/dev/null || true
}

# EXR and GLB seeds are exports of the repo's samples, short enough to stay whole under
# the length limit: every container and compression the exporters write.
seed_dir=build-san/fuzz/seeds
rm -rf "$seed_dir" && mkdir -p "$seed_dir"
for s in 09_06.bvh 07_01.amc; do
  stem="${s%.*}"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=24 "$seed_dir/$stem.exr"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=24 --opt pixel=half --opt compression=none "$seed_dir/${stem}_half.exr"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=24 --opt compression=piz "$seed_dir/${stem}_piz.exr"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=12 "$seed_dir/$stem.glb"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=12 --opt mesh=none "$seed_dir/${stem}_bones.glb"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=12 --opt mesh=none --opt keys=reduce --opt tolerance=0.01 "$seed_dir/${stem}_reduced.glb"
  build-san/bin/mtk -q convert examples/data/"$s" --filter trim:end=6 --opt mesh=none "$seed_dir/${stem}.gltf"
done
# scene_checks reads a format byte, then the file: mtk's own FBX (binary and ASCII) and glTF,
# and small hand-made .x, B3D, OpenGEX and COLLADA files.
build-san/bin/mtk -q convert examples/data/09_06.bvh --filter trim:end=3 --opt mesh=none "$seed_dir/tiny.fbx"
build-san/bin/mtk -q convert examples/data/09_06.bvh --filter trim:end=3 --opt mesh=none --opt format=ascii "$seed_dir/tiny_ascii.fbx"
{ printf '\000'; cat "$seed_dir/tiny.fbx"; } >"$seed_dir/fbx.scene_checks"
{ printf '\000'; head -c 16384 "$seed_dir/tiny_ascii.fbx"; } >"$seed_dir/fbx_ascii.scene_checks"
{ printf '\005'; cat "$seed_dir/09_06.gltf"; } >"$seed_dir/gltf.scene_checks"
printf '\001xof 0303txt 0032\ntemplate Frame { <3D82AB46-62DA-11cf-AB39-0020AF71E433> [...] }\n// "a comment\nFrame root { FrameTransformMatrix { 1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0;; }\n  Frame child { }\n}\n' >"$seed_dir/x.scene_checks"
printf '\001xof 0303bin 0032\001\000\005\000\000\000Frame\012\000\001\000\001\000\000\000a\012\000\013\000\013\000' >"$seed_dir/x_bin.scene_checks"
printf '\002BB3D\066\000\000\000\001\000\000\000NODE\052\000\000\000n\000%040d' 0 | tr '0' '\000' >"$seed_dir/b3d.scene_checks"
printf '\003Metric {float {1.0}} /* a */ Node $n { // x\n Node { Name {string {"a\\"}}} }\n' >"$seed_dir/ogex.scene_checks"
printf '\004<?xml version="1.0"?><!-- c --><COLLADA version="1.4.1"><node name="/>" id=\047>\047><node/><![CDATA[<x>]]></node></COLLADA>' >"$seed_dir/dae.scene_checks"

export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
# One libFuzzer run: fuzz TARGET CORPUS_DIR SECONDS LABEL. Findings fail the run and are kept.
fuzz() {
  local t="$1" corpus="$2" secs="$3" label="$4" work="build-san/fuzz/$1"
  local log="$work/log-$label.txt"
  if build-san/bin/fuzz_"$t" "$corpus" -dict=tests/fuzz/dict/"$t".dict -max_total_time="$secs" \
      -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$work/findings/" >"$log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz $t ($label): ${secs}s, $runs executions, no findings"
  else
    status=1
    echo "fuzz $t ($label): FINDING (log: $log)"
    tail -n 30 "$log" >&2
    for finding in "$work"/findings/*; do
      [ -f "$finding" ] && cp "$finding" tests/fuzz/regressions/"$t"/ && echo "  kept tests/fuzz/regressions/$t/$(basename "$finding")"
    done
  fi
}

for t in "${targets[@]}"; do
  work="build-san/fuzz/$t"
  rm -rf "$work" && mkdir -p "$work/corpus" "$work/empty" "$work/findings"
  # Inputs up to 64 KB (a model file is 100 KB): a prefix of a big real file is still a
  # good seed, and small inputs run hundreds of times faster under the sanitizers.
  max_len=65536
  [ "$t" = vrnn_model ] && max_len=262144
  for f in $(seeds "$t") tests/fuzz/regressions/"$t"/*; do
    [ "$(basename "$f")" = README.md ] || head -c "$max_len" "$f" >"$work/corpus/$(basename "$f")"
  done
  fuzz "$t" "$work/corpus" "$seconds" seeded
  fuzz "$t" "$work/empty" "$(( (seconds + 1) / 2 ))" empty
done
exit $status

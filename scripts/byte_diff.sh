#!/usr/bin/env bash
# Are mtk's outputs byte-identical to an earlier revision's? Builds BASE (a commit, in a
# git worktree under build-base/) beside the current build/, converts a sample of the
# shared corpus (every STEP-th motion file of ../shared/data, and the repo's samples) to
# every exporter's format with both, compares the files byte for byte, and compares
# `mtk info --json` of each input. Prints one line per difference and a summary; exits 1
# when anything differs. What a redesign step must keep: the same bytes out. FILEs are
# converted too.
#   scripts/byte_diff.sh BASE [STEP] [FILE...]
set -euo pipefail
cd "$(dirname "$0")/.."
base="${1:?usage: scripts/byte_diff.sh BASE [STEP]}"
step="${2:-7}"
shift $(( $# < 2 ? $# : 2 ))
root="$PWD"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

commit="$(git rev-parse --verify "$base^{commit}")"
tree="build-base/$commit"
if [ ! -x "$tree/build/bin/mtk" ]; then
  mkdir -p build-base
  [ -d "$tree" ] || git worktree add --detach -f "$tree" "$commit" >/dev/null
  cmake -S "$tree" -B "$tree/build" -DCMAKE_BUILD_TYPE=Release -DMTK_BUILD_PYTHON=OFF >/dev/null
  cmake --build "$tree/build" -j "$(nproc)" >/dev/null
fi
[ -x build/bin/mtk ] || scripts/build.sh >/dev/null
old="$root/$tree/build/bin/mtk" new="$root/build/bin/mtk"

inputs=(examples/data/*.bvh examples/data/*.amc "$@")
if [ -d ../shared/data ]; then
  mapfile -t corpus < <(find ../shared/data -type f \( -name '*.bvh' -o -name '*.amc' -o -name '*.glb' -o -name '*.gltf' \) | sort | awk -v s="$step" 'NR % s == 1')
  inputs+=("${corpus[@]}")
fi
formats=(bvh csv npz glb gltf fbx exr)
compared=0 differ=0
for input in "${inputs[@]}"; do
  stem="$(echo "$input" | tr '/.' '__')"
  for binary in old new; do
    mkdir -p "$work/$binary"
    "${!binary}" -q info "$input" --json >"$work/$binary/$stem.info" 2>/dev/null || echo "failed" >"$work/$binary/$stem.info"
    for format in "${formats[@]}"; do
      "${!binary}" -q convert "$input" "$work/$binary/$stem.$format" >/dev/null 2>&1 || echo "failed" >"$work/$binary/$stem.$format"
    done
  done
done
# Every file the old build wrote (a CSV's hierarchy beside it too) against the new one's.
for file in "$work"/old/*; do
  name="$(basename "$file")"
  compared=$((compared + 1))
  if ! cmp -s "$file" "$work/new/$name"; then
    differ=$((differ + 1))
    echo "differs: $name"
  fi
done
echo "byte_diff against $(git rev-parse --short "$commit"): $compared outputs of ${#inputs[@]} inputs compared, $differ differ"
[ "$differ" -eq 0 ]

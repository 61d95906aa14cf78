#!/usr/bin/env bash
# Installs every Debian 12 package mtk needs to build and test, skipping what is present,
# so a fresh machine needs nothing else and a warm one spends no time here.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev           # core maths
  libcli11-dev            # command line
  libgtest-dev libgmock-dev googletest  # tests
  libassimp-dev           # peer importer (benchmark baseline, cross-checks)
  nlohmann-json3-dev      # JSON (fixtures, VRNN model header)
  libcairo2-dev libgif-dev  # pictures: PNG/SVG/PDF contact sheets, GIF previews, plots
  zlib1g-dev              # CRC-32 of VRNN model files
  libtinygltf-dev         # glTF 2.0 export
  libopenexr-dev openexr  # EXR animation textures (openexr: exrheader, used by the tests)
  libdeflate-dev          # EXR ZIP chunks, deflated in parallel
  libcpp-httplib-dev      # mtk view --serve
  pybind11-dev python3-dev python3-numpy  # the Python module (import mtk)
  python3-pytest python3-tqdm             # its tests; progress bars of mtk.train
  python3-dask python3-distributed        # examples/python/corpus_job.py on a Dask cluster
  clang-format            # the pinned style (.clang-format), checked by .ci/run
)
if [ "${MTK_DEPS_EXTRA:-}" != "" ]; then
  read -r -a extra <<<"$MTK_DEPS_EXTRA"
  packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

# Node.js (the machine's, or Debian's) bundles the viewer page of mtk view with three.js
# at build time, and runs the Khronos glTF-Validator (npm) that checks glTF exports in the tests.
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

tools="$(dirname "$0")/../tests/tools"
if [ ! -d "$tools/node_modules/gltf-validator" ]; then
  echo "installing: gltf-validator (npm, tests/tools)" >&2
  npm ci --prefix "$tools" --no-audit --no-fund --loglevel=error >/dev/null
fi
viewer="$(dirname "$0")/../formats/html/viewer"
if [ ! -d "$viewer/node_modules/three" ] || [ ! -d "$viewer/node_modules/esbuild" ]; then
  echo "installing: three.js and esbuild (npm, formats/html/viewer)" >&2
  npm ci --prefix "$viewer" --no-audit --no-fund --loglevel=error >/dev/null
fi

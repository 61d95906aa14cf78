#!/usr/bin/env bash
# Builds mtk with its tests and runs the whole suite (CTest). The corpus tests use
# ../shared/data when it exists and say they skipped when it does not.
set -euo pipefail
cd "$(dirname "$0")/.."
# Chromium: the mtk view tests open its pages in a real (headless) browser. Blender: the FBX
# and glTF exports are imported by Blender 3.4 and its world positions compared with mtk's.
MTK_DEPS_EXTRA="chromium blender" scripts/build.sh -DMTK_BUILD_TESTS=ON
ctest --test-dir build --output-on-failure -j "$(nproc)"

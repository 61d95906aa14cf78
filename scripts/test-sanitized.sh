#!/usr/bin/env bash
# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer, built with
# clang in build-san/ (the same build holds the libFuzzer harnesses, see scripts/fuzz.sh).
# Any report fails the run: UBSan does not recover, ASan aborts. Assertions stay on.
#   scripts/test-sanitized.sh [--build-only]
set -euo pipefail
cd "$(dirname "$0")/.."
MTK_DEPS_EXTRA="clang libclang-common-14-dev" scripts/install-deps.sh
# -O1 with line tables: quick enough to build and run, and reports name the lines. No Python
# module: an instrumented extension cannot load into the uninstrumented interpreter.
cmake -S . -B build-san -DCMAKE_BUILD_TYPE=Sanitized -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS_SANITIZED="-O1 -gline-tables-only" \
  -DMTK_BUILD_TESTS=ON -DMTK_BUILD_FUZZERS=ON -DMTK_BUILD_EXAMPLES=OFF -DMTK_BUILD_PYTHON=OFF >/dev/null
cmake --build build-san -j "$(nproc)"
[ "${1:-}" = --build-only ] && exit 0
# detect_leaks: plugins are never unloaded by design, so their registrations stay alive.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir build-san --output-on-failure -j "$(nproc)"

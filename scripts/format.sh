#!/usr/bin/env bash
# Applies mtk's pinned style (.clang-format, clang-format 14 of Debian 12) to every C++ file
# git tracks. With --check it changes nothing and fails naming each file that differs:
# what .ci/run runs.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
if [ "${1:-}" = "--check" ]; then
  clang-format --dry-run -Werror "${files[@]}"
else
  clang-format -i "${files[@]}"
fi

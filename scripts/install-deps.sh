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
)
if [ "${MTK_DEPS_EXTRA:-}" != "" ]; then
  read -r -a extra <<<"$MTK_DEPS_EXTRA"
  packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "installing: ${missing[*]}" >&2
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null

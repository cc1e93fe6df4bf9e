#!/usr/bin/env bash
# Installs every Debian package q3light uses (libraries, test tools, the OpenArena data), then configures
# and builds in build/. Idempotent: a second run installs nothing, rebuilds only what changed, and is quiet.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config unzip time strace
  libembree-dev libglm-dev libopenimageio-dev libosmesa6-dev libtbb-dev googletest libgtest-dev
  libglfw3-dev libgl-dev libzip-dev libstb-dev openimageio-tools libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  openarena-oacmp1 openarena-data
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build build -j"$(nproc)" | { grep -vE '^\[[0-9]+/[0-9]+\]' || true; }

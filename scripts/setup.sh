#!/usr/bin/env bash
# Installs the Debian 12 packages usvs needs and builds it (Release) into build/.
# Idempotent: packages already present are skipped; `apt-get update` runs once, only when
# something is missing. Usage: scripts/setup.sh [--no-build]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libcgal-dev libassimp-dev
  libmujoco-dev libqhull-dev          # mujoco's CMake target needs qhull headers it does not pull in
  libosmesa6-dev ffmpeg libpng-dev    # off-screen rendering, video encoding, PNG output
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy
  pybind11-dev python3-dev            # the Python API (bench/python/)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} packages present"
fi

if [ "${1:-}" != "--no-build" ]; then
  cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$here/build" -j"$(nproc)"
fi

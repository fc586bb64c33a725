#!/usr/bin/env bash
# Installs the Debian packages viscell needs, then configures and builds
# Release into build/. Safe to run again: apt-get skips what is installed and
# the build is incremental.
#   scripts/setup.sh            # packages + Release build in build/
#   BUILD_DIR=b BUILD_TYPE=Debug CMAKE_ARGS="-DVISCELL_SANITIZE=ON" scripts/setup.sh
#   SKIP_APT=1 scripts/setup.sh # build only
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
BUILD_TYPE=${BUILD_TYPE:-Release}
JOBS=${JOBS:-$(nproc)}

PACKAGES=(
  build-essential cmake ninja-build pkg-config git clang-format
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev libeigen3-dev
  libembree-dev libopenexr-dev libimath-dev libtet1.5-dev tetgen libdraco-dev draco libopenmesh-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev libfmt-dev
  libpng-dev libtinygltf-dev libssl-dev zlib1g-dev libmeshoptimizer-dev libfast-float-dev gltfpack
  libopenvdb-dev libopenvdb-tools
  libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri
  python3 python3-numpy python3-matplotlib python3-scipy python3-yaml snakemake parallel chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ -z "${SKIP_APT:-}" && ${#missing[@]} -gt 0 ]]; then
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#PACKAGES[@]} Debian packages present"
fi

echo "setup: configuring $BUILD_TYPE build in $BUILD_DIR/"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" ${CMAKE_ARGS:-}
echo "setup: building with $JOBS jobs"
cmake --build "$BUILD_DIR" -j "$JOBS"
echo "setup: done; the binary is $BUILD_DIR/viscell"

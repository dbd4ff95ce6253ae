#!/usr/bin/env bash
# Installs the Debian packages metrobot needs (only the missing ones: a
# second run changes nothing), then configures and builds into build/.
# Usage: scripts/setup.sh            (as root on Debian 12)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake ninja-build g++ pkg-config ccache clang-format
  libeigen3-dev libceres-dev liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev libfcl-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libssl-dev
  libopen3d-dev libfftw3-dev libsndfile1-dev libopenmpi-dev openmpi-bin
  portaudio19-dev libasound2-dev jackd2 libjack-jackd2-dev
  python3 python3-numpy python3-scipy python3-yaml python3-open3d python3-opencv
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
  chromium fonts-dejavu-core
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y --no-install-recommends "${missing[@]}"
fi

BUILD_TYPE=${BUILD_TYPE:-Release}
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE"
fi
cmake --build build -j "$(nproc)"
# The metrobot Python module into Debian's /usr/bin/python3 (import metrobot).
if grep -q metrobot_python build/build.ninja; then  # unless -DMETROBOT_BUILD_PYTHON=OFF
  cmake --install build --component python > /dev/null
fi

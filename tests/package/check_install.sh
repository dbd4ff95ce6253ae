#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds examples/consumer
# against it with find_package(metrobot ...), and checks its answer (49).
#   check_install.sh SRC BUILD components: COMPONENTS core robot calibration,
#       with Open3D and OMPL made unfindable (a package that
#       asked for them fails to configure; checked with COMPONENTS scan)
#   check_install.sh SRC BUILD all: find_package(metrobot), metrobot::metrobot
set -euo pipefail
src=$1; build=$2; mode=${3:-all}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > /dev/null
# The heavy, optional stacks must not be needed by core/robot/calibration;
# OpenSSL is (core's SHA-256 of journals and files, libssl-dev).
without=(-DCMAKE_DISABLE_FIND_PACKAGE_Open3D=TRUE -DCMAKE_DISABLE_FIND_PACKAGE_ompl=TRUE)
configure() {  # configure DIR ARGS...
  local dir=$1; shift
  cmake -S "$src/examples/consumer" -B "$dir" -G Ninja -DCMAKE_PREFIX_PATH="$tmp/prefix" "$@" > "$dir.log" 2>&1
}
case $mode in
  components)
    if configure "$tmp/scan" -DMETROBOT_COMPONENTS=scan "${without[@]}"; then
      echo "COMPONENTS scan configured without Open3D: the disabled packages are not checked"; exit 1
    fi
    grep -q Open3D "$tmp/scan.log" || { echo "COMPONENTS scan failed, but not for Open3D:"; cat "$tmp/scan.log"; exit 1; }
    configure "$tmp/consumer" -DMETROBOT_COMPONENTS="core;robot;calibration" "${without[@]}" \
      || { cat "$tmp/consumer.log"; exit 1; } ;;
  all)
    configure "$tmp/consumer" -DMETROBOT_COMPONENTS= || { cat "$tmp/consumer.log"; exit 1; } ;;
  *) echo "unknown mode $mode"; exit 2 ;;
esac
cmake --build "$tmp/consumer" > /dev/null
n=$("$tmp/consumer/consumer" "$tmp/prefix/share/metrobot/robots/panda.urdf" panda_link8 \
    "$tmp/prefix/share/metrobot/tools/markers7.yaml")
echo "installed package ($mode): consumer reports $n parameters"
[ "$n" = "49" ]

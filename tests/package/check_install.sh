#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds examples/consumer
# against it with find_package(metrobot), and checks its answer (49).
set -euo pipefail
src=$1; build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > /dev/null
cmake -S "$src/examples/consumer" -B "$tmp/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$tmp/prefix" > /dev/null
cmake --build "$tmp/consumer" > /dev/null
n=$("$tmp/consumer/consumer" "$tmp/prefix/share/metrobot/robots/panda.urdf" panda_link8 \
    "$tmp/prefix/share/metrobot/tools/markers7.yaml")
echo "installed package: consumer reports $n parameters"
[ "$n" = "49" ]

#!/usr/bin/env bash
# The main job on the embedded simulated default: installs what is missing,
# builds, then runs the whole chain that exists so far (calibrate the arm;
# the scan and acoustics) and writes out/run/report.html.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
./build/metrobot run --output out/run "$@"

#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (CTest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Extra arguments go to ctest: `-L unit` runs the modules' own tests (about
# two minutes on two cores), `-L slow` the nineteen slow ones, `-L e2e` the CLI, jobs
# and package tests.
ctest --test-dir build --output-on-failure -j 2 --timeout 900 "$@"

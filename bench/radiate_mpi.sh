#!/usr/bin/env bash
# A 32-frequency `acoustic radiate` sweep (rigid sphere of 0.1 m radius,
# 1,280 flat P0 elements, dense LU; a plane wave at 200 Hz to 6.4 kHz) on one process
# and on two MPI ranks (mpirun on this machine): the time ratio, and the two
# CSVs compared byte for byte (the same --threads 1 per process: above
# 6,000 elements the H-matrix products' sums follow the thread count). One process with two
# threads is timed as well, the fair single-machine peer of two ranks of one
# thread. Across nodes: `mpirun --hostfile HOSTS -np K metrobot acoustic
# radiate ...` with the mesh, targets and output folder on a shared path
# (rank 0 alone writes); each rank holds its own operator, so memory per node
# is that of one frequency, and a sweep scales with the number of ranks until
# there are fewer frequencies than ranks.
#
#   bash bench/radiate_mpi.sh [BINARY=build/metrobot] [RANKS=2]
set -euo pipefail
BIN=${1:-build/metrobot}
RANKS=${2:-2}
[ -x "$BIN" ] || { echo "no binary at $BIN (build first)" >&2; exit 2; }
command -v mpirun > /dev/null || { echo "no mpirun (apt-get install openmpi-bin)" >&2; exit 2; }
WORK=$(mktemp -d /tmp/metrobot-radiate-mpi-XXXXXX)
trap 'rm -rf "$WORK"' EXIT
export OMP_WAIT_POLICY=PASSIVE
"$BIN" --quiet acoustic mesh sphere --diameter 0.2 --resolution 0.015 --output "$WORK/sphere.ply" > /dev/null
/usr/bin/python3 -c "
import math
print('x,y,z')
for i in range(60):
    t = 2 * math.pi * i / 60
    print(f'{0.3 * math.cos(t):.6f},{0.05 * math.sin(2 * t):.6f},{0.3 * math.sin(t):.6f}')" > "$WORK/targets.csv"
ARGS=(--quiet acoustic radiate --mesh "$WORK/sphere.ply" --incident planewave:0,0,1 --frequencies 200:200:6400
      --targets "$WORK/targets.csv")
timed() { local t0 t1; t0=$(date +%s.%N); "$@" > /dev/null; t1=$(date +%s.%N); /usr/bin/python3 -c "print(f'{$t1 - $t0:.1f}')"; }
one=$(timed "$BIN" "${ARGS[@]}" --threads 1 --output "$WORK/one.csv")
two=$(timed "$BIN" "${ARGS[@]}" --threads 2 --output "$WORK/two_threads.csv")
mpi=$(timed mpirun --allow-run-as-root --oversubscribe -np "$RANKS" --mca btl self,vader --mca btl_vader_single_copy_mechanism none "$BIN" "${ARGS[@]}" \
      --threads 1 --output "$WORK/mpi.csv")
elements=$(/usr/bin/python3 -c "import json; print(json.load(open('$WORK/one.json'))['elements'])")
echo "32 frequencies, $elements elements, $(nproc) cores"
echo "one process, 1 thread:   ${one} s"
echo "one process, 2 threads:  ${two} s"
echo "$RANKS ranks, 1 thread each: ${mpi} s"
/usr/bin/python3 -c "print(f'time ratio {$RANKS} ranks / one process (1 thread): {$mpi / $one:.2f}; / one process (2 threads): {$mpi / $two:.2f}')"
if cmp -s "$WORK/one.csv" "$WORK/mpi.csv"; then
  echo "CSV: identical byte for byte ($(wc -l < "$WORK/one.csv") lines)"
else
  echo "FAIL: the $RANKS-rank CSV differs from the one-process CSV" >&2
  exit 1
fi

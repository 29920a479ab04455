#!/usr/bin/env bash
# Distributed baking on this machine (results: docs/BENCHMARKS.md, "Distributed baking"):
#
#   bash bench/mpi_scaling.sh MESH [RAYS] [BUDGET]     # e.g. field.obj 32 2800000
#
# The same bake as 1 process x 2 threads, 2 MPI ranks x 1 thread (bound to a core each) and
# 1 process x 1 thread, the files compared with cmp. Prints wall times, the parallel efficiency of
# the ranks against the threads, what the ranks exchanged (per refinement round and in all), the
# peak memory of each rank, and a projection to 8, 64 and 512 ranks from the measured serial and
# parallel parts (bench/mpi_projection.py says how).
set -euo pipefail
mesh=$1 rays=${2:-32} budget=${3:-2800000}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
prtbake=${PRTBAKE:-$here/../build/bin/prtbake}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
bake=("$mesh" --rays "$rays" --budget "$budget" --quiet)
/usr/bin/time -f "%e %M" -o "$out/one2.time" "$prtbake" "${bake[@]}" --threads 2 --stats "$out/one2.json" -o "$out/one2.prts"
# Each rank's wall time and peak memory, in a file named by its rank.
mpirun --allow-run-as-root --bind-to core -np 2 sh -c '/usr/bin/time -f "%e %M" -o "$0.$OMPI_COMM_WORLD_RANK.time" "$@"' \
  "$out/two1" "$prtbake" "${bake[@]}" --threads 1 --stats "$out/two1.json" -o "$out/two1.prts"
cmp "$out/one2.prts" "$out/two1.prts"
echo "2 ranks wrote the same bytes as 1 process"
/usr/bin/time -f "%e %M" -o "$out/one1.time" "$prtbake" "${bake[@]}" --threads 1 --stats "$out/one1.json" -o "$out/one1.prts"
python3 "$here/mpi_projection.py" "$out"

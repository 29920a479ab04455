#!/usr/bin/env bash
# Distributed baking (prtbake under mpirun): run as `mpi_test.sh CASE PRTBAKE DATA_DIR`. Every
# distributed bake must be byte-identical (cmp) to the single-process bake of the same input, for
# 2 and 3 ranks; failures end every rank with one message; a killed rank ends the job without a
# file under the final name and without a hang.
set -euo pipefail
case_name=$1 prtbake=$2 data=$3
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
cd "$d"
# One thread per rank: the ranks share this machine's cores.
mpi() {
  local n=$1
  shift
  timeout 300 mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$n" "$prtbake" --threads 1 "$@"
}

# same_bytes ARGS...: the bake on 1 process (2 threads), then on 2 and 3 ranks, compared byte for byte.
same_bytes() {
  "$prtbake" --quiet --threads 2 "$@" -o one.prts
  for n in 2 3; do
    mpi "$n" --quiet "$@" -o "ranks$n.prts"
    cmp one.prts "ranks$n.prts" || { echo "$n ranks wrote other bytes than one process: $*" >&2; exit 1; }
  done
}

case $case_name in
box_refined)
  same_bytes builtin:box-on-plane --rays 48 --budget 3000
  ;;
bunny)
  same_bytes "$data/bunny.obj" --ground --rays 32 --budget 8000
  ;;
texels)  # the lightmap's texels traced across ranks, with a bounce and the measurement
  same_bytes builtin:room --rays 32 --texels 96 --bounces 1 --measure 2000
  ;;
target_error)  # the pilot, the plan and the independent measurement agree on every rank
  same_bytes builtin:box-on-plane --target-error 3%
  ;;
glossy)  # the transfer matrices traced in blocks, compressed and encoded on every rank: the same file
  same_bytes builtin:sphere-on-plane --rays 32 --budget 3000 --cluster-vertices 500 --brdf ggx:0.5
  # With bounces: the light bounced onto them gathered in blocks too, and measured.
  same_bytes builtin:room --rays 32 --budget 1500 --cluster-vertices 500 --brdf phong:8 --bounces 1 --measure 500
  ;;
clusters_bounces_measure)  # many clusters, both bounce paths, the measurement (in the file's STAT)
  same_bytes builtin:sphere-on-plane --rays 32 --budget 6000 --cluster-vertices 500 --bounces 1 --measure 3000
  same_bytes builtin:room --rays 32 --budget 1500 --bounces 2 --refine-on total --albedo 0.7,0.4,0.3
  ;;
stats_agree)  # the --stats of a distributed bake: the same rays and errors, and what was exchanged
  "$prtbake" --quiet --rays 32 --budget 2000 --measure 1000 --stats one.json -o one.prts
  mpi 2 --quiet --rays 32 --budget 2000 --measure 1000 --stats two.json -o two.prts
  /usr/bin/python3 - one.json two.json <<'PY'
import json, sys
one, two = (json.load(open(p)) for p in sys.argv[1:])
assert one["rays_cast"] == two["rays_cast"], (one["rays_cast"], two["rays_cast"])
assert one["error"] == two["error"]
assert two["processes"] == 2 and two["exchanges"]["bytes_received"] > 0, two
assert two["exchanges"]["count"] >= two["rounds"], two
assert one["processes"] == 1 and "exchanges" not in one
PY
  ;;
bad_input)  # every rank fails the same way: exit 2, one message
  expect_exit 2 mpi 3 "$d/missing.obj"
  says "missing.obj"
  test "$(grep -c 'prtbake: error' err.txt)" -eq 1 || { cat err.txt >&2; exit 1; }
  ;;
batch_refused)  # a batch is one process's work: refused on every rank with one message
  expect_exit 2 mpi 2 builtin:box-on-plane builtin:sphere --out-dir out
  says "--out-dir"
  test "$(grep -c 'prtbake: error' err.txt)" -eq 1 || { cat err.txt >&2; exit 1; }
  ;;
one_rank_fails)  # only the first rank writes, and it cannot: every rank ends with its message
  expect_exit 2 mpi 2 --rays 32 -o "$d/no/such/dir/out.prts"
  says "no/such/dir"
  test "$(grep -c 'prtbake: error' err.txt)" -eq 1 || { cat err.txt >&2; exit 1; }
  ;;
killed_rank)  # rank 1 killed mid-bake: the job ends non-zero, promptly, with no out.prts
  mpi 2 --quiet "$data/bunny.obj" --ground --rays 512 --budget 60000 -o out.prts 2>err.txt &
  job=$!
  rank1=""
  for _ in $(seq 100); do
    for p in $(pgrep -f "$prtbake" || true); do
      if { tr '\0' '\n' <"/proc/$p/environ"; } 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then rank1=$p; fi
    done
    [ -n "$rank1" ] && break
    sleep 0.1
  done
  [ -n "$rank1" ] || { echo "rank 1 never started" >&2; exit 1; }
  sleep 2
  kill -9 "$rank1"
  set +e
  wait "$job"
  code=$?
  set -e
  [ "$code" -ne 0 ] || { echo "the job exited 0 after a rank was killed" >&2; exit 1; }
  [ "$code" -ne 124 ] || { echo "the job hung after a rank was killed" >&2; exit 1; }
  [ ! -e out.prts ] || { echo "out.prts exists after a failed job" >&2; exit 1; }
  ! ls out.prts.tmp* >/dev/null 2>&1 || { echo "a temporary was left behind" >&2; ls -la >&2; exit 1; }
  ;;
*)
  echo "unknown case $case_name" >&2
  exit 2
  ;;
esac

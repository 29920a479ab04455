#!/usr/bin/env bash
# The fit's ray share at equal CPU: point values against least squares tracing every sample and
# least squares under --lsq-rays (its samples traced where interpolating the point values fails),
# each at a few budgets, on one thread under studio.exr. CPU is user + sys, the least of REPEATS
# runs; RMSE is the interpolated picture's against the per-pixel ray-traced reference at 320x240
# (`prts render --view error`), relative to its peak. Prints one row per bake.
#
#   bash bench/experiments/fit_share.sh [REPEATS]   (default 3)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/bin"
data="$root/tests/data"
repeats=${1:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# name, input, budget, camera, extra flags
scenes=("bunny $data/bunny.obj 10000 10,9,17,0,3.2,0,0,1,0,38 --ground" "room builtin:room 4000 auto -"
  "box builtin:box-on-plane 3000 auto -")
echo "scene values lsq_rays triangles cpu_s rmse_percent fit_rays_share"
for spec in "${scenes[@]}"; do
  read -r name input budget camera extra <<<"$spec"
  flags=(--env "$data/studio.exr" --threads 1 --quiet)
  [ "$extra" != - ] && flags+=("$extra")
  configs=()
  for f in 1 1.25 1.5 2; do configs+=("point 0 $f"); done
  for f in 1 1.25 1.5; do configs+=("least-squares 0.1 $f"); done
  configs+=("least-squares 0.25 1" "least-squares 0 1")
  for c in "${configs[@]}"; do
    read -r values share factor <<<"$c"
    b=$(/usr/bin/python3 -c "print(round($budget * $factor))")
    best=
    for ((r = 0; r < repeats; ++r)); do
      /usr/bin/time -f "%U %S" -o "$out/time" "$bin/prtbake" "$input" "${flags[@]}" --budget "$b" \
        --vertex-values "$values" --lsq-rays "$share" -o "$out/a.prts" --stats "$out/a.json"
      cpu=$(awk '{print $1 + $2}' "$out/time")
      best=$(/usr/bin/python3 -c "print(min(float('$cpu'), float('${best:-inf}')))")
    done
    rmse=$("$bin/prts" render "$out/a.prts" --env "$data/studio.exr" --view error --size 320x240 --camera "$camera" \
      --json --quiet -o "$out/e.png" | /usr/bin/python3 -c 'import json,sys; print(100 * json.load(sys.stdin)["error"]["rmse"])')
    /usr/bin/python3 - "$out/a.json" "$name" "$values" "$share" "$best" "$rmse" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
fit = j.get("least_squares", {}).get("rays_cast", 0)
print(sys.argv[2], sys.argv[3], sys.argv[4], j["triangles"], sys.argv[5], "%.3f" % float(sys.argv[6]),
      "%.3f" % (fit / max(1, j["rays_cast"])))
PY
  done
done

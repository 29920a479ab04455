#!/usr/bin/env bash
# The paper's comparison, reproduced: uniform subdivision against the four error estimators at
# several triangle budgets, on the box on a plane, the sphere on a plane and the bunny on a plane.
# Writes build/experiment/*.json, docs/RESULTS.md, docs/figures/error_vs_*.png and wireframes.
#
#   bash bench/experiments/refinement_experiment.sh [RAYS] [SAMPLES]     (defaults 512 rays, 20000 samples)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
rays=${1:-512}
samples=${2:-20000}
bin="$root/build/bin/prtbake"
[ -x "$bin" ] || { echo "build first: bash tools/test.sh" >&2; exit 1; }
bunny="$root/tests/data/bunny.obj"
out="$root/build/experiment"
figures="$root/docs/figures"
mkdir -p "$out" "$figures"
methods=(uniform relative absolute curvature sampled)

run() {  # scene-name input budget method [extra flags]
  local name=$1 input=$2 budget=$3 method=$4
  shift 4
  local flags=(--estimator sampled)
  [ "$method" = uniform ] && flags+=(--uniform) || flags=(--estimator "$method")
  "$bin" "$input" "$@" --rays "$rays" --budget "$budget" "${flags[@]}" --measure "$samples" --quiet \
    --stats "$out/$name-$budget-$method.json" -o "$out/$name-$budget-$method.prts"
  echo "$name $budget $method" >&2
}

for budget in 1000 3000 10000 30000; do
  for m in "${methods[@]}"; do
    run box builtin:box-on-plane "$budget" "$m"
    run sphere builtin:sphere-on-plane "$budget" "$m"
  done
done
if [ -f "$bunny" ]; then
  for budget in 10000 30000; do
    for m in "${methods[@]}"; do run bunny "$bunny" "$budget" "$m" --ground; done
  done
fi

# Wireframes at the paper's size (~3k triangles): uniform against the default estimator.
for m in uniform curvature sampled; do
  flags=(--estimator "$m")
  [ "$m" = uniform ] && flags=(--uniform)
  "$bin" builtin:box-on-plane --rays "$rays" --budget 3000 "${flags[@]}" --quiet --wireframe \
    --render "$figures/box-3000-$m.png" -o "$out/box-3000-$m.prts"
  [ -f "$bunny" ] && "$bin" "$bunny" --ground --rays "$rays" --budget 10000 "${flags[@]}" --quiet --wireframe \
    --render "$figures/bunny-10000-$m.png" -o "$out/bunny-10000-$m.prts"
done
/usr/bin/python3 "$root/bench/experiments/summarise_experiment.py" "$out" "$root/docs" "$rays" "$samples"

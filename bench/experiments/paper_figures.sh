#!/usr/bin/env bash
# The paper's figure, reproducible: the box on a plane and the bunny on a plane, baked uniform and
# adaptive at the same triangle count, rendered under two real environment maps against the
# ray-traced reference, with error heat maps and wireframes. Writes docs/figures/paper-*.png and
# docs/FIGURES.md (the RMSE table with the commands). About a minute on 2 cores.
#
#   bash bench/experiments/paper_figures.sh [RAYS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/bin"
[ -x "$bin/prts" ] || { echo "build first: bash tools/test.sh" >&2; exit 1; }
data="$root/tests/data"
rays=${1:-1024}
size=640x480
figures="$root/docs/figures"
work="$root/build/paper"
mkdir -p "$figures" "$work"
envs=(studio forest)
# name, input, triangle budget, camera (auto frames the whole scene; the bunny's plane is large).
scenes=("box builtin:box-on-plane 3000 auto" "bunny $data/bunny.obj 10000 10,9,17,0,3.2,0,0,1,0,38")

table="$work/table.md"
: >"$table"
for spec in "${scenes[@]}"; do
  read -r name input budget camera <<<"$spec"
  extra=()
  [ "$name" = bunny ] && extra=(--ground)
  for method in uniform adaptive; do
    flags=(--estimator sampled)
    [ "$method" = uniform ] && flags=(--uniform)
    "$bin/prtbake" "$input" "${extra[@]}" --rays "$rays" --budget "$budget" "${flags[@]}" --quiet \
      -o "$work/$name-$method.prts"
    "$bin/prts" render "$work/$name-$method.prts" --env sky --wireframe --size "$size" --camera "$camera" --quiet \
      -o "$figures/paper-$name-$method-wireframe.png"
  done
  for env in "${envs[@]}"; do
    echo "$name under $env" >&2
    "$bin/prts" compare "$work/$name-uniform.prts" "$work/$name-adaptive.prts" --env "$data/$env.exr" \
      --size "$size" --camera "$camera" --heatmaps --json --quiet -o "$figures/paper-$name-$env.png" >"$work/$name-$env.json"
    echo "$name $env $budget $work/$name-$env.json" >>"$table"
  done
done

{
  echo "# The paper's figure: uniform against adaptive at the same triangle count"
  echo
  echo "Made by \`bash bench/experiments/paper_figures.sh $rays\` ($(date -u +%Y-%m-%d), $(nproc) cores): $rays rays per vertex,"
  echo "the sampled estimator, contact-robust origins and least-squares vertex values (the defaults), ${size} pixels,"
  echo "the reference traced per pixel with each bake's own direction set."
  echo "RMSE and max are of |interpolated - reference| (RGB) per pixel, relative to the reference's peak."
  echo
  echo "| scene | environment | triangles | uniform RMSE | adaptive RMSE | adaptive / uniform | uniform max | adaptive max |"
  echo "|---|---|---|---|---|---|---|---|"
  while read -r name env budget json; do
    /usr/bin/python3 - "$json" "$name" "$env" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
a, b = r["a"], r["b"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {a['triangles']} / {b['triangles']} | {a['error']['rmse']:.2%} | "
      f"{b['error']['rmse']:.2%} | {b['error']['rmse'] / a['error']['rmse']:.2f} | {a['error']['max']:.1%} | "
      f"{b['error']['max']:.1%} |")
PY
  done <"$table"
  echo
  for spec in "${scenes[@]}"; do
    read -r name _ budget _ <<<"$spec"
    echo "## $name, $budget triangles"
    echo
    echo "| uniform | adaptive |"
    echo "|---|---|"
    echo "| ![uniform wireframe](figures/paper-$name-uniform-wireframe.png) | ![adaptive wireframe](figures/paper-$name-adaptive-wireframe.png) |"
    echo
    for env in "${envs[@]}"; do
      echo "Under \`$env.exr\`: uniform | adaptive | reference, and the error heat maps."
      echo
      echo "![$name under $env](figures/paper-$name-$env.png)"
      echo
    done
  done
} >"$root/docs/FIGURES.md"
echo "wrote $root/docs/FIGURES.md and $figures/paper-*.png" >&2

#!/usr/bin/env bash
# The main job: bake the built-in demo scene (a box on a plane, the paper's scene) under the
# built-in sky, refine it adaptively to 3000 triangles, and write two pictures of it: the shaded
# bake and the same with the refined mesh's edges drawn over it. The bake itself goes to
# build/demo/box-on-plane.prts, which `prts verify` checks.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$root/tools/deps.sh"
out="$root/build/demo"
mkdir -p "$out"
bake=("$root/build/bin/prtbake" builtin:box-on-plane --env sky --budget 3000 "$@")
"${bake[@]}" --render "$out/box-on-plane.png" --stats "$out/box-on-plane.json" -o "$out/box-on-plane.prts"
"${bake[@]}" --quiet --wireframe --render "$out/box-on-plane-wireframe.png" -o "$out/box-on-plane.prts"
"$root/build/bin/prts" verify "$out/box-on-plane.prts"
echo "pictures: $out/box-on-plane.png $out/box-on-plane-wireframe.png; bake: $out/box-on-plane.prts"

#!/usr/bin/env bash
# The main job: bake the built-in demo scene (a box on a plane, the paper's scene) under the
# built-in sky, refined adaptively to 3000 triangles, into build/demo/box-on-plane.prts; verify
# the file; and render two pictures from it: the shaded bake and the same with the refined mesh's
# edges drawn over it.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$root/tools/deps.sh"
out="$root/build/demo"
mkdir -p "$out"
bin="$root/build/bin"
"$bin/prtbake" builtin:box-on-plane --env sky --budget 3000 -o "$out/box-on-plane.prts" \
  --stats "$out/box-on-plane.json" "$@"
"$bin/prts" verify "$out/box-on-plane.prts"
"$bin/prts" render "$out/box-on-plane.prts" --env sky -o "$out/box-on-plane.png"
"$bin/prts" render "$out/box-on-plane.prts" --env sky --wireframe -o "$out/box-on-plane-wireframe.png"
echo "bake: $out/box-on-plane.prts; pictures: $out/box-on-plane.png $out/box-on-plane-wireframe.png"

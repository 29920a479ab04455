#!/usr/bin/env bash
# The main job: bake the built-in demo scene (a box on a plane, the paper's scene) under the
# built-in sky and write a picture of it.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
source "$root/tools/deps.sh"
out="$root/build/demo"
mkdir -p "$out"
"$root/build/bin/prtbake" builtin:box-on-plane --env sky --render "$out/box-on-plane.png" \
  --stats "$out/box-on-plane.json" "$@"
echo "picture: $out/box-on-plane.png"

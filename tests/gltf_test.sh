#!/usr/bin/env bash
# prts export -o .glb writes valid glTF 2.0: bakes a grey and an RGB scene, exports them, and
# runs the Khronos validator (npm gltf-validator, installed into BUILD/npm on first use).
set -euo pipefail
build=$1 prtbake=$2 prts=$3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$build/npm"
prefix=$(cd "$build/npm" && pwd)
if [ ! -d "$prefix/node_modules/gltf-validator" ]; then
  mkdir -p "$prefix"
  npm install --prefix "$prefix" --no-audit --no-fund --silent gltf-validator@2.0.0-dev.3.10 >/dev/null
fi
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
"$prtbake" --rays 32 --budget 1500 --cluster-vertices 300 --quiet -o "$d/grey.prts"
"$prtbake" builtin:sphere-on-plane --rays 32 --albedo 0.9,0.3,0.2 --lmax 2 --quiet -o "$d/rgb.prts"
"$prts" export "$d/grey.prts" -o "$d/grey.glb"
"$prts" export "$d/rgb.prts" -o "$d/rgb.glb" --env constant:1
GLTF_VALIDATOR_PREFIX="$prefix" node "$here/gltf_validate.mjs" "$d/grey.glb" "$d/rgb.glb"
# The custom attributes are there: 16 coefficients in 4 groups; 9 per channel in 3 groups of RGB.
grep -aq '"_T3"' "$d/grey.glb"
grep -aq '"_TB2"' "$d/rgb.glb"

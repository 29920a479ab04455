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
"$prts" export "$d/grey.prts" -o "$d/grey-q.glb" --quantize
"$prts" export "$d/rgb.prts" -o "$d/rgb-q.glb" --env constant:1 --quantize
# A texel bake: TEXCOORD_1 and the lightmap's PNG textures.
"$prtbake" builtin:box-on-plane --rays 16 --texels 64 --albedo 0.9,0.5,0.2 --quiet -o "$d/texels.prts"
"$prts" export "$d/texels.prts" -o "$d/texels.glb"
GLTF_VALIDATOR_PREFIX="$prefix" node "$here/gltf_validate.mjs" "$d/grey.glb" "$d/rgb.glb" "$d/grey-q.glb" "$d/rgb-q.glb" \
  "$d/texels.glb"
# Quantized: the extension is required, and the file is smaller.
grep -aq '"extensionsRequired":\["KHR_mesh_quantization"\]' "$d/rgb-q.glb"
test "$(stat -c %s "$d/rgb-q.glb")" -lt "$(stat -c %s "$d/rgb.glb")"
# The custom attributes are there: 16 coefficients in 4 groups; 9 per channel in 3 groups of RGB.
grep -aq '"_T3"' "$d/grey.glb"
grep -aq '"_TB2"' "$d/rgb.glb"
# Dequantized as glTF says (a normalized SHORT is q / 32767) and moved by the node's translation and
# scale, positions, normals and colours match the float export within half a quantization step.
/usr/bin/python3 - "$d/rgb.glb" "$d/rgb-q.glb" <<'PY'
import json, struct, sys
def read(path):
    data = open(path, "rb").read()
    n = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + n])
    return gltf, data[20 + n + 8:]
def attribute(gltf, bin_, name):
    acc = gltf["accessors"][gltf["meshes"][0]["primitives"][0]["attributes"][name]]
    view = gltf["bufferViews"][acc["bufferView"]]
    fmt = {5126: "f", 5122: "h", 5120: "b", 5123: "H"}[acc["componentType"]]
    size = struct.calcsize(fmt)
    stride = view.get("byteStride", 3 * size)
    scale = {5126: 1, 5122: 32767, 5120: 127, 5123: 65535}[acc["componentType"]]
    return [[struct.unpack_from("<" + fmt, bin_, view["byteOffset"] + i * stride + k * size)[0] / scale
             for k in range(3)] for i in range(acc["count"])]
f, fb = read(sys.argv[1])
q, qb = read(sys.argv[2])
node = q["nodes"][0]
t, s = node["translation"], node["scale"][0]
half_step = s / 32767 / 2 * 1.01
for a, b in zip(attribute(f, fb, "POSITION"), attribute(q, qb, "POSITION")):
    assert all(abs(a[k] - (t[k] + s * b[k])) <= half_step for k in range(3)), (a, b)
for a, b in zip(attribute(f, fb, "NORMAL"), attribute(q, qb, "NORMAL")):
    assert all(abs(a[k] - b[k]) <= 0.5 / 127 * 1.01 for k in range(3)), (a, b)
for a, b in zip(attribute(f, fb, "COLOR_0"), attribute(q, qb, "COLOR_0")):
    assert all(abs(a[k] - b[k]) <= 0.5 / 65535 * 1.01 for k in range(3)), (a, b)
PY

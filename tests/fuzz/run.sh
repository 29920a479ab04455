#!/usr/bin/env bash
# Builds the fuzzers with clang into BUILD/fuzz and runs each: the .prts reader for SECONDS
# (default 30), seeded with small baked files (as they are, and with the CRC-repair mode byte); the
# GEOM payload fuzzer (Draco behind intact framing), the mesh loaders, the EXR loader and the glTF
# loader for half as long each, seeded from tests/fuzz/*_seeds, where every input that ever failed
# is kept as a regression (libFuzzer runs its corpus first).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1 prtbake=$2 seconds=${3:-30}
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [ ! -f "$build/fuzz/CMakeCache.txt" ]; then
  CXX=clang++ cmake -S "$root/tests/fuzz" -B "$build/fuzz" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build "$build/fuzz" >/dev/null
corpus="$build/fuzz/corpus"
mkdir -p "$corpus"
seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
"$prtbake" builtin:sphere --lmax 1 --rays 16 --quiet -o "$seeds/sphere.prts" --cluster-vertices 64
"$prtbake" --lmax 2 --rays 16 --budget 400 --cluster-vertices 100 --albedo 0.9,0.4,0.2 --quiet -o "$seeds/box.prts"
# A textured bake: MATL, and texture coordinates and materials in every GEOM.
"$prtbake" "$root/tests/data/textured-boxes.glb" --keep-textures --rays 16 --budget 150 --cluster-vertices 64 --quiet \
  -o "$seeds/textured.prts"
# A glossy bake: GLOS, and CPCA clusters, weights and specular in every GEOM.
"$prtbake" builtin:box-on-plane --brdf ggx:0.5 --rays 16 --budget 300 --cluster-vertices 64 --quiet -o "$seeds/glossy.prts"
# A bounced glossy bake: GLOS version 2, full per-channel matrices.
"$prtbake" builtin:room --brdf phong:8 --bounces 1 --rays 16 --budget 300 --cluster-vertices 64 --cpca-error 0.2 --quiet \
  -o "$seeds/glossy-bounced.prts"
# A texel bake: LMAP, lightmap coordinates in every GEOM, and TILE chunks (2 x 2 tiles, two cut short).
"$prtbake" builtin:box-on-plane --texels 80 --lmax 1 --rays 16 --cluster-vertices 64 --quiet -o "$seeds/texels.prts"
# The last chunk (STAT) as deeply nested JSON, just inside the bound, and retyped as a second LGHT:
# seeds at the edge of the reader's rules, their CRCs left for the repairing mode to fix.
/usr/bin/python3 - "$seeds/box.prts" "$seeds" <<'PY'
import struct, sys
src, out = sys.argv[1], sys.argv[2]
b = bytearray(open(src, "rb").read())
last = struct.unpack_from("<I", b, 32)[0] - 1
entry = 80 + 32 * last
offset = struct.unpack_from("<Q", b, entry + 16)[0]
text = b'{"k":[' * 31 + b"0" + b"]}" * 31
nested = b[:offset + 32] + text + bytes(-len(text) % 16)
for at in (entry + 24, offset + 16):
    struct.pack_into("<Q", nested, at, len(text))
struct.pack_into("<Q", nested, 16, len(nested))
open(f"{out}/deep-stats.prts", "wb").write(nested)
for at in (entry, offset):
    b[at:at + 4] = b"LGHT"
open(f"{out}/second-light.prts", "wb").write(b)
PY
for f in "$seeds"/*.prts; do
  name=$(basename "$f" .prts)
  { printf '\x00'; cat "$f"; } >"$corpus/seed-$name-plain"
  { printf '\x01'; cat "$f"; } >"$corpus/seed-$name-repaired"
  { printf '\x21'; cat "$f"; } >"$corpus/seed-$name-sliced"
done
# -malloc_limit_mb: one allocation beyond it counts as a failure ("never a huge allocation").
"$build/fuzz/prts_reader_fuzz" "$corpus" -max_total_time="$seconds" -malloc_limit_mb=256 -rss_limit_mb=2048 \
  -timeout=10 -print_final_stats=1 -artifact_prefix="$build/fuzz/" 2>&1 | tail -n 12
run_seeded() {  # NAME SEEDS MALLOC_LIMIT_MB: a fuzzer from its committed seeds
  local dir="$build/fuzz/corpus-$1"
  mkdir -p "$dir"
  cp "$root/tests/fuzz/$2"/* "$dir/"
  # A fixed seed: the same mutations every run, so a failure here reproduces.
  "$build/fuzz/$1" "$dir" -seed=1 -max_total_time="$((seconds / 2))" -malloc_limit_mb="$3" -rss_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$build/fuzz/$1-" 2>&1 | tail -n 6
}
# The GEOM seeds' clusters hold at most 100 vertices: decoding one needs kilobytes, so more than
# 5 MB in one allocation means Draco was sized by a count the cluster table does not promise. (Not
# 4: Draco's rANS decoder builds a lookup table of up to 2^20 four-byte entries, exactly 4 MiB, for
# a stream that declares wide symbols, whatever its size; geom_seeds/oom-rans-symbol-table is one.)
mkdir -p "$build/fuzz/corpus-geom_payload_fuzz"
cp "$seeds"/*.prts "$build/fuzz/corpus-geom_payload_fuzz/"
run_seeded geom_payload_fuzz geom_seeds 5
# A tile holds at most 256^2 texels of 192 16-bit codes (24 MiB); these tiles are 16^2 texels of at
# most 48 codes, 48 KiB, so 1 MB in one allocation means the decoder was sized by the payload.
run_seeded tile_payload_fuzz tile_seeds 1
run_seeded mesh_loader_fuzz mesh_seeds 256
run_seeded exr_loader_fuzz exr_seeds 256
run_seeded gltf_loader_fuzz gltf_seeds 256
# A texture within the limits (2^24 pixels) takes up to 256 MiB in stb_image's inflate buffer.
run_seeded texture_fuzz texture_seeds 512


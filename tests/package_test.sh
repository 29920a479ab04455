#!/usr/bin/env bash
# Installs the prts package from BUILD into a scratch prefix, builds docs/loader-example against
# it as a separate project, and streams a baked file through the example.
set -euo pipefail
root=$1 build=$2 prtbake=$3
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
cmake --install "$build" --prefix "$d/prefix" --component prts >/dev/null
# The installed tree is the loader alone: headers, the library, the package config.
test -f "$d/prefix/include/prts/reader.h"
test -f "$d/prefix/lib/cmake/prts/prtsConfig.cmake"
! grep -rqi 'embree\|cgal\|tbb' "$d/prefix/lib/cmake/prts"
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$root/docs/loader-example" -B "$d/example" "${generator[@]}" -DCMAKE_PREFIX_PATH="$d/prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$d/example" >/dev/null
"$prtbake" --rays 32 --budget 3000 --cluster-vertices 500 --quiet -o "$d/a.prts"
"$d/example/stream_clusters" <"$d/a.prts" >"$d/out.txt"
grep -q '^cluster 0:' "$d/out.txt"
clusters=$(grep -c '^cluster ' "$d/out.txt")
test "$clusters" -gt 2
grep -q "\"clusters\": $clusters," "$d/out.txt"
# Damage reaches the example as a clean error: exit 2 (bad input).
set +e
head -c 3000 "$d/a.prts" | "$d/example/stream_clusters" >/dev/null 2>&1
code=$?
set -e
test "$code" -eq 2 || { echo "stream_clusters on a truncated file exited $code, expected 2" >&2; exit 1; }
# The tools and the web viewer installed together: prts view serves the page, three, draco3d and
# the built-in lights from the install, with no checkout behind it (PRTS_VIEWER unset).
cmake --install "$build" --prefix "$d/tools" --component tools >/dev/null
test -x "$d/tools/bin/prts" && test -x "$d/tools/bin/prtbake"
test -f "$d/tools/share/prtbake/viewer/lights/studio.exr"
"$d/tools/bin/prtbake" builtin:sphere --rays 16 --quiet -o "$d/s.prts"
env -u PRTS_VIEWER "$d/tools/bin/prts" view "$d/s.prts" --port 0 >"$d/view.txt" 2>"$d/view.err" &
view=$!
trap 'kill "$view" 2>/dev/null; rm -rf "$d"' EXIT
for _ in $(seq 100); do grep -q 'serving' "$d/view.txt" 2>/dev/null && break; sleep 0.1; done
url=$(grep -o 'http://127.0.0.1:[0-9]*/' "$d/view.txt") || { cat "$d/view.err" >&2; exit 1; }
fetch() { /usr/bin/python3 -c 'import sys, urllib.request; open(sys.argv[2], "wb").write(urllib.request.urlopen(sys.argv[1]).read())' "$1" "$2"; }
fetch "$url" "$d/page.html" && grep -q '<title>prtbake viewer</title>' "$d/page.html"
fetch "${url}three/build/three.module.js" "$d/three.js" && test -s "$d/three.js"
fetch "${url}draco3d/draco_decoder.wasm" "$d/draco.wasm" && test -s "$d/draco.wasm"
fetch "${url}lights.json" "$d/lights.json"
/usr/bin/python3 -c 'import json, sys; l = json.load(open(sys.argv[1]))["lights"]; assert [x["name"] for x in l] == ["sky", "studio", "forest", "white"], l' "$d/lights.json"

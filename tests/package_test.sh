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

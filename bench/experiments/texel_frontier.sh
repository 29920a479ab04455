#!/usr/bin/env bash
# Vertices or texels, at equal bytes and equal CPU: for the box on its plane, the room and the bunny on
# its ground, (a) adaptive vertices with least squares (--budget), (b) uniform texels (--texels N) on
# the input's triangles (10-bit codes, and 8-bit ones), (c) adaptive texels (--texels N --texel-tolerance 0.02). Each file's picture
# is compared with the per-pixel ray-traced reference at 320x240 (`prts render --view error`: RMSE
# relative to the reference's peak) under two lights, the sky and studio.exr; the transfer does not
# depend on the light, so one bake serves both. CPU is the bake's user + sys; bytes the file's.
# Prints one row per bake and light.
#
#   bash bench/experiments/texel_frontier.sh [RAYS]   (default 512)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/bin"
data="$root/tests/data"
rays=${1:-512}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# name, input, camera, extra flag, three budgets
scenes=("box builtin:box-on-plane auto - 1000 3000 10000" "room builtin:room auto - 2000 6000 20000"
  "bunny $data/bunny.obj 10,9,17,0,3.2,0,0,1,0,38 --ground 8000 20000 50000")
echo "scene method setting bytes cpu_s traced rmse_sky_percent rmse_studio_percent"
for spec in "${scenes[@]}"; do
  read -r name input camera extra b1 b2 b3 <<<"$spec"
  flags=(--rays "$rays" --quiet)
  [ "$extra" != - ] && flags+=("$extra")
  configs=("vertices --budget $b1" "vertices --budget $b2" "vertices --budget $b3"
    "texels --texels 128" "texels --texels 256" "texels --texels 512" "texels --texels 256 --texel-bits 8"
    "texels --texels 512 --texel-bits 8"
    "adaptive --texels 256 --texel-tolerance 0.02" "adaptive --texels 512 --texel-tolerance 0.02"
    "adaptive --texels 1024 --texel-tolerance 0.02")
  for c in "${configs[@]}"; do
    read -r method setting <<<"$c"
    # shellcheck disable=SC2086
    /usr/bin/time -f "%U %S" -o "$out/time" "$bin/prtbake" "$input" "${flags[@]}" $setting -o "$out/a.prts" \
      --stats "$out/a.json"
    cpu=$(awk '{print $1 + $2}' "$out/time")
    bytes=$(stat -c %s "$out/a.prts")
    traced=$(/usr/bin/python3 -c "import json; d = json.load(open('$out/a.json')); print(d['texels']['traced'] if 'texels' in d else d['vertices'])")
    rmse=()
    for env in sky "$data/studio.exr"; do
      rmse+=("$("$bin/prts" render "$out/a.prts" --env "$env" --view error --size 320x240 --camera "$camera" --json --quiet \
        -o "$out/e.png" | /usr/bin/python3 -c 'import json,sys; print("%.3f" % (100 * json.load(sys.stdin)["error"]["rmse"]))')")
    done
    echo "$name $method ${setting// /_} $bytes $cpu $traced ${rmse[0]} ${rmse[1]}"
  done
done

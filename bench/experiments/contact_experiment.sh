#!/usr/bin/env bash
# Contacts and vertex values, measured as a user sees them: RMSE of the picture a runtime shows
# against the per-pixel ray-traced reference (`prts render --view error`), at equal triangle
# counts, for the room, the box on a plane and the bunny on a plane under studio.exr and
# forest.exr; unrefined, uniform and adaptive; point and least-squares vertex values; and, given a
# build from before the contact fix, that build's point values. Also the room's vertex density
# before and after. Writes build/contacts/*, docs/figures/room-*.png and the "Contacts and vertex
# values" section of docs/RESULTS.md.
#
#   bash bench/experiments/contact_experiment.sh [BEFORE_BIN_DIR] [RAYS] [SIZE]   (defaults: none, 1024, 640x480)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/bin"
[ -x "$bin/prts" ] || { echo "build first: bash tools/test.sh" >&2; exit 1; }
before=${1:-}
rays=${2:-1024}
size=${3:-640x480}
data="$root/tests/data"
out="$root/build/contacts"
figures="$root/docs/figures"
mkdir -p "$out" "$figures"
# name, input, triangle budget, extra bake flags, camera (auto: the scene's own or the whole scene)
scenes=("room builtin:room 4000 - auto" "box builtin:box-on-plane 3000 - auto"
  "bunny $data/bunny.obj 10000 --ground 10,9,17,0,3.2,0,0,1,0,38")
envs=(studio forest)
rows="$out/rows.txt"
: >"$rows"

error_of() {  # prts-file env camera -> prints the RMSE (fraction of the reference's peak)
  "$bin/prts" render "$1" --env "$data/$2.exr" --view error --size "$size" --camera "$3" --json --quiet \
    -o "$out/error.png" | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["error"]["rmse"])'
}

for spec in "${scenes[@]}"; do
  read -r name input budget extra camera <<<"$spec"
  flags=()
  [ "$extra" != - ] && flags=("$extra")
  for env in "${envs[@]}"; do
    for refine in unrefined uniform adaptive; do
      r=()
      [ "$refine" = uniform ] && r=(--budget "$budget" --uniform)
      [ "$refine" = adaptive ] && r=(--budget "$budget")
      builds=("after point" "after least-squares")
      [ -n "$before" ] && builds=("before point" "${builds[@]}")
      for b in "${builds[@]}"; do
        read -r when values <<<"$b"
        file="$out/$name-$env-$refine-$when-$values.prts"
        if [ "$when" = before ]; then
          "$before/prtbake" "$input" "${flags[@]}" --env "$data/$env.exr" --rays "$rays" "${r[@]}" --quiet \
            -o "$file" --stats "$file.json"
        else
          "$bin/prtbake" "$input" "${flags[@]}" --env "$data/$env.exr" --rays "$rays" "${r[@]}" \
            --vertex-values "$values" --quiet -o "$file" --stats "$file.json"
        fi
        rmse=$(error_of "$file" "$env" "$camera")
        read -r triangles seconds fit_rays bake_rays < <(/usr/bin/python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
fit = j.get("least_squares", {}).get("rays_cast", 0)
print(j["triangles"], j["seconds"]["bake"], fit, j["rays_cast"])' "$file.json")
        echo "$name $env $refine $when $values $triangles $rmse $seconds $bake_rays $fit_rays" >>"$rows"
        echo "$name $env $refine $when $values: $rmse" >&2
      done
    done
  done
done

# The room's vertex density and its shaded picture, adaptive at its budget, before and after.
for when in before after; do
  b="$bin"
  [ "$when" = before ] && { [ -n "$before" ] || continue; b="$before"; }
  file="$out/room-forest-adaptive-$when-point.prts"
  [ "$when" = after ] && file="$out/room-forest-adaptive-after-least-squares.prts"
  "$bin/prts" render "$file" --env "$data/forest.exr" --view density --size "$size" --quiet \
    -o "$figures/room-density-$when.png"
  "$bin/prts" render "$file" --env "$data/forest.exr" --wireframe --size "$size" --quiet \
    -o "$figures/room-4000-$when.png"
done
"$bin/prts" render "$out/room-forest-adaptive-after-least-squares.prts" --env "$data/forest.exr" --reference \
  --size "$size" --quiet -o "$figures/room-reference.png"

# Per-side copies (bench/experiments/side_copies.cpp): the adaptive meshes with every vertex whose one-sided
# limits disagree split into a copy per side, against the same mesh without.
copies="$out/copies.txt"
: >"$copies"
for spec in "${scenes[@]}"; do
  read -r name input budget extra camera <<<"$spec"
  flags=()
  [ "$extra" != - ] && flags=("$extra")
  for values in point least-squares; do
    info=$("$bin/side_copies" "$input" "${flags[@]}" --rays "$rays" --budget "$budget" --vertex-values "$values" \
      -o "$out/$name-sides-$values")
    plain=$(error_of "$out/$name-sides-$values-plain.prts" studio "$camera")
    split=$(error_of "$out/$name-sides-$values-copies.prts" studio "$camera")
    echo "$name $values $plain $split $info" >>"$copies"
    echo "$name per-side copies, $values: $plain -> $split" >&2
  done
done

/usr/bin/python3 - "$rows" "$root/docs/RESULTS.md" "$rays" "$size" "$before" "$copies" <<'PY'
import collections, json, sys
rows_path, results, rays, size, before, copies_path = sys.argv[1:7]
rows = [line.split() for line in open(rows_path)]
cell = collections.OrderedDict()
for name, env, refine, when, values, tri, rmse, secs, bake_rays, fit_rays in rows:
    cell.setdefault((name, env, refine), {})[(when, values)] = (int(tri), float(rmse), float(secs),
                                                                 int(bake_rays), int(fit_rays))
out = ["<!-- contact-experiment: generated by bench/experiments/contact_experiment.sh; do not edit by hand -->",
       "## Contacts and vertex values",
       "",
       f"Made by `bash bench/experiments/contact_experiment.sh{' BEFORE' if before else ''} {rays} {size}` ({rays} rays per vertex, "
       f"{size} pixels). RMSE of the picture a runtime shows against the per-pixel ray-traced reference "
       "(`prts render --view error`), relative to the reference's peak; each row has the same triangles in "
       "every column. *before*: the bake before contact-robust origins (point values); *point* and "
       "*least squares*: today's, with the contact fix. *ls / before*: least squares over before.",
       "",
       "| scene | env | mesh | triangles | before | point | least squares | ls / before | ls / point | "
       "bake s point | bake s ls | ls extra rays |",
       "|---|---|---|---|---|---|---|---|---|---|---|---|"]
for (name, env, refine), c in cell.items():
    p, l = c[("after", "point")], c[("after", "least-squares")]
    b = c.get(("before", "point"))
    bs = f"{b[1]:.2%}" if b else "-"
    ratio_b = f"{l[1] / b[1]:.2f}" if b else "-"
    out.append(f"| {name} | {env} | {refine} | {p[0]} | {bs} | {p[1]:.2%} | {l[1]:.2%} | {ratio_b} | "
               f"{l[1] / p[1]:.2f} | {p[2]:.2f} | {l[2]:.2f} | {l[4] / max(p[3], 1):.2f}x |")
out += ["",
        "The room's vertex density (adaptive, 4,000 triangles, forest.exr): before the fix the budget went to "
        "the black corners; after it, to the shadows.",
        "",
        "| before | after |",
        "|---|---|",
        "| ![density before](figures/room-density-before.png) | ![density after](figures/room-density-after.png) |",
        "| ![room before](figures/room-4000-before.png) | ![room after](figures/room-4000-after.png) |",
        "",
        "The reference: ![room reference](figures/room-reference.png)",
        "",
        "### Per-side copies",
        "",
        "Where a vertex's one-sided limits disagree (a floor vertex on a box's footprint: dark under it, lit "
        "outside), the bake stores their angle-weighted mean (transfer.h), and interpolation smears it over the "
        "faces on both sides. `bench/experiments/side_copies.cpp` splits every such vertex of the adaptive mesh into a copy per "
        "side (faces that share an edge at the vertex and whose limits agree within 5% of the largest |t| are one "
        "side), traces each copy from its own faces, and compares with the same mesh unsplit (studio.exr):",
        "",
        "| scene | values | vertices | copies | RMSE unsplit | RMSE with copies | ratio |",
        "|---|---|---|---|---|---|---|"]
for line in open(copies_path):
    name, values, plain, split, info = line.split(" ", 4)
    j = json.loads(info)
    out.append(f"| {name} | {values} | {j['vertices']} | {j['copies']} | {float(plain):.2%} | {float(split):.2%} | "
               f"{float(split) / float(plain):.2f} |")
out += ["", "<!-- /contact-experiment -->"]
text = open(results).read()
begin, end = "<!-- contact-experiment", "<!-- /contact-experiment -->"
if begin in text:
    text = text[:text.index(begin)] + "\n".join(out) + text[text.index(end) + len(end):]
else:
    text = text.rstrip() + "\n\n" + "\n".join(out) + "\n"
open(results, "w").write(text)
PY
echo "wrote the contacts section of $root/docs/RESULTS.md" >&2

#!/usr/bin/env bash
# The command-line contract of prtbake and the helper tools: run as
# `cli.sh CASE PRTBAKE PRTS PRTBENCH MAKE_FIELD DATA_DIR`. Each case exits non-zero on failure; every
# command is checked for its exact exit code (0 success, 2 bad input, 1 an internal failure).
set -euo pipefail
case_name=$1 prtbake=$2 prts=$3 prtbench=$4 make_field=$5 data=$6
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
cd "$d"

case $case_name in
help)  # every tool answers --help with exit 0, and prtbake's names its options
  expect_exit 0 "$prtbake" --help
  for tool in "$prts" "$make_field"; do expect_exit 0 "$tool" --help; done
  "$prtbake" --help | contains "--estimator"
  ;;
bad_input)  # each bad flag or input: exit 2 and a message naming it, and no output file
  expect_exit 2 "$prtbake" /nonexistent/mesh.obj --quiet -o x.prts
  says "/nonexistent/mesh.obj"
  expect_exit 2 "$prtbake" --lmax 99 -o x.prts
  says "--lmax"
  expect_exit 2 "$prtbake" --albedo 2,0,0 --quiet -o x.prts
  says "--albedo"
  expect_exit 2 "$prtbake" --env constant:x --quiet -o x.prts
  says "--env"
  expect_exit 2 "$prtbake" --budget 500 --estimator bogus --quiet -o x.prts
  says "--estimator: 'bogus' is not one of relative | absolute | curvature | sampled"
  # Checked even where the option would not be used (no --budget), and a near miss is named.
  expect_exit 2 "$prtbake" --estimator samplde --quiet -o x.prts
  says "did you mean sampled?"
  expect_exit 2 "$prtbake" --budjet 500 --quiet -o x.prts
  says "--budjet: did you mean --budget?"
  expect_exit 2 "$prts" render x.prts -o x.png --view eror
  says "did you mean error?"
  expect_exit 2 "$prtbake" --budget 500 --priority bogus --quiet -o x.prts
  says "--priority"
  expect_exit 2 "$prtbake" --transfer bogus --quiet -o x.prts
  says "--transfer"
  expect_exit 2 "$prtbake" --uniform --quiet -o x.prts
  says "--uniform needs --budget"
  expect_exit 2 "$prtbake" --tolerance -1 -o x.prts
  says "--tolerance"
  expect_exit 2 "$prtbake" --sh-bits 7 -o x.prts
  says "--sh-bits"
  expect_exit 2 "$prtbake" --vertex-values bogus --quiet -o x.prts
  says "--vertex-values: 'bogus' is not one of point | least-squares"
  expect_exit 2 "$prtbake" --lsq-density nan --quiet -o x.prts
  says "--lsq-density"
  test ! -e x.prts
  ;;
demo_bake)  # every output the bake can write appears
  expect_exit 0 "$prtbake" --rays 128 --quiet --render a.png --export-ply a.ply --stats a.json -o a.prts
  test -s a.prts && test -s a.png && test -s a.ply
  grep -q '"rays_cast"' a.json
  grep -q '"light"' a.json
  expect_exit 0 "$prts" verify a.prts
  ;;
refined_bake)  # refinement and measurement show in the stats; measurement is its own graph node
  expect_exit 0 "$prtbake" --rays 64 --budget 1000 --measure 500 --quiet --render a.png --wireframe \
    --stats a.json -o a.prts
  grep -q '"transfer_rms"' a.json
  grep -q '"rounds"' a.json
  grep -q '"measure"' a.json
  "$prts" info --json a.prts | contains '"transfer_rms"'
  ;;
threads_identical_output)  # byte-identical output for 1 and 2 threads (refinement, clustering, encoder)
  for t in 1 2; do
    expect_exit 0 "$prtbake" builtin:sphere-on-plane --rays 128 --budget 2000 --threads $t --quiet \
      --cluster-vertices 500 --measure 300 --export-ply $t.ply -o $t.prts
  done
  cmp 1.ply 2.ply
  cmp 1.prts 2.prts
  ;;
render_does_not_change_the_file)  # the final BVH, built beside compression for --render, changes nothing
  expect_exit 0 "$prtbake" --rays 64 --budget 1500 --quiet -o a.prts
  expect_exit 0 "$prtbake" --rays 64 --budget 1500 --quiet --render a.png --wireframe -o b.prts
  cmp a.prts b.prts
  test -s a.png
  ;;
out_of_memory_is_reported)  # memory running out (a 600 MB address-space limit): exit 2, no partial file
  (
    ulimit -v 600000
    expect_exit 2 "$prtbake" builtin:sphere --budget 30000000 --rays 16 --transfer unshadowed --uniform \
      --min-edge 0 --max-depth 60 --max-memory 100000 --quiet -o x.prts
    says "out of memory"
  )
  test -z "$(ls | grep prts || true)"
  ;;
max_memory_refuses)  # the memory model refuses before any work, naming the flag
  expect_exit 2 "$prtbake" --max-memory 1 --quiet -o x.prts
  says "--max-memory"
  test ! -e x.prts
  ;;
prtbench_smoke)  # the benchmark harness runs and reports what its JSON promises (no timing is asserted)
  m=builtin:sphere-on-plane
  expect_exit 0 "$prtbench" throughput --mesh $m --rays 16 --repeats 1 --json >t.json
  for key in raw_mrays_per_s transfer_mrays_per_s '"ratio"'; do grep -q "$key" t.json; done
  "$prtbench" stages --mesh $m --rays 16 --budget 2000 --json | contains not_ray_casting_share
  "$prtbench" scaling --mesh $m --rays 16 --budget 2000 --json | contains speedup_2
  "$prtbench" loader --mesh $m --budget 3000 --repeats 1 --json | contains overhead_vs_draco_same_payload
  "$prtbench" convergence --mesh builtin:box-on-plane --reference-rays 4096 --json >c.json 2>/dev/null
  /usr/bin/python3 - <<'PY'
import json
c = json.load(open("c.json"))
e = [r["e"] for r in c["rows"]]
assert [r["rays"] for r in c["rows"]] == [64, 128, 256, 512, 1024, 2048, 4096]
assert all(a > b for a, b in zip(e, e[1:-1])), e  # falls with rays (the last is the reference's own count)
assert e[-1] == 0, "4096 rays against a 4096-ray reference is the same bake"
PY
  "$prtbench" frontier --scene box --env sky --rays 32,64 --budgets 0.5,1 --size 48x36 --reference-rays 256 \
    --measure 1000 --figure frontier.png --json >f.json 2>/dev/null
  test -s frontier.png
  /usr/bin/python3 - <<'PY'
import json
f = json.load(open("f.json"))
(scene,) = f["scenes"]
bakes = scene["bakes"]
assert len(bakes) == 2 * 2 * 2, len(bakes)  # rays x budgets x vertex values
assert {b["family"] for b in bakes} == {"point 32", "least-squares 32", "point 64", "least-squares 64"}
assert all(b["rmse"] > 0 and b["measured_radiance_rms"] > 0 and b["cpu_s"] > 0 for b in bakes)
# The front, recomputed: a bake is on it when no bake at most as costly has a smaller error.
for b in bakes:
    beaten = any(o["cpu_s"] <= b["cpu_s"] and o["rmse"] < b["rmse"] for o in bakes)
    assert b["front"] == (not beaten), b
PY
  "$prtbench" target --scene box --env sky --targets 0.04 --rays 32,128 --max-triangles 2000 --truth-rays 2048 \
    --truth-samples 1024 --json >g.json 2>/dev/null
  /usr/bin/python3 - <<'PY'
import json
(scene,) = json.load(open("g.json"))["scenes"]
(t,) = scene["targets"]
grid = scene["grid"]
assert {g["rays"] for g in grid} == {32, 128} and all(g["true_error"] > 0 for g in grid), grid
assert t["met"] and t["reached_as_measured"] <= 0.04 and t["true_error"] > 0, t
reaching = [g for g in grid if g["true_error"] <= 0.04]
if reaching:
    cheapest = min(reaching, key=lambda g: g["cpu_s"])
    assert t["cheapest_grid"]["cpu_s"] == cheapest["cpu_s"], (t, cheapest)
    assert abs(t["cpu_over_cheapest"] - t["cpu_s"] / cheapest["cpu_s"]) < 1e-9, t
PY
  ;;
make_field_bakes)  # the large-scene generator's output bakes and verifies (small here)
  expect_exit 0 "$make_field" "$data/suzanne-draco.glb" -o f.obj --rows 3 --terrain 16
  expect_exit 0 "$prtbake" f.obj --rays 16 --quiet -o f.prts --cluster-vertices 2000
  expect_exit 0 "$prts" verify f.prts
  expect_exit 2 "$make_field" /nonexistent.obj -o g.obj
  test ! -e g.obj
  ;;
shipped_data_bakes)  # the shipped bunny and maps, as the README's example uses them
  expect_exit 0 "$prtbake" "$data/bunny.obj" --env "$data/studio.exr" --rays 32 --quiet -o b.prts \
    --stats b.json
  grep -q '"vertices": 2129' b.json
  for env in sky forest; do expect_exit 0 "$prts" render b.prts --env "$data/$env.exr" -o $env.png --size 64x48 --quiet; done
  ;;
vertex_values)  # least squares by default, recorded in the stats and the file; point on request
  expect_exit 0 "$prtbake" --rays 64 --budget 1500 --quiet --stats l.json -o l.prts
  grep -q '"vertex_values": "least-squares"' l.json
  grep -q '"iterations"' l.json
  grep -q '"fit_solving"' l.json
  expect_exit 0 "$prtbake" --rays 64 --budget 1500 --vertex-values point --quiet --stats p.json -o p.prts
  grep -q '"vertex_values": "point"' p.json
  if grep -q '"least_squares"' p.json; then echo "a point bake reports a fit" >&2; exit 1; fi
  "$prts" info --json l.prts | contains '"vertex_values": "least-squares"'
  ;;
outputs_are_not_inputs)  # no output may be an input (however spelled) or another output; nothing is written
  cp "$data/bunny.obj" m.obj
  ln -s m.obj link.obj
  sum=$(md5sum m.obj)
  ln -s m.obj link.png
  for out in "-o m.obj" "-o ./m.obj" "-o link.obj" "--render link.png" "--export-ply $d/m.obj" "--stats link.obj"; do
    # shellcheck disable=SC2086
    expect_exit 2 "$prtbake" m.obj --rays 16 --quiet $out
    says "would destroy the input"
  done
  expect_exit 2 "$prtbake" --rays 16 --quiet --render x.png --stats x.png -o x.prts
  says "is also the output of --render"
  test "$(md5sum m.obj)" = "$sum"
  test ! -e x.png && test ! -e x.prts
  expect_exit 0 "$prtbake" m.obj --rays 16 --quiet -o m.prts
  cp m.prts keep.prts
  expect_exit 2 "$prts" render m.prts -o m.prts --quiet
  expect_exit 2 "$prts" extract m.prts --cluster 0 -o ./m.prts
  expect_exit 2 "$prts" export m.prts -o m.prts
  cmp m.prts keep.prts
  ;;
odd_arguments)  # values CLI11's checks let through (NaN, wrapped or saturated integers), and cameras Embree cannot take
  for args in "--tolerance nan" "--min-edge nan --budget 500" "--max-memory nan" "--lsq-density inf" "--budget -1" \
              "--seed 99999999999999999999999"; do
    # shellcheck disable=SC2086
    expect_exit 2 "$prtbake" $args --quiet -o x.prts
    says "${args%% *}"
  done
  expect_exit 2 "$prtbake" "$data/bunny.obj" --tolerance 0.0001 --max-memory 200 --quiet -o x.prts
  says "--max-memory"  # a tolerance alone can refine down to --min-edge, and the estimate says so
  test ! -e x.prts
  expect_exit 0 "$prtbake" --rays 16 --quiet -o a.prts
  for camera in 0,5,0,0,0,0,0,1,0 1,1,1,1,1,1,0,1,0 0,1,5,0,0,0,0,0,0 1e20,0,0,0,0,0,0,1,0; do
    expect_exit 2 "$prts" render a.prts -o c.png --camera $camera --size 16x16 --quiet
    says "camera"
  done
  expect_exit 0 "$prts" render a.prts -o c.png --camera 0,5,0.01,0,0,0,0,1,0 --size 16x16 --quiet
  expect_exit 2 "$prts" render a.prts -o e.png --view error --error-scale nan --size 16x16 --quiet
  ;;
temporaries)  # outputs go through exclusively created temporaries: links are replaced, never followed
  echo "precious" >victim
  ln -s victim out.prts
  expect_exit 0 "$prtbake" --rays 16 --quiet -o out.prts
  test "$(cat victim)" = precious
  test -f out.prts && test ! -L out.prts
  expect_exit 0 "$prts" verify out.prts
  (umask 022 && expect_exit 0 "$prts" render out.prts -o p.png --size 16x16 --quiet)
  test "$(stat -c %a p.png)" = 644
  # Two renders to one EXR at once: each writes its own temporary, the last rename wins, whole.
  "$prts" render out.prts -o same.exr --size 64x48 --quiet & first=$!
  "$prts" render out.prts -o same.exr --size 64x48 --light-rotate 90 --quiet & second=$!
  wait $first
  wait $second
  exrheader same.exr | contains "dataWindow.*(0 0) - (63 47)"
  test -z "$(ls | grep tmp || true)"
  ;;
special_files)  # only regular files are read: no endless device, no FIFO that blocks for ever
  printf 'mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n' >zero.obj
  expect_exit 2 timeout 20 "$prtbake" zero.obj --rays 16 --quiet -o z.prts
  says "/dev/zero: not a regular file"
  mkfifo pipe.mtl pipe.obj
  printf 'mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n' >fifo.obj
  expect_exit 2 timeout 20 "$prtbake" fifo.obj --rays 16 --quiet -o f.prts
  says "not a regular file"
  expect_exit 2 timeout 20 "$prtbake" pipe.obj --rays 16 --quiet -o p.prts
  says "not a regular file"
  mkdir dir.obj
  expect_exit 2 "$prtbake" dir.obj --rays 16 --quiet -o d.prts
  says "not a regular file"
  printf '\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n' >bom.obj  # a UTF-8 byte-order mark
  expect_exit 0 "$prtbake" bom.obj --rays 16 --quiet -o b.prts
  test ! -e z.prts && test ! -e f.prts && test ! -e p.prts
  ;;
extreme_coordinates)  # what cannot be baked into a file that reads back is refused, the rest verifies
  cube() {  # cube HALF-SIZE FILE: a closed cube of that half size
    awk -v s="$1" 'BEGIN {
      for (i = 0; i < 8; ++i) printf "v %.9g %.9g %.9g\n", (i % 2 ? s : -s), (int(i / 2) % 2 ? s : -s), (int(i / 4) ? s : -s)
      print "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6" }' >"$2"
  }
  for s in 1e20 1e19 1e16; do
    cube $s big.obj
    expect_exit 2 "$prtbake" big.obj --rays 16 --quiet -o big.prts
    says "scale the mesh down"
  done
  for s in 1e-7 1e-30 1e-40; do
    cube $s small.obj
    expect_exit 2 "$prtbake" small.obj --rays 16 --quiet -o small.prts
    says "scale the mesh up"
  done
  test ! -e big.prts && test ! -e small.prts
  test -z "$(ls | grep tmp || true)"
  for s in 1e14 1e-5; do
    cube $s ok.obj
    expect_exit 0 "$prtbake" ok.obj --rays 16 --quiet -o ok.prts
    expect_exit 0 "$prts" verify ok.prts
    expect_exit 0 "$prts" render ok.prts -o ok.png --size 16x16 --quiet
  done
  ;;
hostile_exr)  # an EXR header sets no allocation the file cannot back, and missing pixels are refused
  patch_window() {  # patch_window IN OUT XMAX YMAX: the dataWindow of IN declared as (0 0) - (XMAX YMAX)
    /usr/bin/python3 - "$@" <<'PY'
import struct, sys
data = bytearray(open(sys.argv[1], "rb").read())
at = data.index(b"dataWindow\0box2i\0") + len(b"dataWindow\0box2i\0") + 4
data[at:at + 16] = struct.pack("<4i", 0, 0, int(sys.argv[3]), int(sys.argv[4]))
open(sys.argv[2], "wb").write(bytes(data))
PY
  }
  patch_window "$data/sky.exr" huge.exr 16383 8191
  patch_window "$data/sky.exr" lying.exr 1023 511
  head -c 3000 "$data/sky.exr" >truncated.exr
  for exr in huge lying truncated; do
    (
      ulimit -v 1000000
      expect_exit 2 timeout 20 "$prtbake" --env $exr.exr --rays 16 --quiet -o $exr.prts
    )
    test ! -e $exr.prts
  done
  expect_exit 2 "$prtbake" --env huge.exr --rays 16 --quiet -o x.prts
  says "at most 8192x4096"
  expect_exit 0 "$prtbake" --env "$data/sky.exr" --rays 16 --quiet -o ok.prts
  ;;
hostile_gltf)  # glTF whose indices, offsets or node links lie is refused before Draco's reader indexes with it
  expect_exit 0 "$prtbake" --rays 16 --quiet -o box.prts
  expect_exit 0 "$prts" export box.prts -o box.glb
  expect_exit 0 "$prtbake" box.glb --rays 16 --quiet -o again.prts  # the valid file still reads
  /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/hostile_gltf.py" box.glb "$data/suzanne-draco.glb"
  for f in index_past_vertices huge_count huge_view_offset buffer_past_end own_child cycle deleted_nodes \
           accessor_past_end short_bin draco_missing_id draco_huge_counts draco_components draco_shared_view; do
    expect_exit 2 timeout 20 "$prtbake" $f.glb --rays 16 --quiet -o $f.prts
    says "$f.glb: "
    test ! -e $f.prts
  done
  mkfifo pipe.bin
  expect_exit 2 timeout 20 "$prtbake" indices_out_of_range.gltf --rays 16 --quiet -o i.prts
  says "index 2 is 9, past its 3 vertices"
  expect_exit 2 timeout 20 "$prtbake" fifo_buffer.gltf --rays 16 --quiet -o f.prts
  says "pipe.bin: not a regular file"
  expect_exit 0 "$prtbake" valid_embedded.gltf --rays 16 --quiet -o v.prts
  expect_exit 0 "$prtbake" "$data/suzanne-draco.glb" --rays 16 --quiet -o s.prts
  ;;
small_things)  # what users tripped on: stdout stats, picture names, value messages, directories, cameras, compare
  expect_exit 0 "$prtbake" --rays 16 --quiet --stats - -o a.prts >stats.json
  test ! -e ./- && grep -q '"rays_cast"' stats.json
  /usr/bin/python3 -c 'import json, sys; json.load(open(sys.argv[1]))' stats.json
  expect_exit 2 "$prtbake" --rays 16 --quiet --render x.jpg -o x.prts
  says "x.jpg: pictures are written as .png"
  test ! -e x.prts && test ! -e x.jpg
  expect_exit 2 "$prts" render a.prts -o a.tga --quiet
  says "a.tga: pictures are written as .png"
  test ! -e a.tga
  expect_exit 0 "$prts" render a.prts -o A.PNG --size 32x24 --quiet
  expect_exit 2 "$prtbake" --tolerance 0 -o x.prts
  says "expected a finite number greater than 0, got 0"
  test "$(wc -c <err.txt)" -lt 300
  expect_exit 2 "$prtbake" --min-edge -1 --budget 500 -o x.prts
  says "expected a finite number of at least 0, got -1"
  mkdir meshes
  expect_exit 2 "$prtbake" meshes --rays 16 --quiet -o x.prts
  says "meshes: not a regular file (a directory)"
  expect_exit 2 "$prtbake" --rays 16 --quiet --render c.png --camera 0,0,0,0,0,0,0,1,0 -o x.prts
  says "--camera"
  test ! -e x.prts
  expect_exit 0 "$prtbake" --rays 16 --quiet --render auto.png -o x.prts
  expect_exit 0 "$prtbake" --rays 16 --quiet --render side.png --camera 4,1,0,0,0,0,0,1,0,30 -o x.prts
  if cmp -s auto.png side.png; then echo "--camera did not change the picture" >&2; exit 1; fi
  "$prtbake" --help | contains "without --budget or --tolerance nothing is refined"
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --quiet -o sphere.prts
  expect_exit 0 "$prts" compare a.prts sphere.prts -o c.png --size 32x24 --quiet
  says "not bakes of the same surface"
  expect_exit 0 "$prts" compare a.prts a.prts -o c.png --size 32x24 --quiet
  if grep -q warning err.txt; then echo "a file compared with itself warns" >&2; exit 1; fi
  expect_exit 2 "$prtbake" --env-centre +y --rays 16 --quiet -o x.prts
  says "--env-centre"
  expect_exit 0 "$prtbake" --env "$data/sky.exr" --rays 16 --quiet -o exr.prts
  "$prts" info --json exr.prts | contains 'env_centre.*+x'
  expect_exit 0 "$prtbake" --env "$data/sky.exr" --env-centre -z --rays 16 --quiet -o old.prts
  "$prts" info --json old.prts | contains 'env_centre.*-z'
  # A bare prtbake says how to use it and writes nothing.
  mkdir bare
  (cd bare && expect_exit 2 "$prtbake" && mv err.txt .. && test -z "$(ls)")
  says "no input: name a mesh file or builtin:NAME"
  # A budget at or below the input's triangles refines nothing, says so, and traces no midpoint.
  expect_exit 0 "$prtbake" --rays 16 --budget 100 -o low.prts --stats low.json
  says "--budget 100 is at or below the input's 240 triangles: nothing is refined"
  /usr/bin/python3 -c 'import json; j = json.load(open("low.json")); assert j["midpoint_samples"] == 0 and j["rounds"] == 0, j'
  ;;
light)  # prts light: the bake's own projection, rotation and the engines' conventions, as JSON
  "$prts" light constant:2 --json >c.json
  "$prts" light sky --json >sky.json
  "$prts" light sky --rotate 360,0 --json >turned.json
  "$prts" light sky --rotate 90 --json >quarter.json
  "$prts" light sky --convention three --json >three.json
  "$prts" light "$data/sky.exr" --lmax 2 --json >exr.json
  "$prts" light "$data/sky.exr" --lmax 2 --env-centre -z --json >exr_old.json
  /usr/bin/python3 - <<'PY'
import json, math
load = lambda f: json.load(open(f))
c = load("c.json")
assert c["lmax"] == 3 and len(c["r"]) == 16, c
assert abs(c["r"][0] - 2 * math.sqrt(4 * math.pi)) < 1e-4, c["r"][0]  # V sqrt(4 pi)
assert max(abs(x) for x in c["r"][1:]) < 1e-4
sky, turned, quarter, three = load("sky.json"), load("turned.json"), load("quarter.json"), load("three.json")
assert all(abs(a - b) < 1e-4 for a, b in zip(sky["g"], turned["g"])), "a full turn changes the light"
assert abs(sky["g"][0] - quarter["g"][0]) < 1e-5, "a turn about +y changes the mean"
assert abs(sky["g"][3] - quarter["g"][3]) > 0.1, "a quarter turn leaves x's coefficient"
signs = [1, -1, 1, -1, 1, -1, 1, -1, 1]
assert all(abs(s * a - b) < 1e-6 for s, a, b in zip(signs, sky["g"], three["g"])), "three.js's signs"
exr, old = load("exr.json"), load("exr_old.json")
# The same picture turned a quarter about +y: band 1's (x, z) = (-l3, l2) turn by 90 degrees.
assert abs(exr["r"][0] - old["r"][0]) < 1e-5 and abs(exr["r"][1] - old["r"][1]) < 1e-5
a, b = (-exr["r"][3], exr["r"][2]), (-old["r"][3], old["r"][2])
assert abs(math.hypot(*a) - math.hypot(*b)) < 1e-4 and abs(a[0] * b[0] + a[1] * b[1]) < 1e-4 * math.hypot(*a) ** 2
PY
  expect_exit 2 "$prts" light sky --lmax 3 --convention unity
  says "the unity convention has 9 coefficients"
  expect_exit 2 "$prts" light nosuch.exr
  says "nosuch.exr"
  expect_exit 0 "$prts" light sky --convention unity --unity-mirror z
  ;;
exported_colours)  # linear colours at a fixed exposure, under the light the file was baked with by default
  for a in 0.2 0.8; do
    expect_exit 0 "$prtbake" builtin:sphere --albedo $a,$a,$a --env constant:1 --rays 256 --quiet -o s$a.prts
    expect_exit 0 "$prts" export s$a.prts -o s$a.glb
  done
  expect_exit 0 "$prts" export s0.8.prts --env constant:1 -o same.glb
  cmp s0.8.glb same.glb  # the file's own light is the default
  expect_exit 0 "$prts" export s0.2.prts --env constant:4 -o bright.glb
  expect_exit 0 "$prts" export s0.2.prts --exposure 2 -o exposed.glb
  /usr/bin/python3 - <<'PY'
import json, struct
def colours(path):
    data = open(path, "rb").read()
    n = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + n])
    bin_start = 20 + n + 8
    acc = gltf["accessors"][gltf["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"]]
    view = gltf["bufferViews"][acc["bufferView"]]
    at = bin_start + view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return struct.unpack_from("<%df" % (3 * acc["count"]), data, at)
dark, light, bright, exposed = (colours(f) for f in ("s0.2.glb", "s0.8.glb", "bright.glb", "exposed.glb"))
# A convex sphere under constant radiance 1 shows its albedo (the furnace), in linear, up to the
# direction set's noise at 256 rays.
assert all(abs(c / 0.2 - 1) < 0.02 for c in dark), (min(dark), max(dark))
assert all(abs(c / 0.8 - 1) < 0.02 for c in light), (min(light), max(light))
assert all(abs(c / 0.8 - 1) < 0.02 for c in bright), "constant:4 is four times constant:1"
assert all(abs(e - 2 * d) < 1e-6 for e, d in zip(exposed, dark)), "--exposure scales linearly"
PY
  expect_exit 0 "$prtbake" builtin:box-on-plane --env constant:2 --rays 16 --quiet -o box.prts
  expect_exit 0 "$prts" render box.prts -o own.png --size 64x48 --quiet
  expect_exit 0 "$prts" render box.prts -o same.png --env constant:2 --size 64x48 --quiet
  cmp own.png same.png
  expect_exit 0 "$prts" render box.prts -o sky.png --env sky --size 64x48 --quiet
  if cmp -s own.png sky.png; then echo "the default is still the built-in sky" >&2; exit 1; fi
  ;;
batch)  # several inputs into --out-dir: one failure reported, the rest baked as single bakes would be
  printf 'builtin:room\n# skipped\n\nmissing.obj\n' >list.txt
  expect_exit 2 "$prtbake" builtin:box-on-plane builtin:sphere --inputs-from list.txt --out-dir out --rays 16 --quiet
  says "missing.obj: cannot open the file"
  for stem in box-on-plane sphere room; do test -s out/$stem.prts && test -s out/$stem.stats.json; done
  test ! -e out/missing.prts
  expect_exit 0 "$prtbake" builtin:room --rays 16 --quiet -o room.prts
  cmp room.prts out/room.prts
  /usr/bin/python3 - <<'PY'
import json
s = json.load(open("out/summary.json"))
assert (s["inputs"], s["baked"], s["failed"]) == (4, 3, 1), s
assert [r["ok"] for r in s["results"]] == [True, True, True, False], s["results"]
assert "cannot open" in s["results"][3]["error"]
PY
  expect_exit 0 "$prtbake" builtin:room builtin:sphere --out-dir ok --rays 16 --quiet
  expect_exit 2 "$prtbake" builtin:room builtin:sphere --rays 16 --quiet
  says "several inputs need --out-dir"
  expect_exit 2 "$prtbake" builtin:room builtin:room --out-dir twice --rays 16 --quiet
  says "would both write"
  test ! -e twice/room.prts
  expect_exit 2 "$prtbake" builtin:room --out-dir o2 --render x.png --rays 16 --quiet
  says "--render: a batch writes"
  # Inputs of one stem: folders mirrored under --out-dir where they differ, the extension kept where
  # they share one (glTF sample folders are full of BoxTextured.gltf).
  mkdir -p x/a x/b
  "$prtbake" builtin:sphere --rays 16 --quiet --export-ply x/a/ball.ply -o x/s.prts
  cp x/a/ball.ply x/b/ball.ply && cp "$data/bunny.obj" x/b/ball.obj
  expect_exit 0 "$prtbake" x/a/ball.ply x/b/ball.ply x/b/ball.obj builtin:room --out-dir same --rays 16 --quiet
  for f in same/a/ball.prts same/b/ball.ply.prts same/b/ball.obj.prts same/room.prts same/a/ball.stats.json; do
    test -s $f || { echo "missing $f" >&2; exit 1; }
  done
  "$prts" verify same/a/ball.prts same/b/ball.ply.prts same/b/ball.obj.prts >/dev/null
  # A list alone bakes what it lists (the single bake's default input does not leak in); an empty
  # list is an empty batch.
  printf 'builtin:sphere\n' >one.txt
  expect_exit 0 "$prtbake" --inputs-from one.txt --out-dir listed --rays 16 --quiet
  test -s listed/sphere.prts && test ! -e listed/box-on-plane.prts
  : >empty.txt
  expect_exit 2 "$prtbake" --inputs-from empty.txt --out-dir none --rays 16 --quiet
  says "the batch has no inputs"
  ;;
real_assets)  # what a first user of real assets met: textures by Windows paths, glTF 1.0, counts, grounds
  expect_exit 0 "$prtbake" --rays 16 --quiet -o a.prts
  expect_exit 0 "$prts" render a.prts -o tex.png --size 16x16 --quiet  # any PNG will do as a texture
  mkdir -p maps
  mv tex.png maps/tex.png
  printf 'newmtl m\nmap_Kd maps\\tex.png\n' >win.mtl
  printf 'mtllib win.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 3/3 2/2\n' >win.obj
  expect_exit 0 "$prtbake" win.obj --rays 16 -o win.prts --stats win.json
  if grep -q "cannot be read" err.txt; then echo "map_Kd maps\\tex.png was not read" >&2; exit 1; fi
  printf '{"asset": {"version": "1.0"}, "buffers": {"b": {"uri": "b.bin", "byteLength": 4}}}' >old.gltf
  expect_exit 2 "$prtbake" old.gltf --rays 16 --quiet -o old.prts
  says "glTF 1.0 is not supported (only glTF 2.0)"
  expect_exit 0 "$prtbake" --budget=1.5k --rays 16 --quiet -o k.prts --stats k.json
  /usr/bin/python3 -c 'import json; t = json.load(open("k.json"))["triangles"]; assert 1500 <= t < 1600, t'
  expect_exit 2 "$prtbake" --budget 5x --rays 16 --quiet -o x.prts
  says "expected a whole number such as 5000, 5k or 2.5M, got 5x"
  # An occluding ground: every triangle of the budget on the asset, none of the ground in the file,
  # and the reference render puts it back (its error stays as small as with the ground baked).
  expect_exit 0 "$prtbake" builtin:sphere --ground-occluder --ground-albedo 0.2,0.6,0.2 --albedo 0.9,0.9,0.9 \
    --budget 3000 --rays 64 --quiet -o occ.prts --stats occ.json
  /usr/bin/python3 -c 'import json; j = json.load(open("occ.json")); assert 3000 <= j["triangles"] < 3100, j["triangles"]'
  "$prts" info occ.prts --json | contains '"kind": *"occluder"'
  "$prts" render occ.prts --view error --json --size 64x48 --quiet -o err.png >err.json
  /usr/bin/python3 -c 'import json; e = json.load(open("err.json"))["error"]["rmse"]; assert e < 0.03, e'
  expect_exit 2 "$prtbake" --ground-albedo 1,0,0 --rays 16 --quiet -o x.prts
  says "--ground-albedo needs --ground or --ground-occluder"
  expect_exit 2 "$prtbake" --ground --ground-occluder --rays 16 --quiet -o x.prts
  says "one ground or the other"
  ;;
names_not_utf8)  # paths are bytes: baked, stored and printed losslessly, in a batch too; raw bytes in a file
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --quiet -o s.prts --export-ply s.ply
  mesh=$(printf 'caf\xe9-\xff.ply') env=$(printf 'sky-\xc3(.exr')
  mv s.ply "$mesh"
  cp "$data/sky.exr" "$env"
  expect_exit 0 "$prtbake" "$mesh" --env "$env" --rays 16 --quiet -o named.prts --stats named.json
  expect_exit 0 "$prts" verify named.prts
  "$prts" info --json named.prts >info.json
  expect_exit 0 "$prtbake" "$mesh" builtin:room --env "$env" --rays 16 --quiet --out-dir batch
  test -s batch/room.prts
  ls batch | grep -q '\.prts$'
  MESH="$mesh" ENV="$env" /usr/bin/python3 - <<'PY'
import json, os
def original(text):  # pipeline/core/utf8.h: U+10FF80..U+10FFFF stand for the bytes 0x80..0xFF
    out = bytearray()
    for ch in text:
        out += bytes([ord(ch) - 0x10FF00]) if 0x10FF80 <= ord(ch) <= 0x10FFFF else ch.encode()
    return bytes(out)
mesh, env = os.environb[b"MESH"], os.environb[b"ENV"]
info = json.load(open("info.json", encoding="utf-8"))
assert original(info["metadata"]["provenance"]["input"]) == mesh, info["metadata"]["provenance"]
assert original(info["light"]["source"]) == env, info["light"]
stats = json.load(open("named.json", encoding="utf-8"))
assert original(stats["input"]) == mesh, stats["input"]
summary = json.load(open("batch/summary.json", encoding="utf-8"))
assert (summary["baked"], summary["failed"]) == (2, 0), summary
assert original(summary["results"][0]["input"]) == mesh and original(summary["env"]) == env, summary
PY
  # A file from elsewhere whose light name and provenance hold bytes that are not UTF-8 (the same
  # length as what they replace, CRCs recomputed): verify accepts it, info prints it as JSON.
  /usr/bin/python3 - <<'PY'
import struct
def crc32c(data):
    c = 0xFFFFFFFF
    for x in data:
        c ^= x
        for _ in range(8):
            c = (c >> 1) ^ (0x82F63B78 & -(c & 1))
    return c ^ 0xFFFFFFFF
b = bytearray(open("s.prts", "rb").read())
b = b.replace(b"builtin:sphere", b"\xffuiltin:sphere").replace(b"\x03\x00\x00\x00sky", b"\x03\x00\x00\x00s\xe9\xff")
for i in range(struct.unpack_from("<I", b, 32)[0]):
    e = 80 + 32 * i
    offset, size = struct.unpack_from("<QQ", b, e + 16)
    crc = crc32c(b[offset + 32:offset + 32 + size])
    struct.pack_into("<I", b, e + 12, crc)
    struct.pack_into("<I", b, offset + 12, crc)
    struct.pack_into("<I", b, offset + 28, crc32c(b[offset:offset + 28]))
size = struct.unpack_from("<Q", b, 64)[0]
struct.pack_into("<I", b, 60, crc32c(b[80:80 + size]))
struct.pack_into("<I", b, 76, crc32c(b[48:76]))
struct.pack_into("<I", b, 44, crc32c(b[0:44]))
open("raw.prts", "wb").write(b)
PY
  cmp -s s.prts raw.prts && { echo "the edit changed nothing" >&2; exit 1; }
  expect_exit 0 "$prts" verify raw.prts
  "$prts" info --json raw.prts >raw.json
  /usr/bin/python3 -c "
import json
j = json.load(open('raw.json', encoding='utf-8'))
assert j['light']['source'] == 's\U0010ffe9\U0010ffff', j['light']
assert '\U0010ffffuiltin:sphere' in json.dumps(j['metadata']['provenance'], ensure_ascii=False), j['metadata']
"
  "$prts" info raw.prts >/dev/null
  ;;
overflowing_lights)  # a light whose SH would not be finite is refused at load; at the bound every output is sound
  for env in constant:3e38 constant:1e31; do
    expect_exit 2 "$prtbake" builtin:sphere --env $env --rays 16 --quiet -o x.prts --render x.png --export-ply x.ply --stats x.json
    says "above 1e30"
    for f in x.prts x.png x.ply x.json; do test ! -e $f; done
    expect_exit 2 "$prts" light $env --json
  done
  # An EXR whose blocks of scan lines hold no data (their size fields 0) is refused, not read as black.
  expect_exit 0 "$prts" light sky --image sky64.exr --image-width 64
  /usr/bin/python3 - <<'PY'
import struct
b = open("sky64.exr", "rb").read()
i = 8
attrs = {}
while b[i] != 0:
    name_end = b.index(b"\0", i)
    type_end = b.index(b"\0", name_end + 1)
    size = struct.unpack_from("<i", b, type_end + 1)[0]
    attrs[b[i:name_end]] = b[type_end + 5:type_end + 5 + size]
    i = type_end + 5 + size
i += 1
lines = {0: 1, 1: 1, 2: 1, 3: 16, 4: 32, 5: 16, 6: 32, 7: 32, 8: 32, 9: 256}[attrs[b"compression"][0]]
blocks = (32 + lines - 1) // lines
out = bytearray(b[:i]) + bytes(8 * blocks)
for k in range(blocks):
    struct.pack_into("<Q", out, i + 8 * k, len(out))
    out += struct.pack("<ii", k * lines, 0)
open("empty-blocks.exr", "wb").write(out)
PY
  expect_exit 2 "$prtbake" builtin:sphere --env empty-blocks.exr --rays 16 --quiet -o e.prts
  says "holds no pixel data"
  test ! -e e.prts
  expect_exit 2 "$prts" light empty-blocks.exr --json
  # A map with no light bakes, with a warning.
  expect_exit 0 "$prtbake" builtin:sphere --env constant:0 --rays 16 -o dark.prts
  says "no pixel of the map holds light"
  # The brightest light allowed: every output of prtbake and prts is finite and reads back.
  expect_exit 0 "$prtbake" builtin:sphere --env constant:1e30 --rays 16 --quiet -o b.prts --render b.png --export-ply b.ply \
    --stats b.json
  expect_exit 0 "$prts" verify b.prts
  expect_exit 0 "$prts" render b.prts -o r.exr --size 32x32 --quiet
  expect_exit 0 "$prts" render b.prts -o r.png --size 32x32 --quiet
  expect_exit 0 "$prts" export b.prts -o e.glb
  expect_exit 0 "$prts" export b.prts -o e.ply
  "$prts" light constant:1e30 --json >light.json
  "$prts" info --json b.prts >info.json
  "$prts" render b.prts -o r2.png --size 32x32 --quiet --json >render.json
  /usr/bin/python3 - <<'PY'
import json, math, struct
def finite(x, where):
    if isinstance(x, dict):
        for k, v in x.items(): finite(v, f"{where}.{k}")
    elif isinstance(x, list):
        for k, v in enumerate(x): finite(v, f"{where}[{k}]")
    else:
        assert x is not None and not (isinstance(x, float) and not math.isfinite(x)), where
strict = lambda text: json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
for name in ("b.json", "light.json", "info.json", "render.json"):
    doc = strict(open(name).read())
    finite(doc if name != "info.json" else {"light": doc["light"]}, name)
glb = open("e.glb", "rb").read()
size = struct.unpack_from("<I", glb, 12)[0]
doc = strict(glb[20:20 + size].decode())
finite(doc["extras"] if "extras" in doc else doc.get("extensions", {}), "e.glb")
for name in ("b.ply", "e.ply"):
    data = open(name, "rb").read()
    head = data[:data.index(b"end_header\n") + 11].decode()
    count = int(next(l.split()[2] for l in head.splitlines() if l.startswith("element vertex")))
    props = [l.split()[1] for l in head.splitlines()[:head.splitlines().index(next(l for l in head.splitlines() if l.startswith("element face")))] if l.startswith("property")]
    fmt = "<" + "".join({"float": "f", "uchar": "B"}[p] for p in props)
    row = struct.calcsize(fmt)
    for v in range(count):
        assert all(math.isfinite(x) for x in struct.unpack_from(fmt, data, len(head) + v * row)), (name, v)
PY
  ;;
target_error)  # --target-error reaches its target, says so, refuses what would contradict it, same bytes for any thread count
  for bad in 0 1 1.5 150% -2% abc 1%%; do
    expect_exit 2 "$prtbake" builtin:box-on-plane --target-error "$bad" --quiet -o bad.prts
    says "--target-error"
    test ! -e bad.prts
  done
  for flag in "--rays 64" "--budget 9000" "--tolerance 0.1" "--estimator relative"; do
    # shellcheck disable=SC2086
    expect_exit 2 "$prtbake" builtin:box-on-plane --target-error 2% $flag --quiet -o bad.prts
    says "--target-error chooses the rays and the refinement: drop ${flag%% *}"
    test ! -e bad.prts
  done
  expect_exit 0 "$prtbake" builtin:box-on-plane --target-error 2% --threads 1 -o one.prts --stats one.json
  says "target error 2%: reached"
  expect_exit 0 "$prtbake" builtin:box-on-plane --target-error 0.02 --threads 2 --quiet -o two.prts
  cmp one.prts two.prts
  /usr/bin/python3 - <<'PY'
import json
s = json.load(open("one.json"))
t = s["target_error"]
assert t["target"] == 0.02 and t["met"] and t["reached"] <= 0.02 and t["limit"] is None, t
assert t["reached"] == s["error"]["transfer_rms"] > s["error"]["error_rms"] > 0, (t, s["error"])
assert s["error"]["truth_rays"] == 4 * t["rays_per_vertex"] == 4 * s["rays_per_vertex"], s
assert s["budget"] > s["triangles"] > 240, s
assert s["error"]["samples"] >= 8192 and s["triangles"] > 240, s
PY
  # --measure-rays measures against an independent truth and estimates the error against the converged one.
  expect_exit 2 "$prtbake" builtin:box-on-plane --rays 64 --measure-rays 256 --quiet -o bad.prts
  says "--measure-rays needs --measure"
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 64 --measure 2000 --quiet -o own.prts --stats own.json
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 64 --measure 2000 --measure-rays 1024 --quiet -o ind.prts \
    --stats ind.json
  /usr/bin/python3 - <<'PY'
import json
own, ind = (json.load(open(f))["error"] for f in ("own.json", "ind.json"))
assert "error_rms" not in own and ind["truth_rays"] == 1024, (own, ind)
assert 0 < ind["error_rms"] < ind["transfer_rms"], ind
PY
  # A target beyond the ray cap is refused before any bake, with the smallest the cap allows.
  expect_exit 2 "$prtbake" builtin:box-on-plane --target-error 0.001% --quiet -o far.prts
  says "beyond the cap of 1048576; the smallest target within it is about"
  test ! -e far.prts
  # A limit that stops it short is said, and the bake is still written.
  expect_exit 0 "$prtbake" builtin:box-on-plane --target-error 0.2% --min-edge 1 --threads 1 -o short.prts --stats short.json
  says "not reached"
  says "stopped short by what --min-edge and --max-depth keep from splitting"
  "$prts" verify short.prts
  /usr/bin/python3 -c "import json; t = json.load(open('short.json'))['target_error']; assert not t['met'] and t['limit'], t"
  ;;
texels)  # --texels bakes a 1.6 file whose lightmap prts renders; the same bytes on 1 and 2 threads; the input's own
  # lightmap coordinates are taken when they fit and refused (with a warning) when they overlap; bad combinations exit 2
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 64 --texels 128 --threads 1 --quiet --stats a.json --render a.png \
    -o a.prts
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 64 --texels 128 --threads 2 --quiet -o b.prts
  cmp a.prts b.prts
  test -s a.png
  expect_exit 0 "$prts" verify a.prts
  "$prts" info a.prts | contains "lightmap: 128 x 128 texels"
  # The lightmap as raw floats: 128 x 128 texels of 16 grey coefficients; a file without one is refused.
  expect_exit 0 "$prts" extract a.prts --lightmap -o m.raw
  test "$(stat -c %s m.raw)" -eq $((128 * 128 * 16 * 4))
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --quiet -o plain.prts
  expect_exit 2 "$prts" extract plain.prts --lightmap -o n.raw
  says "no lightmap"
  test ! -e n.raw
  /usr/bin/python3 -c "import json; t = json.load(open('a.json'))['texels']; assert t['coordinates'] == 'atlas' and t['traced'] == t['samples'] > 1000 and t['inside'] > 0, t"
  # Adaptive sampling traces fewer texels.
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 64 --texels 512 --texel-tolerance 0.05 --quiet --stats c.json -o c.prts
  /usr/bin/python3 -c "import json; t = json.load(open('c.json'))['texels']; assert t['traced'] < t['samples'] / 2, t"
  # Against the per-pixel reference the lightmap is what it is at the texel size: at 256 texels the box's
  # contact shadows hold, within half a percent of the reference's peak (the vertex bake: 3 %).
  expect_exit 0 "$prtbake" builtin:box-on-plane --rays 256 --texels 256 --quiet -o d.prts
  "$prts" render d.prts -o e.png --size 320x240 --view error --json --quiet >e.json
  /usr/bin/python3 -c "import json; e = json.load(open('e.json'))['error']; assert e['rmse'] < 0.005, e"
  # With a bounce, and with kept textures (the lightmap then leaves the albedo out, as the vertices do).
  expect_exit 0 "$prtbake" builtin:room --rays 32 --texels 64 --bounces 1 --quiet -o f.prts
  expect_exit 0 "$prts" verify f.prts
  expect_exit 0 "$prtbake" "$data/textured-boxes.glb" --keep-textures --rays 32 --texels 64 --quiet -o g.prts
  expect_exit 0 "$prts" verify g.prts
  expect_exit 0 "$prts" render g.prts -o g.png --size 160x120 --quiet
  # A glb's own lightmap coordinates: the exports of those bakes carry theirs (TEXCOORD_1 beside the
  # textured bake's TEXCOORD_0, whose checker repeats past [0, 1]; TEXCOORD_0 alone for the room), and a
  # bake of each takes them, with the atlas's charts.
  expect_exit 0 "$prts" export g.prts -o g.glb
  expect_exit 0 "$prtbake" g.glb --rays 16 --texels 64 --quiet --stats gg.json -o gg.prts
  /usr/bin/python3 -c "import json; t = json.load(open('gg.json'))['texels']; assert t['coordinates'] == 'input' and 'warnings' not in t, t"
  expect_exit 0 "$prts" export f.prts -o f.glb
  expect_exit 0 "$prtbake" f.glb --rays 16 --texels 64 --quiet --stats ff.json -o ff.prts
  /usr/bin/python3 -c "import json; t = json.load(open('ff.json'))['texels']; assert t['coordinates'] == 'input', t"
  # The input's own coordinates: a quad whose vt fill [0, 1]^2 without overlap.
  printf 'v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n' >q.obj
  expect_exit 0 "$prtbake" q.obj --rays 16 --texels 32 --quiet --stats q.json -o q.prts
  /usr/bin/python3 -c "import json; t = json.load(open('q.json'))['texels']; assert t['coordinates'] == 'input' and t['charts'] == 1, t"
  expect_exit 0 "$prtbake" q.obj --rays 16 --texels 32 --texel-uv atlas --quiet --stats r.json -o r.prts
  /usr/bin/python3 -c "import json; t = json.load(open('r.json'))['texels']; assert t['coordinates'] == 'atlas', t"
  printf 'v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/2\n' >o.obj
  expect_exit 0 "$prtbake" o.obj --rays 16 --texels 32 -o o.prts
  says "the input's lightmap coordinates are not used"
  expect_exit 2 "$prtbake" --texels 4 --quiet -o x.prts
  says "--texels"
  expect_exit 2 "$prtbake" --texels 64 --budget 500 --quiet -o x.prts
  says "texels keep the input's triangles"
  expect_exit 2 "$prtbake" --texels 64 --brdf ggx:0.5 --quiet -o x.prts
  says "cannot be glossy"
  expect_exit 2 "$prtbake" --texel-uv atlas --quiet -o x.prts
  says "need --texels"
  expect_exit 2 "$prtbake" --texels 64 --target-error 1% --quiet -o x.prts
  says "--target-error"
  test ! -e x.prts
  ;;
glossy)  # --brdf bakes a 1.4 file prts verifies, renders view-dependent and exports; bad spellings and combinations exit 2
  expect_exit 0 "$prtbake" builtin:sphere-on-plane --rays 32 --budget 2000 --brdf ggx:0.6 --specular 0.5,0.5,0.5 \
    --cluster-vertices 400 --threads 1 --quiet --stats a.json --render a.png -o a.prts
  expect_exit 0 "$prtbake" builtin:sphere-on-plane --rays 32 --budget 2000 --brdf ggx:0.6 --specular 0.5,0.5,0.5 \
    --cluster-vertices 400 --threads 2 --quiet -o b.prts
  cmp a.prts b.prts
  test -s a.png
  expect_exit 0 "$prts" verify a.prts
  "$prts" info a.prts | contains "glossy: ggx"
  "$prts" info --json a.prts | contains '"cpca_clusters"'
  /usr/bin/python3 -c "import json; g = json.load(open('a.json'))['glossy']; assert g['brdf'] == 'ggx' and g['cpca_error'] <= g['cpca_target_error'], g"
  # Two views: the highlight moves with the camera; the reference integrates the lobe.
  expect_exit 0 "$prts" render a.prts -o v1.png --size 160x120 --camera 2,1.5,2.5,0,0.4,0,0,1,0
  expect_exit 0 "$prts" render a.prts -o v2.png --size 160x120 --camera -2.5,1.2,1.5,0,0.4,0,0,1,0
  ! cmp -s v1.png v2.png
  expect_exit 0 "$prts" render a.prts -o e.png --size 160x120 --view error --lobe-samples 64 --json --quiet
  expect_exit 0 "$prts" export a.prts -o a.ply
  head -c 4000 a.ply | contains "property float m135"
  expect_exit 2 "$prts" compare a.prts a.prts -o c.png
  says "prts render --view error shows a glossy"
  test ! -e c.png
  # A sharp lobe is warned about; a diffuse bake is unchanged by --brdf lambert.
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --brdf phong:64 -o c.prts
  says "sharper than the SH bands hold"
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --quiet -o d1.prts
  expect_exit 0 "$prtbake" builtin:sphere --rays 16 --brdf lambert --quiet -o d2.prts
  cmp d1.prts d2.prts
  expect_exit 2 "$prtbake" --brdf ggx:2 --quiet -o x.prts
  says "--brdf"
  expect_exit 2 "$prtbake" --brdf blinn --quiet -o x.prts
  says "--brdf"
  expect_exit 2 "$prtbake" --specular 0.5,0.5,0.5 --quiet -o x.prts
  says "need a glossy --brdf"
  expect_exit 2 "$prtbake" --glossy-score diffuse --quiet -o x.prts
  says "need a glossy --brdf"
  expect_exit 2 "$prtbake" --brdf ggx:0.5 --glossy-score bogus --quiet -o x.prts
  says "glossy-score"
  # Refined on the diffuse transfer alone, the same bake places its vertices elsewhere; both verify.
  expect_exit 0 "$prtbake" builtin:sphere-on-plane --rays 32 --budget 2000 --brdf ggx:0.6 --specular 0.5,0.5,0.5 \
    --cluster-vertices 400 --glossy-score diffuse --quiet --stats e.json -o e.prts
  expect_exit 0 "$prts" verify e.prts
  ! cmp -s a.prts e.prts
  /usr/bin/python3 -c "import json; assert json.load(open('a.json'))['glossy']['refined_on'] == 'exit'; assert json.load(open('e.json'))['glossy']['refined_on'] == 'diffuse'"
  expect_exit 2 "$prtbake" --brdf phong:8 --specular 2,0,0 --quiet -o x.prts
  says "--specular"
  # With bounces the matrices are per channel (GLOS version 2, a 1.5 file): same bytes on 1 and 2
  # threads, the per-channel matrices exported, and --glossy-score exit refused on the total transfer.
  for t in 1 2; do
    expect_exit 0 "$prtbake" builtin:room --rays 32 --budget 1200 --brdf phong:8 --bounces 1 --cpca-error 0.05 \
      --threads $t --quiet --stats b$t.json -o b$t.prts
  done
  cmp b1.prts b2.prts
  "$prts" info b1.prts | contains ".prts 1.5"
  "$prts" info --json b1.prts | contains '"matrix_form": "per-channel"'
  /usr/bin/python3 -c "import json; g = json.load(open('b1.json'))['glossy']; assert g['bounced_light_rays'] > 0, g"
  expect_exit 0 "$prts" verify b1.prts
  expect_exit 0 "$prts" export b1.prts -o b1.ply
  head -c 20000 b1.ply | contains "property float m767"
  head -c 400 b1.ply | contains "comment m: a full matrix per channel"
  expect_exit 0 "$prts" render b1.prts -o b.png --size 80x60 --view error --lobe-samples 16 --json --quiet
  expect_exit 2 "$prtbake" builtin:room --brdf phong:8 --bounces 1 --budget 800 --refine-on total --quiet -o x.prts
  says "needs the diffuse score"
  test ! -e x.prts
  ;;
glossy_material)  # --brdf material: glTF's metallic-roughness factors as GGX, OBJ's Ks and Ns as Phong, each vertex its own
  /usr/bin/python3 - "$data/textured-boxes.glb" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack_from("<I", b, 12)[0]
j, rest = json.loads(b[20:20 + n]), b[20 + n:]
j["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = 0.5
j["materials"][1]["pbrMetallicRoughness"].update(metallicFactor=1, roughnessFactor=0.6)
text = json.dumps(j).encode()
text += b" " * (-len(text) % 4)
open("metal.glb", "wb").write(struct.pack("<III", 0x46546C67, 2, 20 + len(text) + len(rest)) +
                              struct.pack("<II", len(text), 0x4E4F534A) + text + rest)
PY
  expect_exit 0 "$prtbake" metal.glb --brdf material --rays 32 --budget 2000 --quiet --stats g.json -o g.prts
  expect_exit 0 "$prts" verify g.prts
  expect_exit 0 "$prts" export g.prts -o g.ply
  # The metal box's F0 is its base colour and its roughness 0.6; the checker's F0 glTF's dielectric 0.04.
  /usr/bin/python3 - <<'PY'
import json, struct
assert json.load(open("g.json"))["glossy"]["brdf"] == "ggx"
b = open("g.ply", "rb").read()
end = b.index(b"end_header\n") + len(b"end_header\n")
header = b[:end].decode().split("\n")
count = int(next(l for l in header if l.startswith("element vertex")).split()[2])
floats = [l.split()[2] for l in header if l.startswith("property float")]
row = 4 * len(floats) + 3
at = lambda name: 4 * floats.index(name) + (3 if floats.index(name) >= 6 else 0)
spec = set()
for v in range(count):
    o = end + v * row
    spec.add(tuple(round(struct.unpack_from("<f", b, o + at(k))[0], 3) for k in ("f0_r", "f0_g", "f0_b", "brdf_parameter")))
assert (0.8, 0.3, 0.1, 0.6) in spec, spec
assert (0.04, 0.04, 0.04, 0.5) in spec, spec
PY
  printf 'newmtl shiny\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\nNs 12\n' >box.mtl
  printf 'mtllib box.mtl\nusemtl shiny\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n' >box.obj
  expect_exit 0 "$prtbake" box.obj --brdf material --rays 16 --quiet --stats o.json -o o.prts
  /usr/bin/python3 -c "import json; g = json.load(open('o.json'))['glossy']; assert g['brdf'] == 'phong', g"
  # Keeping the textures: the file holds materials and the glossy table, and the metal box's kept
  # base colour is its diffuse part (none: metallic 1).
  expect_exit 0 "$prtbake" metal.glb --brdf material --keep-textures --rays 32 --budget 2000 --quiet -o k.prts
  expect_exit 0 "$prts" verify k.prts
  "$prts" info k.prts | contains "materials:"
  "$prts" info k.prts | contains "glossy: ggx"
  expect_exit 0 "$prts" render k.prts -o k.png --size 80x60 --view error --lobe-samples 16 --json --quiet
  expect_exit 0 "$prts" export k.prts -o k.glb
  # Inputs without materials, or --specular with them, are refused by name.
  expect_exit 2 "$prtbake" builtin:sphere --brdf material --quiet -o x.prts
  says "no materials with a specular"
  expect_exit 2 "$prtbake" metal.glb --brdf material --specular 0.5,0.5,0.5 --quiet -o x.prts
  says "the materials give the specular"
  test ! -e x.prts
  ;;
*)
  echo "unknown case $case_name" >&2
  exit 2
  ;;
esac

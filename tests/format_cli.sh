#!/usr/bin/env bash
# CLI contract of the .prts outputs: run as `format_cli.sh CASE PRTBAKE PRTS`. Each case exits
# non-zero on failure; every failing command is checked for its exact exit code.
set -euo pipefail
case_name=$1 prtbake=$2 prts=$3
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
cd "$d"
bake() { "$prtbake" --rays 48 --quiet "$@"; }

case $case_name in
default_name)  # no -o: the input's stem + .prts in the current directory, and it verifies
  bake --budget 800
  test -s box-on-plane.prts
  "$prts" verify box-on-plane.prts
  "$prts" verify --json box-on-plane.prts | contains '"valid": true'
  ;;
info_json)
  bake builtin:sphere -o s.prts
  "$prts" info --json s.prts >info.json
  for key in '"version": "1.2"' '"light"' '"lmax": 3' '"bounces": 0' '"chunks"' '"bytes_per_vertex"' '"sh_error_bound"' '"crc32c"'; do
    grep -q "$key" info.json || { echo "info --json lacks $key" >&2; exit 1; }
  done
  "$prts" info s.prts | contains "bytes/vertex"
  ;;
sh_bytes_measured_on_request)  # CTAB's SH bytes: 0 (null in info) unless --measure-sh-bytes
  bake builtin:sphere -o plain.prts
  bake builtin:sphere -o measured.prts --measure-sh-bytes
  "$prts" info --json plain.prts | contains '"sh": null'
  "$prts" info plain.prts | contains "geometry and SH"
  "$prts" info --json measured.prts | contains '"sh_bytes": [1-9]'
  "$prts" info measured.prts | contains " SH + framing"
  ;;
verify_rejects_damage)  # one flipped byte in the middle: exit 2 and a message naming the chunk
  bake --budget 800 -o a.prts
  size=$(stat -c %s a.prts)
  cp a.prts b.prts
  printf '\x5a' | dd of=b.prts bs=1 seek=$((size / 2)) conv=notrunc status=none
  expect_exit 2 "$prts" verify b.prts
  says "chunk"
  head -c $((size - 100)) a.prts >c.prts
  expect_exit 2 "$prts" verify c.prts
  ;;
extract_draco_decoder)  # Debian's stock draco_decoder reads an extracted cluster
  bake --budget 3000 --cluster-vertices 400 -o a.prts
  "$prts" extract a.prts --cluster 0 -o c0.drc
  draco_decoder -i c0.drc -o c0.ply >/dev/null
  expected=$("$prts" info --json a.prts | tr -d ' \n' | sed -n 's/.*"clusters":\[{"vertices":\([0-9]*\).*/\1/p')
  grep -aq "^element vertex $expected\$" c0.ply
  expect_exit 2 "$prts" extract a.prts --cluster 9999 -o x.drc
  says "--cluster 9999"
  test ! -e x.drc
  ;;
export_matches_prtbake)  # prts export writes the PLY prtbake --export-ply writes (same layout and counts)
  bake --budget 2000 -o a.prts --export-ply direct.ply
  "$prts" export a.prts -o from_file.ply
  sed -n '1,/end_header/p' direct.ply | tr -d '\0' >h1
  sed -n '1,/end_header/p' from_file.ply | tr -d '\0' >h2
  diff h1 h2
  test "$(stat -c %s direct.ply)" -eq "$(stat -c %s from_file.ply)"
  ;;
no_partial_output)  # a failed or interrupted bake leaves no file under the final name
  expect_exit 2 bake -o missing-dir/x.prts
  "$prtbake" builtin:sphere-on-plane --rays 4096 --budget 200000 --quiet -o big.prts &
  pid=$!
  sleep 1
  kill -TERM $pid
  wait $pid || true
  test ! -e big.prts
  test -z "$(ls -A | grep -v '^missing-dir$' | grep -v '^err.txt$' || true)"
  ;;
bad_files)
  echo "not a prts file" >t.prts
  expect_exit 2 "$prts" info t.prts
  expect_exit 2 "$prts" verify /nonexistent.prts
  says "/nonexistent.prts"
  : >empty.prts
  expect_exit 2 "$prts" verify empty.prts
  ;;
render_outputs)  # requested sizes; PNG and EXR (readable by OpenEXR's exrheader); every view
  bake --budget 1000 -o a.prts
  "$prts" render a.prts -o r.png --size 123x77 --wireframe --quiet
  test "$(od -An -tx1 -j16 -N8 r.png | tr -d ' \n')" = "0000007b0000004d"  # IHDR width 123, height 77
  "$prts" render a.prts -o r.exr --size 64x40 --light-rotate 45,10 --quiet
  exrheader r.exr | contains "dataWindow.*(0 0) - (63 39)"
  "$prts" render a.prts -o ref.png --size 64x48 --reference --quiet
  "$prts" render a.prts -o e.png --size 64x48 --view error --json --quiet >e.json
  grep -q '"rmse"' e.json
  "$prts" render a.prts -o d.png --size 64x48 --view density --camera 3,3,3,0,0,0,0,1,0,35 --quiet
  for f in r.png ref.png e.png d.png; do test -s $f; done
  ;;
compare_json)  # the adaptive bake beats the uniform one against the shared reference
  bake --budget 2000 --uniform -o u.prts
  bake --budget 2000 -o a.prts
  "$prts" compare u.prts a.prts -o c.png --size 160x120 --json --quiet >c.json
  test -s c.png
  u=$(tr -d ' \n' <c.json | sed -n 's/.*"a":{[^}]*"error":{"rmse":\([0-9.e-]*\).*/\1/p')
  a=$(tr -d ' \n' <c.json | sed -n 's/.*"b":{[^}]*"error":{"rmse":\([0-9.e-]*\).*/\1/p')
  awk -v u="$u" -v a="$a" 'BEGIN { exit !(u > a && a > 0) }'
  ;;
verify_many)  # several files in one call: one verdict each, exit 2 if any is bad
  bake --budget 800 -o a.prts
  head -c 1000 a.prts >cut.prts
  "$prts" verify a.prts a.prts | contains "a.prts: valid"
  expect_exit 2 "$prts" verify --json a.prts cut.prts
  says "cut.prts"
  set +e
  "$prts" verify --json a.prts cut.prts 2>/dev/null >both.json
  set -e
  /usr/bin/python3 - both.json <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert [x["valid"] for x in r] == [True, False], r
assert r[1]["file"] == "cut.prts" and "truncated" in r[1]["error"], r
PY
  ;;
light_image)  # prts light --image: the map as a +x-centred lat-long EXR of the asked width
  "$prts" light sky --image sky.exr --image-width 64 >/dev/null
  exrheader sky.exr | contains "dataWindow (type box2i): (0 0) - (63 31)"
  expect_exit 2 "$prts" light sky --image sky.txt
  ;;
render_bad_args)
  bake -o a.prts
  for args in "--size 0x10" "--size abc" "--view bogus" "--camera 1,2,3" "--exposure -1" "--light-rotate x" \
              "--env constant:q"; do
    # shellcheck disable=SC2086
    expect_exit 2 "$prts" render a.prts -o x.png $args --quiet
    says "${args%% *}"
  done
  test ! -e x.png
  expect_exit 2 "$prts" export a.prts -o x.obj
  ;;
*)
  echo "unknown case $case_name" >&2
  exit 2
  ;;
esac

#!/usr/bin/env bash
# Interreflection, reproducible: the room with 0, 1 and 3 bounces beside the per-pixel reference
# with 3, the colour bleeding onto the floor, each bake's RMSE against its own bounced reference,
# and refining on the direct transfer against refining on the total (room and bunny). Writes
# docs/figures/bounce-*.png and docs/INTERREFLECTION.md. About five minutes on 2 cores.
#
#   bash bench/experiments/bounce_figures.sh [RAYS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin="$root/build/bin"
[ -x "$bin/prts" ] || { echo "build first: bash tools/test.sh" >&2; exit 1; }
rays=${1:-512}
size=480x360
camera=0,1,3.4,0,1,0,0,1,0,40 # just outside the room's opening, looking in
exposure=1.5                  # one exposure for every panel, so brightening shows
figures="$root/docs/figures"
work="$root/build/bounces"
mkdir -p "$figures" "$work"

# bake NAME INPUT BUDGET BOUNCES [FLAGS...]: the .prts, its stats, and its error against its own
# (bounced) reference as JSON.
bake() {
  local name=$1 input=$2 budget=$3 bounces=$4
  shift 4
  echo "$name" >&2
  "$bin/prtbake" "$input" --rays "$rays" --budget "$budget" --bounces "$bounces" --measure 20000 --quiet \
    -o "$work/$name.prts" --stats "$work/$name.stats.json" "$@"
  "$bin/prts" render "$work/$name.prts" --view error --size "$size" --camera "$camera" --quiet --json \
    -o "$work/$name.error.png" >"$work/$name.error.json"
}

for b in 0 1 3; do bake "room-b$b" builtin:room 30000 "$b"; done
bake room-b1-total builtin:room 30000 1 --refine-on total
bake room-b1-45k builtin:room 45000 1
for b in 0 1 3; do
  "$bin/prts" render "$work/room-b$b.prts" --size "$size" --camera "$camera" --exposure "$exposure" --quiet \
    -o "$figures/bounce-room-$b.png"
done
"$bin/prts" render "$work/room-b3.prts" --reference --size "$size" --camera "$camera" --exposure "$exposure" \
  --quiet -o "$figures/bounce-room-3-reference.png"
cp "$work/room-b3.error.png" "$figures/bounce-room-3-error.png"
for b in 0 1 3; do "$bin/prts" export "$work/room-b$b.prts" -o "$work/room-b$b.ply" >/dev/null; done

camera=10,9,17,0,3.2,0,0,1,0,38 # the bunny's, as in paper_figures.sh
bunny="$root/tests/data/bunny.obj"
bake bunny-b1 "$bunny" 30000 1 --ground
bake bunny-b1-total "$bunny" 30000 1 --ground --refine-on total
bake bunny-b1-45k "$bunny" 45000 1 --ground

/usr/bin/python3 - "$work" "$rays" "$size" "$(date -u +%Y-%m-%d)" "$(nproc)" >"$root/docs/INTERREFLECTION.md" <<'PY'
import json, struct, sys
work, rays, size, day, cores = sys.argv[1:]

def stats(name):
    s = json.load(open(f"{work}/{name}.stats.json"))
    e = json.load(open(f"{work}/{name}.error.json"))["error"]
    return s, e

def all_rays(s):
    """Every ray of the bake: transfer and refinement, the fit's, the bounce passes' (not --measure's)."""
    return s["rays_cast"] + s.get("least_squares", {}).get("rays_cast", 0) + sum(s["bounce"]["rays_cast"])

def floor_redness(name):
    """Red over green of t_0, over the floor's vertices within 0.6 of the red wall (x < -0.4)."""
    data = open(f"{work}/{name}.ply", "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    props = [l.split() for l in data[:end].decode().splitlines() if l.startswith("property") and "list" not in l]
    fmt = "<" + "".join("B" if p[1] == "uchar" else "f" for p in props)
    index = {p[2]: i for i, p in enumerate(props)}
    count = int(data[:end].decode().split("element vertex ")[1].split()[0])
    size = struct.calcsize(fmt)
    red = green = 0.0
    for v in range(count):
        row = struct.unpack_from(fmt, data, end + v * size)
        if row[index["ny"]] > 0.99 and abs(row[index["y"]]) < 1e-3 and row[index["x"]] < -0.4:
            red += row[index["t_r0"]]
            green += row[index["t_g0"]]
    return red / green

print("# Interreflection: the room with bounces, and where refinement looks")
print()
print(f"Made by `bash bench/experiments/bounce_figures.sh {rays}` ({day}, {cores} cores): {rays} rays per vertex, the")
print(f"defaults otherwise (sampled estimator, least-squares vertex values), the built-in sky, {size} pixels.")
print("Each error is against the bake's own per-pixel reference, which includes the file's bounces (one")
print("gather per pixel from the transfer through N - 1 bounces, docs/METHOD.md section 8), and against")
print("`--measure 20000` (the same truth at 20,000 points spread over the surface by area). Both are relative")
print("to the reference's peak. Seconds are the bake's wall time; rays are all of the bake's (transfer,")
print("refinement, fit and bounces; not the measurement's).")
print()
print("## Colour bleeding")
print()
print("| 0 bounces | 1 bounce | 3 bounces | reference, 3 bounces |")
print("|---|---|---|---|")
print("| ![0](figures/bounce-room-0.png) | ![1](figures/bounce-room-1.png) | ![3](figures/bounce-room-3.png) "
      "| ![reference](figures/bounce-room-3-reference.png) |")
print()
print("![error of 3 bounces against its reference](figures/bounce-room-3-error.png)")
print()
print("| bounces | triangles | floor red / green beside the red wall | RMSE (pixels) | max (pixels) "
      "| RMS (--measure) | bake s |")
print("|---|---|---|---|---|---|---|")
for b in (0, 1, 3):
    s, e = stats(f"room-b{b}")
    print(f"| {b} | {s['triangles']} | {floor_redness(f'room-b{b}'):.3f} | {e['rmse']:.3%} | {e['max']:.1%} | "
          f"{s['error']['radiance_rms']:.3%} | {s['seconds']['bake']:.1f} |")
print()
print("The floor's own albedo has red / green 0.725 / 0.71 = 1.021: without bounces its transfer keeps that")
print("ratio; each bounce adds the red wall's light.")
print()
print("## Refining on the direct transfer or on the total (1 bounce)")
print()
print("| scene | refined on | triangles | rays | bake s | RMSE (pixels) | max (pixels) | RMS (--measure) "
      "| max (--measure) |")
print("|---|---|---|---|---|---|---|---|---|")
for scene in ("room", "bunny"):
    for suffix, label in (("", "direct"), ("-total", "total"), ("-45k", "direct")):
        s, e = stats(f"{scene}-b1{suffix}")
        m = s["error"]
        print(f"| {scene} | {label} | {s['triangles']} | {all_rays(s) / 1e6:.1f} M | {s['seconds']['bake']:.1f} | "
              f"{e['rmse']:.3%} | {e['max']:.1%} | {m['radiance_rms']:.3%} | {m['radiance_max']:.1%} |")
PY
echo "wrote docs/INTERREFLECTION.md" >&2

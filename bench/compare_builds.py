#!/usr/bin/env python3
"""Two builds of prtbake against each other, interleaved so that both see the same machine state.

    python3 bench/compare_builds.py BEFORE_BUILD_DIR AFTER_BUILD_DIR [--mesh M ...] [--rounds N] [--json]

For each mesh (default: the bunny and the box scene) and each round, in turn for each build:

- `prtbench convergence --reference-rays 8192 --json`: the one-thread seconds to reach e = 2 % and 1 %
  (which include the fixed cost) and the bench's fixed cost (the bake's wall time minus its transfer node);
- `prtbake MESH --rays 16 --threads 1 --vertex-values point --stats`: the whole process's wall time and the
  stats' per-stage seconds, so the process's fixed cost (start-up, loading, the sky, the BVH, the light's
  projection, compression, writing) is its wall time minus the transfer stage.

Prints medians over the rounds and their ratios (after / before). With `--throughput`, instead, each round runs
`prtbench throughput --json` (one thread unless `--threads`) with each build in turn and prints the medians of
its ratios against raw Embree: the transfer stage, a bounce pass and (where the build has it) the measurement. Build directories are CMake build trees
with bin/prtbake and bin/prtbench (for example a `git worktree` of the earlier commit, built in Release).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def convergence(build, mesh):
    out = subprocess.run(
        [os.path.join(build, "bin", "prtbench"), "convergence", "--mesh", mesh, "--json", "--reference-rays", "8192"],
        capture_output=True, text=True, check=True).stdout
    j = json.loads(out)
    return {
        "seconds_to_2_percent": j["seconds_to_2_percent"],
        "seconds_to_1_percent": j["seconds_to_1_percent"],
        "bench_fixed_s": statistics.median(r["fixed_s"] for r in j["rows"]),
    }


def process(build, mesh, scratch):
    stats = os.path.join(scratch, "stats.json")
    cmd = [os.path.join(build, "bin", "prtbake"), mesh, "--rays", "16", "--threads", "1", "--vertex-values", "point",
           "-o", os.path.join(scratch, "out.prts"), "--quiet", "--stats", stats]
    start = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - start
    with open(stats) as f:
        seconds = json.load(f)["seconds"]
    row = {"process_s": wall, "process_fixed_s": wall - seconds["transfer"]}
    for stage in ("load", "bvh", "light", "transfer", "compress"):
        row[stage + "_s"] = seconds.get(stage, 0.0)
    return row


def throughput(build, mesh, threads):
    out = subprocess.run(
        [os.path.join(build, "bin", "prtbench"), "throughput", "--mesh", mesh, "--json", "--repeats", "2",
         "--threads", str(threads)], capture_output=True, text=True, check=True).stdout
    j = json.loads(out)
    return {key: j[key] for key in ("ratio", "bounce_ratio", "measure_ratio") if key in j}


def compare_throughput(args, meshes, builds):
    samples = {}
    for rnd in range(args.rounds):
        for mesh in meshes:
            print(f"compare_builds: throughput round {rnd + 1}/{args.rounds}, {os.path.basename(mesh)}",
                  file=sys.stderr)
            for name, build in builds.items():
                for key, value in throughput(build, mesh, args.threads).items():
                    samples.setdefault((mesh, name, key), []).append(value)
    result = {"before": args.before, "after": args.after, "rounds": args.rounds, "threads": args.threads,
              "meshes": {}}
    for mesh in meshes:
        keys = sorted({k for (m, _, k) in samples if m == mesh})
        result["meshes"][mesh] = {
            key: {name: statistics.median(samples[(mesh, name, key)]) if (mesh, name, key) in samples else None
                  for name in builds} for key in keys}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for mesh, rows in result["meshes"].items():
        print(f"{mesh}: against raw Embree on the same rays, {args.threads} thread(s), medians of {args.rounds} "
              "rounds")
        for key, r in rows.items():
            cells = "  ".join("    -   " if v is None else f"{v:8.3f}" for v in r.values())
            print(f"  {key:14s} before, after: {cells}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--mesh", action="append",
                        help="mesh (repeatable; default: tests/data/bunny.obj and builtin:box-on-plane)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--throughput", action="store_true",
                        help="compare prtbench throughput's ratios against raw Embree instead")
    parser.add_argument("--threads", type=int, default=1, help="threads for --throughput")
    args = parser.parse_args()
    meshes = args.mesh or [os.path.join(HERE, "..", "tests", "data", "bunny.obj"), "builtin:box-on-plane"]
    builds = {"before": args.before, "after": args.after}
    if args.throughput:
        compare_throughput(args, meshes, builds)
        return
    samples = {}
    with tempfile.TemporaryDirectory() as scratch:
        for rnd in range(args.rounds):
            for mesh in meshes:
                print(f"compare_builds: round {rnd + 1}/{args.rounds}, {os.path.basename(mesh)}", file=sys.stderr)
                for name, build in builds.items():
                    for key, value in convergence(build, mesh).items():
                        samples.setdefault((mesh, name, key), []).append(value)
                for _ in range(5):  # the process is short: five runs per round, alternating builds
                    for name, build in builds.items():
                        for key, value in process(build, mesh, scratch).items():
                            samples.setdefault((mesh, name, key), []).append(value)
    result = {"before": args.before, "after": args.after, "rounds": args.rounds, "meshes": {}}
    for mesh in meshes:
        keys = sorted({k for (m, _, k) in samples if m == mesh})
        rows = {}
        for key in keys:
            b = statistics.median(samples[(mesh, "before", key)])
            a = statistics.median(samples[(mesh, "after", key)])
            rows[key] = {"before": b, "after": a, "ratio": a / b if b else None}
        result["meshes"][mesh] = rows
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for mesh, rows in result["meshes"].items():
        print(f"{mesh} (medians of {args.rounds} rounds; ratio = after / before)")
        for key, r in rows.items():
            ratio = "" if r["ratio"] is None else f"{r['ratio']:.2f}"
            print(f"  {key:22s} {r['before'] * 1000:9.1f} ms {r['after'] * 1000:9.1f} ms  {ratio}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Summarises bench/mpi_scaling.sh's runs and projects the bake to more ranks.

Usage: mpi_projection.py DIR   (DIR holds one2.*, two1.*, one1.*: stats JSON and "seconds peak_KiB" files)

The model, from the single-thread run's own parts (prtbake --stats, "seconds"):
  ray work R  = transfer + refine_transfer + fit_tracing (+ bounce, measure): split over the ranks;
  the rest S  = total - R: load, BVH build, refinement's scoring, splitting and queue, the fit's solve,
                compression and writing, which every rank does in full (or the first rank alone);
  exchanges C(P) = E * alpha * log2(P) + B * (P - 1) / P / beta for E exchanges of B result bytes, with
                alpha = 5 us latency and beta = 10 GB/s per rank (an InfiniBand EDR fabric; assumptions, not
                measurements: this machine has one node).
  T(P) = S + R / P + C(P); speedup T(1) / T(P); Amdahl's limit T(1) / S; the ranks at which S equals the
  split work, P* = R / S, are where the serial decisions take half of the time.
The ray work grows with the rays per vertex and the rest does not, so the projection is also given with R
scaled to 1024 rays per vertex (the bake's default)."""
import json
import math
import os
import sys

d = sys.argv[1]


def stats(name):
    with open(os.path.join(d, name + ".json")) as f:
        return json.load(f)


def timing(name):
    with open(os.path.join(d, name + ".time")) as f:
        wall, kib = f.read().split()[:2]
    return float(wall), int(kib) * 1024


one2, two1, one1 = stats("one2"), stats("two1"), stats("one1")
t12, m12 = timing("one2")
ranks = [timing(f"two1.{r}") for r in range(2)]
t21 = max(t for t, _ in ranks)
t11, m11 = timing("one1")
for a in (two1,):
    assert a["rays_cast"] == one2["rays_cast"] == one1["rays_cast"]

print(f"mesh: {one2['input']}, {one2['initial']['triangles']:,} -> {one2['triangles']:,} triangles in "
      f"{one2['rounds']} rounds, {one2['rays_per_vertex']} rays per vertex, {one2['rays_cast']:,} rays")
print(f"  1 process x 2 threads: {t12:7.1f} s, peak {m12 / 2**30:.2f} GiB")
print(f"  2 ranks   x 1 thread : {t21:7.1f} s, peak {max(m for _, m in ranks) / 2**30:.2f} GiB per rank "
      f"({', '.join(f'{m / 2**30:.2f}' for _, m in ranks)})")
print(f"  1 process x 1 thread : {t11:7.1f} s, peak {m11 / 2**30:.2f} GiB")
print(f"  ranks against threads: {t12 / t21:.3f} (2 threads' time over 2 ranks' time); "
      f"parallel efficiency of 2 ranks {t11 / (2 * t21):.1%}, of 2 threads {t11 / (2 * t12):.1%}")
x = two1["exchanges"]
per_round = x["bytes_received"] / max(1, two1["rounds"])
print(f"  exchanged by each rank: {x['count']:,} exchanges, {x['bytes_received'] / 2**20:.1f} MiB received "
      f"({per_round / 2**20:.2f} MiB per refinement round on average), {x['seconds']:.2f} s in them")

parts = ["load", "bvh", "transfer", "refine_transfer", "fit_tracing", "fit_solving", "compress"]
for name, run in (("1 process x 2 threads", one2), ("2 ranks x 1 thread", two1), ("1 process x 1 thread", one1)):
    print(f"  {name:21s}: " + ", ".join(f"{k} {run['seconds'].get(k, 0):.1f}" for k in parts))
s = one1["seconds"]
ray_parts = ["transfer", "refine_transfer", "fit_tracing", "bounce", "measure"]
R = sum(s.get(k, 0.0) for k in ray_parts)
T1 = s["bake"] + s.get("load", 0.0)
S = T1 - R
B = 2 * x["bytes_received"]  # what all the ranks' results add up to: each received half
E = x["count"]
print(f"  one thread: {T1:.1f} s = ray work {R:.1f} s ({R / T1:.1%}) + the rest {S:.1f} s "
      f"({', '.join(f'{k} {s[k]:.1f}' for k in ['load', 'bvh', 'scoring', 'splitting', 'queue', 'fit_solving', 'compress'] if k in s)})")
alpha, beta = 5e-6, 10e9


def project(R, label):
    print(f"  projected, {label}: Amdahl's limit {(S + R) / S:.0f}x, the serial part half of the time at "
          f"{R / S:.0f} ranks")
    for P in (1, 2, 8, 64, 512):
        C = 0 if P == 1 else E * alpha * math.log2(P) + B * (P - 1) / P / beta
        T = S + R / P + C
        print(f"    {P:4d} ranks: {T:8.1f} s, speedup {(S + R) / T:6.1f}x, efficiency {(S + R) / T / P:6.1%}, "
              f"exchanges {C:.2f} s")


project(R, f"{one1['rays_per_vertex']} rays per vertex as measured")
project(R * 1024 / one1["rays_per_vertex"], "ray work scaled to 1024 rays per vertex")

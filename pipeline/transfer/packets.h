// The one loop that owns a ray stage's rays. ForEachPacket takes the points a stage traces and a
// kernel that says what one direction's rays mean for them; it owns everything else:
//  - the block of points this process traces when the stage is distributed, and the gather of
//    every process's results at the end (core/distribution.h);
//  - the packets: kPacket neighbouring points (SpatialOrder) per group, so that one direction for
//    the group is one Embree packet of nearly parallel rays from nearby origins;
//  - the rays' origins (contact-robust, sectors.h) and directions (the context's shared set), and
//    which lanes cast at all (those above their point's horizon);
//  - per-thread scratch memory, parallel chunks of groups, ray counts and progress.
// A kernel sees each packet's directions in order and each point once at the end. Every stage
// that casts rays over the shared direction set is a kernel of this loop: the transfer
// (transfer.cpp: occlusion, with an optional gathered reflection), the bounce passes (bounce.cpp:
// nearest hits), and through TracePoints refinement's new vertices and midpoint samples, the
// least-squares samples and the error measurement.
//
// A point's result depends only on its own rays, taken in direction order, never on its packet,
// its lane, its process or the thread that traced it: so the output is the same bits for any
// thread count, process count or batch order (tested per kernel against a one-ray-at-a-time
// path).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <concepts>
#include <span>
#include <string_view>
#include <vector>

#include "pipeline/core/distribution.h"
#include "pipeline/core/progress.h"
#include "pipeline/transfer/context.h"
#include "pipeline/transfer/spatial_order.h"

namespace prt {

// The points a ray stage traces: 3 floats each of position and unit normal, and their sectors
// (null: none, every ray from p + offset * n).
struct PointSet {
  std::span<const float> positions, normals;
  const PointSectors* sectors = nullptr;
  size_t size() const { return positions.size() / 3; }
};

// How one call of a ray stage runs, beside the bake-wide context: over which processes, and
// where its progress goes.
struct StageCall {
  // Set: this process traces its block of the points and receives the others' results.
  Distribution* distribution = nullptr;
  ProgressFn progress = {};
  std::string_view label = "transfer";  // the stage's name in progress reports
};

// `call` for one part of a stage that runs in parts (chunks of samples, of vertices): its progress
// counted from `done` of the stage's `total` points, under `label`.
inline StageCall PartCall(const StageCall& call, size_t done, size_t total, std::string_view label) {
  StageCall part{.distribution = call.distribution, .label = label};
  if (call.progress)
    part.progress = [progress = call.progress, done, total](std::string_view name, size_t now, size_t) {
      progress(name, done + now, total);
    };
  return part;
}

// One direction j of one packet, as the driver hands it to a kernel. Lanes [0, lanes) hold the
// packet's points; the rest are empty (cosine 0, never active).
struct PacketDirection {
  static constexpr size_t kLanes = RayScene::kPacket;
  size_t j = 0;
  size_t lanes = 0;
  float cosine[kLanes] = {};  // n_i . w_j
  // A ray is cast for lane i: its direction is above the point's horizon (cosine > 0) and the
  // kernel casts rays at all. `origin` is set for active lanes only.
  bool active[kLanes] = {};
  bool any = false;
  float origin[3][kLanes] = {}, dir[3][kLanes] = {};

  // The queries a kernel makes for the active lanes, counted as the stage's rays.
  void Occluded(const RayScene& scene, bool occluded[kLanes]) {
    scene.Occluded8(active, origin, dir, 0.0f, occluded);
    Count();
  }
  void Intersect(const RayScene& scene, Hit hits[kLanes]) {
    scene.Intersect8(active, origin, dir, 0.0f, hits);
    Count();
  }
  size_t cast = 0;  // rays cast by this task so far

 private:
  void Count() {
    for (size_t i = 0; i < kLanes; ++i) cast += active[i];
  }
};

// What ForEachPacket asks of a kernel (a class with these members):
//   using Scratch = ...;                         per-thread working memory
//   Scratch MakeScratch() const;                 one per thread, made on its first packet
//   bool CastsRays() const;                      false: no lane is ever active (unshadowed transfer)
//   void Begin(Scratch&, std::span<const uint32_t> points) const;   a packet's points, before its
//                                                                    first direction
//   void Direction(Scratch&, PacketDirection&) const;   every direction of the set, in order
//   void Finish(Scratch&, size_t lane, uint32_t point) const;       each point after the last
//                                                                    direction: writes its result
// A kernel writes point p's result, and only that, at results + p * item_bytes.
template <class K>
concept PacketKernel = requires(const K& k, typename K::Scratch& s, PacketDirection& d,
                                std::span<const uint32_t> points) {
  { k.MakeScratch() } -> std::same_as<typename K::Scratch>;
  { k.CastsRays() } -> std::same_as<bool>;
  k.Begin(s, points);
  k.Direction(s, d);
  k.Finish(s, size_t(0), uint32_t(0));
};

// Runs `kernel` over `points` (this process's block of them when distributed), then shares the
// results, `item_bytes` per point at `results`, so that every process holds all of them.
// Returns the rays every process cast.
template <PacketKernel Kernel>
uint64_t ForEachPacket(const TransferContext& ctx, const PointSet& points, const StageCall& call,
                       const Kernel& kernel, void* results, size_t item_bytes) {
  constexpr size_t kLanes = PacketDirection::kLanes, kChunk = 8;  // groups per task
  const size_t count = points.size();
  // Distributed, blocks are index ranges of the results, so packets keep the points' own order.
  const std::vector<uint32_t> order =
      call.distribution ? IdentityOrder(count) : SpatialOrder(points.positions);
  const Block own = OwnBlock(call.distribution, count, kLanes);
  const size_t first_group = own.lo / kLanes, groups = (own.hi + kLanes - 1) / kLanes;
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  const bool casts = kernel.CastsRays();
  tbb::enumerable_thread_specific<typename Kernel::Scratch> scratch([&] { return kernel.MakeScratch(); });
  std::atomic<uint64_t> rays{0};
  std::atomic<size_t> done{0};
  tbb::parallel_for(
      tbb::blocked_range<size_t>(first_group, groups, kChunk), [&](const tbb::blocked_range<size_t>& range) {
        typename Kernel::Scratch& s = scratch.local();
        PacketDirection p;
        size_t traced = 0;
        for (size_t g = range.begin(); g != range.end(); ++g) {
          const size_t lo = g * kLanes, lanes = std::min(count, lo + kLanes) - lo;
          const std::span<const uint32_t> point(&order[lo], lanes);
          // RayOrigin's two steps, the first once per point: the same bits.
          SectorView view[kLanes] = {};
          float base[kLanes][3] = {}, normal[3][kLanes] = {};
          PacketBases(ctx, points.positions, points.normals, points.sectors, point, view, base);
          for (size_t i = 0; i < lanes; ++i)
            for (int a = 0; a < 3; ++a) normal[a][i] = points.normals[3 * size_t(point[i]) + a];
          p.lanes = lanes;
          kernel.Begin(s, point);
          for (size_t j = 0; j < n; ++j) {
            p.j = j;
            p.any = false;
            for (size_t i = 0; i < kLanes; ++i) {
              const float c = normal[0][i] * d.x[j] + normal[1][i] * d.y[j] + normal[2][i] * d.z[j];
              p.cosine[i] = i < lanes ? c : 0.0f;
              p.active[i] = casts && i < lanes && c > 0;
              p.any |= p.active[i];
              if (p.active[i]) {
                float o[3];
                StepIntoSector(ctx, base[i], view[i], j, o);
                for (int a = 0; a < 3; ++a) p.origin[a][i] = o[a];
              }
              p.dir[0][i] = d.x[j];
              p.dir[1][i] = d.y[j];
              p.dir[2][i] = d.z[j];
            }
            kernel.Direction(s, p);
          }
          for (size_t i = 0; i < lanes; ++i) kernel.Finish(s, i, point[i]);
          traced += lanes;
        }
        rays += p.cast;
        const size_t now = done += traced;
        if (call.progress) call.progress(call.label, now, own.size());
      });
  return ShareResults(call.distribution, results, count, item_bytes, kLanes, rays);
}

}  // namespace prt

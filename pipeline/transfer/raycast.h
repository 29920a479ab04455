// Embree behind a small RAII wrapper: build once from the SoA scene, then cast occlusion and
// closest-hit rays from any thread. No Embree header leaks out of raycast.cpp.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "prts/status.h"

namespace prt {

struct Hit {
  uint32_t triangle = UINT32_MAX;  // UINT32_MAX when nothing was hit
  float u = 0, v = 0;              // barycentrics of vertices 1 and 2 of the triangle
  float t = 0;
  bool hit() const { return triangle != UINT32_MAX; }
};

class RayScene {
 public:
  // Builds a bounding volume hierarchy over the triangles (robust, watertight traversal so rays
  // do not leak through shared edges). Positions are copied; the spans need not outlive the call.
  static Result<std::unique_ptr<RayScene>> Build(std::span<const float> positions,
                                                 std::span<const uint32_t> triangles);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  // True when the segment origin + t dir, t in [tnear, tfar], hits any triangle.
  bool Occluded(const float origin[3], const float dir[3], float tnear,
                float tfar = std::numeric_limits<float>::infinity()) const;
  // Occlusion of up to kPacket rays in one Embree packet query, each over [tnear, inf): lane i is
  // tested when active[i], and occluded[i] is set for it. Each lane gets the answer Occluded gives
  // for the same ray (tested); packets pay off when the rays are coherent (one direction from
  // neighbouring points).
  static constexpr int kPacket = 8;
  void Occluded8(const bool active[kPacket], const float origin[3][kPacket], const float dir[3][kPacket],
                 float tnear, bool occluded[kPacket]) const;
  // The closest triangle hit by origin + t dir, t >= tnear.
  Hit Intersect(const float origin[3], const float dir[3], float tnear) const;
  // Closest hits of up to kPacket rays in one packet query, each over [tnear, inf): lane i is
  // traced when active[i], else hits[i] is no hit.
  void Intersect8(const bool active[kPacket], const float origin[3][kPacket], const float dir[3][kPacket],
                  float tnear, Hit hits[kPacket]) const;

 private:
  RayScene() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prt

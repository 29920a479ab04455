// Where rays start: contact-robust origins.
//
// A vertex's value should be the limit of its own surface's transfer as a point on its adjacent
// faces approaches it, because that is what the interpolation across those faces has to match.
// The vertex position itself can lie on another surface: a wall standing on a floor, two walls
// meeting in a corner. A ray from there (or from there moved along the normal only, which slides
// along the floor) hits the other surface at t = 0 in every direction, and the vertex turns black.
//
// So a ray starts at p + offset * n + s, where s moves the origin a little *into one of the
// point's adjacent faces*. A point's neighbourhood on its own surface is described by sectors
// (PointSectors): for a mesh vertex, one per incident face, weighted by the face's corner angle,
// pointing at the face's centroid; for a point on an edge (a midpoint sample, a vertex made by a
// split), the same for the faces a split there makes (two per triangle on the edge). Each
// direction j of the shared set starts in the sector its fixed number u_j in [0, 1) (the base-2
// radical inverse of j) falls into by cumulative weight. The estimate is therefore the average of the
// one-sided limits over a small disc around the point on its own surface:
//  - a wall vertex on a floor starts above the floor, so the floor blocks exactly the lower half
//    of its hemisphere (t0 = rho Y0 / 2, tested), and a wall vertex in a corner of two walls and
//    the floor keeps a quarter (t0 = rho Y0 / 4, tested);
//  - where the one-sided limits disagree (a floor vertex on the edge of a box's footprint: dark
//    under the box, half-lit outside) the value is their angle-weighted mean, the best single
//    value for the faces on both sides (docs/METHOD.md section 6);
//  - where nothing is near, every origin sees the same scene and the result is the same as from
//    p + offset * n (the furnace stays exact).
// The tangent step is at most offset / 2, and at most a quarter of the way to the sector's target
// point, so it stays inside the face however small it is; the normal step of `offset` then clears
// the face itself, and with it the faces next to it on a convex crease of up to 60 degrees.
//
// Points inside a triangle (measurement samples, the reference's pixels) have no sector: their
// origin is p + offset * n, the limit being the value at the point itself.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/core/scene.h"

namespace prt {

// Sectors of many points, flat: point i's are [begin[i], begin[i + 1]).
struct PointSectors {
  std::vector<uint32_t> begin = {0};
  std::vector<float> step;        // 3 per sector: the tangent step s into the sector
  std::vector<float> cumulative;  // per sector: the point's weight up to and including it; its last is 1

  size_t points() const { return begin.size() - 1; }
  // Appends a point's sector: the step into it (already scaled) and its weight (> 0).
  void Add(const float step_into[3], float weight);
  // Ends the current point (which may have no sector at all), normalising its weights.
  void EndPoint();
};

// The step into a sector from `p` towards `target`, for ray offset `offset`: along the direction to
// the target, offset / 2 long but no more than a quarter of the distance.
void SectorStep(const float p[3], const float target[3], float offset, float step[3]);

// One point's sectors (count 0: none).
struct SectorView {
  const float* step = nullptr;
  const float* cumulative = nullptr;
  uint32_t count = 0;
};
inline SectorView ViewOf(const PointSectors& s, size_t point) {
  const uint32_t b = s.begin[point];
  return {s.step.data() + 3 * size_t(b), s.cumulative.data() + b, s.begin[point + 1] - b};
}

// The sectors of vertices [first, scene.vertex_count()): one per incident face, towards its
// centroid, weighted by the corner angle.
PointSectors VertexSectors(const Scene& scene, size_t first, float offset);

// The sectors of `points` of `all`, in that order, as copied: point i of the result is points[i].
PointSectors PickSectors(const PointSectors& all, std::span<const uint32_t> points);

// Appends to the current point of `sectors` the sector of the triangle (p, q, r) at its corner p:
// towards the centroid, weighted by the angle at p; nothing if that angle is 0.
void AddCornerSector(const float p[3], const float q[3], const float r[3], float offset,
                     PointSectors& sectors);

// The sectors of a point m on the edge (a, b), for the triangle (a, b, c) on it: the corners at m
// of the two triangles a split at m makes, (a, m, c) and (m, b, c), so that a midpoint sample has
// the sectors its vertex has right after the split.
void AddEdgeSectors(const float m[3], const float a[3], const float b[3], const float c[3], float offset,
                    PointSectors& sectors);

}  // namespace prt

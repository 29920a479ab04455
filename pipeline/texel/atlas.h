// Lightmap coordinates: where each triangle of a scene lies in an N x N lightmap.
//
// Lightmap coordinates (s, t) run over [0, 1]^2 with (0, 0) at the image's top-left corner (glTF's
// texture convention) and t growing down the rows; texel (i, j) (column i, row j) covers
// [i / N, (i + 1) / N] x [j / N, (j + 1) / N] and its centre is ((i + 0.5) / N, (j + 0.5) / N).
//
// An atlas comes from the input's own coordinates when they are usable (CheckInputLightmap), else
// from MakeAtlas: charts grown over neighbouring triangles whose normals stay within a cone of the
// chart's first one, each projected onto the plane facing that first normal (so no triangle flips,
// and a flat chart has no stretch at all), turned to its principal axes, and packed on shelves at
// the one texel density that fills the map, with a gutter around each. A chart whose projection
// folds over itself (found by rasterising it) is grown again with a narrower cone, down to single
// triangles, so the result never overlaps. Edges that are not shared by exactly two triangles
// (boundaries, non-manifold fans) and creases beyond the cone end charts; nothing is refused for
// its connectivity.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "pipeline/core/scene.h"

namespace prt {

// The lightmap sizes a bake accepts (texels along an edge).
inline constexpr uint32_t kMinLightmapSize = 8, kMaxLightmapSize = 8192;
// Lightmap coordinates are stored as 16-bit codes, s = code / kLightmapCodeMax (prts/format.h,
// FORMAT.md's LMAP): the atlas puts every corner on that grid, so that what is traced is what a
// runtime samples.
// Charts are this many texels apart at least: one ring of dilated texels around each chart
// (bilinear filtering reads a 2 x 2 neighbourhood) and one ring of slack for conservative coverage.
inline constexpr uint32_t kChartGutter = 2;
inline constexpr uint32_t kNoChart = 0xffffffffu;

struct LightmapAtlas {
  uint32_t size = 0;  // N
  // Per triangle, 6 floats: (s, t) of its three corners, on the 16-bit grid; occluder triangles 0.
  std::vector<float> corner_st;
  std::vector<uint32_t> chart;  // per triangle; kNoChart for occluders (not in the map)
  uint32_t charts = 0;
  bool from_input = false;  // the input's own coordinates
  // Texels covered (conservatively) by some triangle, over N^2.
  double utilisation = 0;
  // Stretch of the map against the surface: per triangle sqrt(surface area / (map area * density^2))
  // with the density that maps the whole surface onto the map's charts; 1 everywhere for an
  // unstretched map. Area-weighted mean and largest.
  double stretch_mean = 1, stretch_max = 1;
};

// Fails, naming the size and the range, unless `size` is a lightmap size a bake accepts.
Status CheckLightmapSize(uint32_t size);

// The map image of triangle t of `atlas`, in texels: its corners' (s, t) times the map's size.
void MapTriangle(const LightmapAtlas& atlas, size_t t, double p[3][2]);

// Twice the signed area of the map triangle (a, b, c): positive when it turns counter-clockwise in
// (s, t), 0 when degenerate.
inline double TwiceSignedArea(const double a[2], const double b[2], const double c[2]) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// Whether `corner_st` (6 floats per triangle of `scene`, lightmap coordinates as above) can serve as
// the atlas at `size`: every coordinate in [0, 1], every non-occluder triangle of non-zero map area,
// no texel centre covered by two triangles. Fails saying which triangle breaks which rule. On
// success the atlas has those coordinates (snapped onto the 16-bit grid) with charts found from
// their connectivity.
Result<LightmapAtlas> CheckInputLightmap(const Scene& scene, std::span<const float> corner_st, uint32_t size);

// An atlas for the non-occluder triangles of `scene` at `size` texels, as described above.
// Deterministic: the same scene gives the same atlas on any thread count.
Result<LightmapAtlas> MakeAtlas(const Scene& scene, uint32_t size);

// The corners' coordinates of the scene's own lightmap_uv (6 floats per triangle); empty without.
std::vector<float> CornerCoordinates(const Scene& scene);

// `scene` with one vertex per vertex and chart of `atlas` (its copies along chart seams), each with
// its lightmap_uv; source[v] is the input vertex of new vertex v. Vertices of occluder triangles get
// lightmap coordinates (0, 0). Triangles keep their order, so a RayScene over either answers for both.
Scene SplitAlongCharts(const Scene& scene, const LightmapAtlas& atlas, std::vector<uint32_t>& source);

// Calls visit(i, j, b0, b1, b2) for each texel centre (i, j) that lies inside the map triangle
// (a, b, c) (coordinates in texels, not in [0, 1]), with the centre's barycentrics; a centre on an
// edge counts for exactly one of two triangles that share the edge (a top-left rule), so a map
// without overlaps visits every centre at most once.
template <class Visit>
void ForEachCentre(const double a[2], const double b[2], const double c[2], uint32_t size, Visit&& visit);

// The charts' overlap in `atlas`: the texel centres that two of its triangles cover (0 for a valid
// atlas). Used by tests and by the checks above.
size_t CountOverlaps(const Scene& scene, const LightmapAtlas& atlas);

// --- implementation of the template ---

template <class Visit>
void ForEachCentre(const double a[2], const double b[2], const double c[2], uint32_t size, Visit&& visit) {
  // Orient counter-clockwise in (s, t) so that the edge functions are positive inside.
  const double* p[3] = {a, b, c};
  double area = TwiceSignedArea(a, b, c);
  if (area == 0 || !(std::abs(area) < 1e30)) return;
  if (area < 0) std::swap(p[1], p[2]), area = -area;
  double lo[2], hi[2];
  for (int k = 0; k < 2; ++k) {
    lo[k] = std::min({p[0][k], p[1][k], p[2][k]});
    hi[k] = std::max({p[0][k], p[1][k], p[2][k]});
  }
  const auto first = [&](double x) { return int64_t(std::max(0.0, std::ceil(x - 0.5))); };
  const auto last = [&](double x) { return int64_t(std::min(double(size) - 1, std::floor(x - 0.5))); };
  // Edge e runs from p[e] to p[e+1]; a centre exactly on it belongs to this triangle when the edge
  // is a top or left edge (the usual rule), so two triangles sharing it do not both count it.
  double ex[3], ey[3];
  bool owns[3];
  for (int e = 0; e < 3; ++e) {
    const double* u = p[e];
    const double* v = p[(e + 1) % 3];
    ex[e] = v[0] - u[0], ey[e] = v[1] - u[1];
    owns[e] = ey[e] < 0 || (ey[e] == 0 && ex[e] > 0);
  }
  for (int64_t j = first(lo[1]); j <= last(hi[1]); ++j)
    for (int64_t i = first(lo[0]); i <= last(hi[0]); ++i) {
      const double x = double(i) + 0.5, y = double(j) + 0.5;
      double w[3];
      bool inside = true;
      for (int e = 0; e < 3 && inside; ++e) {
        const double* u = p[e];
        w[(e + 2) % 3] = ex[e] * (y - u[1]) - ey[e] * (x - u[0]);
        inside = w[(e + 2) % 3] > 0 || (w[(e + 2) % 3] == 0 && owns[e]);
      }
      if (!inside) continue;
      double bary[3] = {w[0] / area, w[1] / area, w[2] / area};
      // Back to the caller's corner order.
      if (p[1] != b) std::swap(bary[1], bary[2]);
      visit(uint32_t(i), uint32_t(j), bary[0], bary[1], bary[2]);
    }
}

}  // namespace prt

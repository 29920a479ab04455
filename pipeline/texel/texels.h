// Transfer in lightmap texels: which texels a mesh covers, the surface point each one stands for,
// their transfer, and the gutters filled so that bilinear filtering never reads an empty texel.
//
// Coverage is conservative: a texel belongs to the map when its square overlaps some triangle's map
// triangle by any area, so texels that straddle triangle and chart borders hold a value too. Its
// surface point is the point of the nearest such triangle (distance in the map; the lower triangle id
// on a tie) closest to the texel's centre: the centre itself when a triangle covers it, else the
// nearest point of the triangle's border. Rays leave the point as a vertex's do (sectors.h): from p
// plus the ray offset along the normal, and a point that was clamped onto a border also steps into
// its triangle, so that a texel on the foot of a wall does not start its rays inside the floor.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/texel/atlas.h"
#include "pipeline/transfer/packets.h"
#include "pipeline/transfer/sectors.h"

namespace prt {

// The covered texels of an atlas and their surface points, flat: sample k is texel texel[k]
// (row-major, j * N + i).
struct TexelSamples {
  uint32_t size = 0;
  std::vector<uint32_t> texel, triangle;
  std::vector<float> positions, normals, albedo;  // 3 per sample
  PointSectors sectors;                           // one per clamped sample, none for the others
  size_t size_samples() const { return texel.size(); }
};

// The samples of `atlas` over `scene` (whose triangles it maps), for ray offset `offset`.
TexelSamples CoverTexels(const Scene& scene, const LightmapAtlas& atlas, float offset);

// Which texels of a lightmap hold a value. kInside: traced, but its point lies inside closed
// geometry (InsideGeometry), where no view reaches it: a surface running under a box standing on
// it. Its traced value (black) would bleed into the lit texels beside it through bilinear filtering,
// so dilation replaces it with its held neighbours' mean where it has any, as it fills a gutter.
enum class TexelState : uint8_t { kEmpty = 0, kTraced = 1, kDilated = 2, kInside = 3 };

// The rays a texel's inside test casts, and the share of them that must meet a back face.
inline constexpr size_t kInsideRays = 32;
inline constexpr double kInsideShare = 0.5;

// Per point of `points`, 1 when more than kInsideShare of kInsideRays rays (the first directions of
// the context's set above the point's horizon, from the transfer's origins) meet the back of a
// triangle of `scene` (the context's ray scene's triangles): the point is enclosed by geometry. Adds
// the rays cast to `rays`. A single-sided surface above a point (a table top of one quad, seen from
// below) counts as a back face too, so such a point is taken for inside as well: model such
// surfaces closed, or they lose their shadow.
std::vector<uint8_t> InsideGeometry(const TransferContext& ctx, const Scene& scene, const PointSet& points,
                                    size_t& rays);

// An N x N lightmap of transfer vectors, row-major, `stride` floats per texel (Transfer's layout:
// channel, then coefficient).
struct Lightmap {
  uint32_t size = 0;
  int lmax = 0, channels = 0;
  std::vector<float> coeffs;
  std::vector<TexelState> state;
  size_t stride() const { return size_t(channels) * size_t(ShCoeffCount(lmax)); }
  const float* texel(size_t i) const { return coeffs.data() + i * stride(); }
  float* texel(size_t i) { return coeffs.data() + i * stride(); }
};

// A lightmap of `samples`' transfer (ctx.stride() floats per sample in `values`), every texel
// without a sample empty (zero).
Lightmap LightmapOf(const TransferContext& ctx, const TexelSamples& samples, std::span<const float> values);

// Fills `rings` rings of empty and inside texels around the held ones (traced or dilated), each with
// the mean of the texels it touches (8-neighbourhood) that held a value before its ring. With rings
// >= 1, bilinear filtering at any point of the map's triangles reads held texels only, or inside
// ones where no held texel is near.
void DilateGutters(Lightmap& map, int rings);

// The bilinear filter a runtime applies at (s, t) (clamped to the map's edges) into out[map.stride()].
void SampleLightmap(const Lightmap& map, double s, double t, float* out);

// How far the two sides of the atlas's chart seams disagree: at 8 points along every edge where two
// charts meet on a smooth surface (the same normals at both ends on both sides: one surface point,
// two places in the map), the lightmap sampled through either triangle's coordinates. RMS of the difference
// over RMS of the values (0 without seams), and the count of points.
struct SeamStats {
  double relative_rms = 0;
  size_t points = 0;
};
// A point of a seam as either side sees it: triangle and barycentrics of each side.
struct SeamPoint {
  uint32_t triangle[2];
  float barycentric[2][3];
};
// With `where`, also every point compared.
SeamStats MeasureSeams(const Scene& scene, const LightmapAtlas& atlas, const Lightmap& map,
                       std::vector<SeamPoint>* where = nullptr);

// How the texels are sampled: every covered texel traced (tolerance 0, the default), or adaptively,
// the seed paper's refinement moved into texture space. Adaptively, blocks of `coarse` x `coarse`
// texels on a lattice are traced at their corners first. A block whose corners and five test points
// (its edges' midpoints and its centre, the corners of its four children) are covered texels of one
// chart, none inside geometry, with no texel of another chart in it, is scored: the largest
// difference, over the test points, between the traced transfer and the corners' bilinear
// interpolation, relative to the largest transfer norm traced. A block scoring at most `tolerance`
// keeps that interpolation for its texels; the others split into their four children, whose
// corners are already traced, down to single texels. `budget` (0: none) is the most texels traced:
// once a level would pass it, the blocks that can be interpolated stop splitting, largest scores
// splitting first until it is spent; blocks that cannot (across chart borders, at the map's edge,
// beside an inside texel) are always traced to single texels.
struct TexelSampling {
  double tolerance = 0;
  size_t budget = 0;
  uint32_t coarse = 8;  // a power of two
  bool adaptive() const { return tolerance > 0 || budget > 0; }
};

// What a texel bake made besides the map.
struct TexelStats {
  size_t samples = 0;  // covered texels
  size_t traced = 0;   // of them traced (the others interpolated, with adaptive sampling)
  size_t inside = 0;   // of them inside closed geometry (TexelState::kInside)
  size_t rays = 0;     // the transfer's and the inside test's
  uint32_t charts = 0;
  bool from_input = false;
  double utilisation = 0, stretch_mean = 1, stretch_max = 1;
  SeamStats seams;
};

// The texel stage: covers `atlas`, traces the samples' transfer as `sampling` says (with `gather`, the
// total: its last reflection gathered as a vertex's is), dilates the gutters by kChartGutter / 2
// rings and measures the seams. The same lightmap for any thread count.
Lightmap BakeTexels(const TransferContext& ctx, const Scene& scene, const LightmapAtlas& atlas,
                    const StageCall& call, const GatherSource* gather, TexelStats& stats,
                    const TexelSampling& sampling = {});

}  // namespace prt

#include "pipeline/texel/atlas.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

namespace prt {
namespace {

double Snap(double s) { return std::round(std::clamp(s, 0.0, 1.0) * kLightmapCodeMax) / kLightmapCodeMax; }

bool Mapped(const Scene& scene, size_t t) { return !scene.occluder_triangle(t); }

// The triangles an atlas maps (every one but the occluders'), in order.
std::vector<uint32_t> MappedTriangles(const Scene& scene) {
  std::vector<uint32_t> mapped;
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    if (Mapped(scene, t)) mapped.push_back(uint32_t(t));
  return mapped;
}

// One id per distinct position (compared bitwise), so that triangles split apart by their normals
// or texture coordinates still meet along their edges. Numbered in order of first vertex.
std::vector<uint32_t> PositionIds(const Scene& scene) {
  const size_t n = scene.vertex_count();
  std::vector<uint32_t> order(n), id(n);
  std::iota(order.begin(), order.end(), 0u);
  const auto key = [&](uint32_t v) {
    return std::array<float, 3>{scene.positions[3 * v], scene.positions[3 * v + 1],
                                scene.positions[3 * v + 2]};
  };
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
  for (size_t i = 0; i < n; ++i)
    id[order[i]] = i && key(order[i]) == key(order[i - 1]) ? id[order[i - 1]] : order[i];
  return id;
}

// Per mapped triangle and edge e (corners e, e + 1): the triangle across it when exactly two mapped
// triangles share the edge and `joins` accepts the pair, else kNoChart.
template <class Joins>
std::vector<uint32_t> Neighbours(const Scene& scene, const std::vector<uint32_t>& position, Joins&& joins) {
  struct Side {
    uint64_t key;
    uint32_t triangle;
    uint8_t edge;
  };
  std::vector<Side> sides;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (!Mapped(scene, t)) continue;
    for (uint8_t e = 0; e < 3; ++e) {
      const uint32_t a = position[scene.triangles[3 * t + e]],
                     b = position[scene.triangles[3 * t + (e + 1) % 3]];
      sides.push_back({PairKey(a, b), uint32_t(t), e});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& x, const Side& y) {
    return x.key != y.key             ? x.key < y.key
           : x.triangle != y.triangle ? x.triangle < y.triangle
                                      : x.edge < y.edge;
  });
  std::vector<uint32_t> across(3 * scene.triangle_count(), kNoChart);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    if (j - i == 2 && sides[i].triangle != sides[i + 1].triangle &&
        joins(sides[i].triangle, sides[i].edge, sides[i + 1].triangle, sides[i + 1].edge)) {
      across[3 * size_t(sides[i].triangle) + sides[i].edge] = sides[i + 1].triangle;
      across[3 * size_t(sides[i + 1].triangle) + sides[i + 1].edge] = sides[i].triangle;
    }
    i = j;
  }
  return across;
}

std::array<double, 3> UnitNormal(const Scene& scene, size_t t) {
  const uint32_t* c = &scene.triangles[3 * t];
  std::array<double, 3> n =
      TriangleNormal(&scene.positions[3 * c[0]], &scene.positions[3 * c[1]], &scene.positions[3 * c[2]]);
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x = len > 0 ? x / len : 0;
  return n;
}

double Dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// A chart as it is being packed: its triangles, their corners projected (6 doubles per triangle, in
// scene units, from the chart's lower corner), and its extent.
struct Chart {
  std::vector<uint32_t> triangles;
  std::vector<double> corners;
  double width = 0, height = 0;
};

// Grows charts over `triangles` (in order, each seeding a chart when no earlier one took it):
// neighbours join while their normal is within the cone of cosine `cone_cos` around the seed's.
std::vector<std::vector<uint32_t>> GrowCharts(const Scene& scene, std::span<const uint32_t> triangles,
                                              const std::vector<uint32_t>& across, double cone_cos,
                                              std::vector<uint32_t>& stamp, uint32_t round) {
  // stamp[t] == round: t is free in this round; round + 1: taken.
  for (uint32_t t : triangles) stamp[t] = round;
  std::vector<std::vector<uint32_t>> charts;
  std::vector<uint32_t> frontier;
  for (uint32_t seed : triangles) {
    if (stamp[seed] != round) continue;
    const std::array<double, 3> axis = UnitNormal(scene, seed);
    std::vector<uint32_t> chart = {seed};
    stamp[seed] = round + 1;
    frontier.assign(1, seed);
    while (!frontier.empty()) {
      const uint32_t t = frontier.back();
      frontier.pop_back();
      for (int e = 0; e < 3; ++e) {
        const uint32_t u = across[3 * size_t(t) + e];
        if (u == kNoChart || stamp[u] != round || Dot(UnitNormal(scene, u), axis) < cone_cos) continue;
        stamp[u] = round + 1;
        chart.push_back(u);
        frontier.push_back(u);
      }
    }
    std::sort(chart.begin(), chart.end());
    charts.push_back(std::move(chart));
  }
  return charts;
}

// Projects a chart onto the plane facing its first triangle's normal, turned to its principal axes
// (area-weighted covariance of the corners), from its lower corner.
Chart Project(const Scene& scene, std::vector<uint32_t> triangles) {
  Chart chart;
  const std::array<double, 3> n = UnitNormal(scene, triangles.front());
  // A tangent frame (u, v, n), u across the axis n is least along.
  const int least = std::abs(n[0]) <= std::abs(n[1]) && std::abs(n[0]) <= std::abs(n[2]) ? 0
                    : std::abs(n[1]) <= std::abs(n[2])                                   ? 1
                                                                                         : 2;
  std::array<double, 3> axis = {0, 0, 0};
  axis[size_t(least)] = 1;
  std::array<double, 3> u = {n[1] * axis[2] - n[2] * axis[1], n[2] * axis[0] - n[0] * axis[2],
                             n[0] * axis[1] - n[1] * axis[0]};
  const double ul = std::sqrt(Dot(u, u));
  for (double& x : u) x /= ul;
  const std::array<double, 3> v = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2],
                                   n[0] * u[1] - n[1] * u[0]};
  chart.corners.resize(6 * triangles.size());
  const float* origin = &scene.positions[3 * scene.triangles[3 * size_t(triangles.front())]];
  double sxx = 0, syy = 0, sxy = 0, sx = 0, sy = 0, weight = 0;
  for (size_t i = 0; i < triangles.size(); ++i) {
    const double area = TriangleArea(scene, triangles[i]);
    for (int k = 0; k < 3; ++k) {
      const float* p = &scene.positions[3 * scene.triangles[3 * size_t(triangles[i]) + k]];
      const std::array<double, 3> d = {double(p[0]) - origin[0], double(p[1]) - origin[1],
                                       double(p[2]) - origin[2]};
      const double x = Dot(d, u), y = Dot(d, v);
      chart.corners[6 * i + 2 * k] = x, chart.corners[6 * i + 2 * k + 1] = y;
      sx += area * x, sy += area * y, sxx += area * x * x, syy += area * y * y, sxy += area * x * y;
      weight += area;
    }
  }
  if (weight > 0) {
    sx /= weight, sy /= weight;
    const double cxx = sxx / weight - sx * sx, cyy = syy / weight - sy * sy, cxy = sxy / weight - sx * sy;
    const double angle = 0.5 * std::atan2(2 * cxy, cxx - cyy), c = std::cos(angle), s = std::sin(angle);
    for (size_t i = 0; i < chart.corners.size(); i += 2) {
      const double x = chart.corners[i], y = chart.corners[i + 1];
      chart.corners[i] = c * x + s * y, chart.corners[i + 1] = -s * x + c * y;
    }
  }
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (size_t i = 0; i < chart.corners.size(); ++i)
    lo[i % 2] = std::min(lo[i % 2], chart.corners[i]), hi[i % 2] = std::max(hi[i % 2], chart.corners[i]);
  for (size_t i = 0; i < chart.corners.size(); ++i) chart.corners[i] -= lo[i % 2];
  chart.width = hi[0] - lo[0], chart.height = hi[1] - lo[1];
  chart.triangles = std::move(triangles);
  return chart;
}

// A chart's slot on its shelf at density d (texels per scene unit): the chart at (x + 1.5, y + 1.5)
// inside a slot of ceil(extent * d) + 4 texels covers at most the slot's texels 1 .. size - 2, so two
// neighbouring slots leave kChartGutter free texels between their charts.
uint64_t SlotSize(double extent, double density) { return uint64_t(std::ceil(extent * density)) + 4; }

// Shelf packing in order of slot height: the slots' corners (2 per chart), or empty when the
// charts do not fit `size` at `density`.
std::vector<uint64_t> Pack(const std::vector<Chart>& charts, const std::vector<uint32_t>& by_height,
                           double density, uint32_t size) {
  std::vector<uint64_t> corner(2 * charts.size());
  uint64_t x = 0, y = 0, shelf = 0;
  for (uint32_t c : by_height) {
    const uint64_t w = SlotSize(charts[c].width, density), h = SlotSize(charts[c].height, density);
    if (w > size) return {};
    if (x + w > size) y += shelf, x = 0, shelf = 0;
    if (y + h > size) return {};
    corner[2 * size_t(c)] = x, corner[2 * size_t(c) + 1] = y;
    x += w;
    shelf = std::max(shelf, h);
  }
  return corner;
}

// The charts' triangles' coordinates in the map, packed at the highest density that fits.
Result<LightmapAtlas> PackCharts(const Scene& scene, std::vector<Chart>& charts, uint32_t size) {
  std::vector<uint32_t> by_height(charts.size());
  std::iota(by_height.begin(), by_height.end(), 0u);
  // Each chart laid with its longer side along the shelf keeps shelves low.
  for (Chart& c : charts)
    if (c.height > c.width) {
      for (size_t i = 0; i < c.corners.size(); i += 2) std::swap(c.corners[i], c.corners[i + 1]);
      std::swap(c.width, c.height);
    }
  std::stable_sort(by_height.begin(), by_height.end(),
                   [&](uint32_t a, uint32_t b) { return charts[a].height > charts[b].height; });
  double area = 0, extent = 0;
  for (const Chart& c : charts) area += c.width * c.height, extent = std::max(extent, c.width);
  // The density is bisected in log scale between one that surely fits (if anything does) and one
  // that surely does not (the charts' box area alone filling the map).
  double lo = 0, hi = area > 0 ? double(size) / std::sqrt(area) : double(size) / std::max(extent, 1e-30);
  if (extent > 0) hi = std::min(hi, double(size) / extent);
  std::vector<uint64_t> best = Pack(charts, by_height, 0, size);
  if (best.empty())
    return InvalidInput("a lightmap of " + std::to_string(size) + " x " + std::to_string(size) +
                        " texels cannot hold " + std::to_string(charts.size()) +
                        " charts with their gutters; raise --texels");
  for (int i = 0; i < 48; ++i) {
    const double mid = lo > 0 ? std::sqrt(lo * hi) : hi / 64;
    std::vector<uint64_t> placed = Pack(charts, by_height, mid, size);
    if (placed.empty())
      hi = mid;
    else
      lo = mid, best = std::move(placed);
    if (lo > 0 && hi / lo < 1 + 1e-6) break;
  }
  LightmapAtlas atlas;
  atlas.size = size;
  atlas.charts = uint32_t(charts.size());
  atlas.corner_st.assign(6 * scene.triangle_count(), 0.f);
  atlas.chart.assign(scene.triangle_count(), kNoChart);
  for (size_t c = 0; c < charts.size(); ++c) {
    const double x0 = double(best[2 * c]) + 1.5, y0 = double(best[2 * c + 1]) + 1.5;
    for (size_t i = 0; i < charts[c].triangles.size(); ++i) {
      const uint32_t t = charts[c].triangles[i];
      atlas.chart[t] = uint32_t(c);
      for (int k = 0; k < 3; ++k) {
        atlas.corner_st[6 * size_t(t) + 2 * k] =
            float(Snap((x0 + charts[c].corners[6 * i + 2 * k] * lo) / size));
        atlas.corner_st[6 * size_t(t) + 2 * k + 1] =
            float(Snap((y0 + charts[c].corners[6 * i + 2 * k + 1] * lo) / size));
      }
    }
  }
  return atlas;
}

// Fills utilisation and stretch; returns, per triangle, the first other triangle one of whose texel
// centres it shares (kNoChart: none).
std::vector<uint32_t> Survey(const Scene& scene, LightmapAtlas& atlas) {
  const size_t n = size_t(atlas.size);
  std::vector<uint32_t> owner(n * n, kNoChart), clash(scene.triangle_count(), kNoChart);
  std::vector<double> map_area(scene.triangle_count(), 0.0);
  size_t covered = 0;
  double surface = 0, map = 0;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (atlas.chart[t] == kNoChart) continue;
    double p[3][2];
    MapTriangle(atlas, t, p);
    ForEachCentre(p[0], p[1], p[2], atlas.size, [&](uint32_t i, uint32_t j, double, double, double) {
      uint32_t& o = owner[size_t(j) * n + i];
      if (o == kNoChart)
        o = uint32_t(t), ++covered;
      else if (clash[t] == kNoChart)
        clash[t] = o;
    });
    surface += TriangleArea(scene, t);
    map_area[t] = 0.5 * std::abs(TwiceSignedArea(p[0], p[1], p[2]));
    map += map_area[t];
  }
  atlas.utilisation = double(covered) / double(n * n);
  // The density that maps the whole surface onto the charts' area; stretch against it.
  const double density2 = surface > 0 ? map / surface : 1;
  double weighted = 0, largest = 0;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    // Unmapped, or snapped to nothing: no texel of its own.
    if (atlas.chart[t] == kNoChart || !(map_area[t] > 0)) continue;
    const double area = TriangleArea(scene, t);
    const double stretch = std::sqrt(area * density2 / map_area[t]);
    const double s = std::max(stretch, 1 / stretch);
    weighted += area * s;
    largest = std::max(largest, s);
  }
  atlas.stretch_mean = surface > 0 ? weighted / surface : 1;
  atlas.stretch_max = largest > 0 ? largest : 1;
  return clash;
}

}  // namespace

Status CheckLightmapSize(uint32_t size) {
  if (size < kMinLightmapSize || size > kMaxLightmapSize)
    return InvalidInput("a lightmap of " + std::to_string(size) + " texels: must be " +
                        std::to_string(kMinLightmapSize) + " to " + std::to_string(kMaxLightmapSize));
  return Status::Ok();
}

void MapTriangle(const LightmapAtlas& atlas, size_t t, double p[3][2]) {
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 2; ++a)
      p[k][a] = double(atlas.corner_st[6 * t + 2 * size_t(k) + size_t(a)]) * atlas.size;
}

Result<LightmapAtlas> MakeAtlas(const Scene& scene, uint32_t size) {
  PRT_RETURN_IF_ERROR(CheckLightmapSize(size));
  const std::vector<uint32_t> position = PositionIds(scene);
  const std::vector<uint32_t> across =
      Neighbours(scene, position, [](uint32_t, uint8_t, uint32_t, uint8_t) { return true; });
  const std::vector<uint32_t> mapped = MappedTriangles(scene);
  if (mapped.empty()) return InvalidInput("the scene has no triangles to map (all belong to occluders)");
  // Cones narrowing until no chart folds: 45, 25, 12 degrees, then every triangle alone.
  constexpr double kConeDegrees[] = {45, 25, 12, -1};
  std::vector<uint32_t> stamp(scene.triangle_count(), 0);
  std::vector<std::vector<uint32_t>> grown =
      GrowCharts(scene, mapped, across, std::cos(kConeDegrees[0] * M_PI / 180), stamp, 0);
  for (uint32_t round = 1;; ++round) {
    std::vector<Chart> charts;
    charts.reserve(grown.size());
    for (std::vector<uint32_t>& c : grown) charts.push_back(Project(scene, std::move(c)));
    PRT_ASSIGN_OR_RETURN(LightmapAtlas atlas, PackCharts(scene, charts, size));
    const std::vector<uint32_t> clash = Survey(scene, atlas);
    // Charts that fold over themselves grow again with the next cone; others stay.
    std::vector<uint8_t> folds(charts.size(), 0);
    bool any = false;
    for (size_t t = 0; t < clash.size(); ++t)
      if (clash[t] != kNoChart) folds[atlas.chart[t]] = 1, any = true;
    if (!any) return atlas;
    if (round >= std::size(kConeDegrees))
      return Internal("the atlas overlaps with every triangle its own chart (snapping to the 16-bit grid?)");
    grown.clear();
    const double cone = kConeDegrees[round];
    for (size_t c = 0; c < charts.size(); ++c) {
      if (!folds[c]) {
        grown.push_back(std::move(charts[c].triangles));
        continue;
      }
      std::vector<std::vector<uint32_t>> split = GrowCharts(
          scene, charts[c].triangles, across, cone < 0 ? 2.0 : std::cos(cone * M_PI / 180), stamp, 2 * round);
      for (std::vector<uint32_t>& s : split) grown.push_back(std::move(s));
    }
  }
}

Result<LightmapAtlas> CheckInputLightmap(const Scene& scene, std::span<const float> corner_st,
                                         uint32_t size) {
  PRT_RETURN_IF_ERROR(CheckLightmapSize(size));
  if (corner_st.size() != 6 * scene.triangle_count())
    return Internal("CheckInputLightmap: coordinates per corner");
  LightmapAtlas atlas;
  atlas.size = size;
  atlas.from_input = true;
  atlas.corner_st.assign(corner_st.size(), 0.f);
  atlas.chart.assign(scene.triangle_count(), kNoChart);
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (!Mapped(scene, t)) continue;
    for (int i = 0; i < 6; ++i) {
      const float s = corner_st[6 * t + size_t(i)];
      if (!(s >= 0 && s <= 1))
        return InvalidInput("triangle " + std::to_string(t) + ": lightmap coordinate " + std::to_string(s) +
                            " is outside [0, 1]");
      atlas.corner_st[6 * t + size_t(i)] = float(Snap(s));
    }
    const float* c = &atlas.corner_st[6 * t];
    const double a[2] = {c[0], c[1]}, b[2] = {c[2], c[3]}, d[2] = {c[4], c[5]};
    if (TwiceSignedArea(a, b, d) == 0)
      return InvalidInput("triangle " + std::to_string(t) + " has no area in the lightmap coordinates");
  }
  // Charts: triangles that share an edge with the same coordinates at both ends.
  const std::vector<uint32_t> position = PositionIds(scene);
  const auto st = [&](uint32_t t, int corner) {
    return std::array<float, 2>{atlas.corner_st[6 * size_t(t) + 2 * size_t(corner)],
                                atlas.corner_st[6 * size_t(t) + 2 * size_t(corner) + 1]};
  };
  const std::vector<uint32_t> across =
      Neighbours(scene, position, [&](uint32_t t, uint8_t e, uint32_t u, uint8_t f) {
        // The shared edge runs (e, e + 1) in t and the other way round in u, or the same way in a mesh
        // whose orientation flips across it.
        const auto a = st(t, e), b = st(t, (e + 1) % 3), c = st(u, f), d = st(u, (f + 1) % 3);
        return (a == d && b == c) || (a == c && b == d);
      });
  const std::vector<uint32_t> mapped = MappedTriangles(scene);
  std::vector<uint32_t> stamp(scene.triangle_count(), 0);
  const std::vector<std::vector<uint32_t>> charts = GrowCharts(scene, mapped, across, -2.0, stamp, 0);
  for (size_t c = 0; c < charts.size(); ++c)
    for (uint32_t t : charts[c]) atlas.chart[t] = uint32_t(c);
  atlas.charts = uint32_t(charts.size());
  const std::vector<uint32_t> clash = Survey(scene, atlas);
  for (size_t t = 0; t < clash.size(); ++t)
    if (clash[t] != kNoChart)
      return InvalidInput("triangles " + std::to_string(clash[t]) + " and " + std::to_string(t) +
                          " overlap in the lightmap coordinates");
  return atlas;
}

std::vector<float> CornerCoordinates(const Scene& scene) {
  std::vector<float> st;
  if (scene.lightmap_uv.size() != 2 * scene.vertex_count()) return st;
  st.reserve(2 * scene.triangles.size());
  for (uint32_t v : scene.triangles)
    st.insert(st.end(), &scene.lightmap_uv[2 * v], &scene.lightmap_uv[2 * v] + 2);
  return st;
}

Scene SplitAlongCharts(const Scene& scene, const LightmapAtlas& atlas, std::vector<uint32_t>& source) {
  Scene out = WithSceneFields(scene);
  out.object_occluder = scene.object_occluder;
  source.clear();
  // Per input vertex, its copies so far: (coordinates, new id), a short list.
  std::vector<std::vector<std::pair<std::array<float, 2>, uint32_t>>> copies(scene.vertex_count());
  out.triangles.reserve(scene.triangles.size());
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = scene.triangles[3 * t + size_t(k)];
      const std::array<float, 2> st = {atlas.corner_st[6 * t + 2 * size_t(k)],
                                       atlas.corner_st[6 * t + 2 * size_t(k) + 1]};
      uint32_t id = kNoChart;
      for (const auto& [at, copy] : copies[v])
        if (at == st) id = copy;
      if (id == kNoChart) {
        id = uint32_t(out.vertex_count());
        copies[v].emplace_back(st, id);
        source.push_back(v);
        AppendVertex(scene, v, out);
        out.lightmap_uv.resize(2 * out.vertex_count());  // the atlas's, over the input's own
        std::copy(st.begin(), st.end(), out.lightmap_uv.end() - 2);
      }
      out.triangles.push_back(id);
    }
  return out;
}

size_t CountOverlaps(const Scene& scene, const LightmapAtlas& atlas) {
  const size_t n = size_t(atlas.size);
  std::vector<uint8_t> count(n * n, 0);
  size_t overlaps = 0;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (atlas.chart[t] == kNoChart) continue;
    double p[3][2];
    MapTriangle(atlas, t, p);
    ForEachCentre(p[0], p[1], p[2], atlas.size, [&](uint32_t i, uint32_t j, double, double, double) {
      if (count[size_t(j) * n + i]++ == 1) ++overlaps;
    });
  }
  return overlaps;
}

}  // namespace prt

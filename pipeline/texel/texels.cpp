#include "pipeline/texel/texels.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numeric>

#include "pipeline/transfer/transfer.h"
#include "prts/lightmap.h"

namespace prt {
namespace {

// The point of triangle p (map coordinates, counter-clockwise or not) nearest q, as barycentrics,
// and its squared distance.
double ClosestPoint(const double p[3][2], const double q[2], double bary[3]) {
  const double area = TwiceSignedArea(p[0], p[1], p[2]);
  double w[3];
  bool inside = area != 0;
  for (int k = 0; k < 3 && inside; ++k) {
    const double* a = p[(k + 1) % 3];
    const double* b = p[(k + 2) % 3];
    w[k] = ((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])) / area;
    inside = w[k] >= 0;
  }
  if (inside) {
    for (int k = 0; k < 3; ++k) bary[k] = w[k];
    return 0;
  }
  double best = INFINITY;
  for (int e = 0; e < 3; ++e) {
    const double* a = p[e];
    const double* b = p[(e + 1) % 3];
    const double dx = b[0] - a[0], dy = b[1] - a[1], len2 = dx * dx + dy * dy;
    const double u = len2 > 0 ? std::clamp(((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len2, 0.0, 1.0) : 0.0;
    const double x = a[0] + u * dx - q[0], y = a[1] + u * dy - q[1], d2 = x * x + y * y;
    if (d2 < best) {
      best = d2;
      bary[e] = 1 - u, bary[(e + 1) % 3] = u, bary[(e + 2) % 3] = 0;
    }
  }
  return best;
}

// Whether the texel square [i, i + 1] x [j, j + 1] and triangle p share some area: separating axes
// are the square's two (the bounding boxes) and the triangle's three edge normals.
bool Overlaps(const double p[3][2], double i, double j) {
  const double area = TwiceSignedArea(p[0], p[1], p[2]);
  if (area == 0) return false;
  const double sign = area > 0 ? 1 : -1;
  for (int e = 0; e < 3; ++e) {
    const double* a = p[e];
    const double* b = p[(e + 1) % 3];
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    // The largest edge function over the square's corners; <= 0: the square is outside this edge.
    double most = -INFINITY;
    for (int c = 0; c < 4; ++c) {
      const double x = i + (c & 1), y = j + (c >> 1);
      most = std::max(most, sign * (dx * (y - a[1]) - dy * (x - a[0])));
    }
    if (most <= 0) return false;
  }
  return true;
}

}  // namespace

TexelSamples CoverTexels(const Scene& scene, const LightmapAtlas& atlas, float offset) {
  const size_t n = atlas.size;
  // Per texel the nearest triangle so far: squared distance and id, compared as a pair.
  std::vector<double> distance(n * n, INFINITY);
  std::vector<uint32_t> owner(n * n, kNoChart);
  std::vector<float> bary(3 * n * n);
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (atlas.chart[t] == kNoChart) continue;
    double p[3][2], lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    MapTriangle(atlas, t, p);
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], p[k][a]), hi[a] = std::max(hi[a], p[k][a]);
    const auto first = [&](double x) { return size_t(std::clamp(std::floor(x), 0.0, double(n - 1))); };
    for (size_t j = first(lo[1]); j <= first(hi[1]); ++j)
      for (size_t i = first(lo[0]); i <= first(hi[0]); ++i) {
        if (!Overlaps(p, double(i), double(j))) continue;
        const double centre[2] = {double(i) + 0.5, double(j) + 0.5};
        double b[3] = {1, 0, 0};
        const double d = ClosestPoint(p, centre, b);
        const size_t x = j * n + i;
        if (d < distance[x] || (d == distance[x] && t < owner[x])) {
          distance[x] = d, owner[x] = uint32_t(t);
          for (int k = 0; k < 3; ++k) bary[3 * x + size_t(k)] = float(b[k]);
        }
      }
  }
  TexelSamples samples;
  samples.size = atlas.size;
  for (size_t x = 0; x < n * n; ++x) {
    if (owner[x] == kNoChart) continue;
    const uint32_t t = owner[x];
    samples.texel.push_back(uint32_t(x));
    samples.triangle.push_back(t);
    const float* b = &bary[3 * x];
    float position[3], normal[3], albedo[3];
    SurfaceAttributes(scene, t, b, position, normal, albedo);
    samples.positions.insert(samples.positions.end(), position, position + 3);
    samples.normals.insert(samples.normals.end(), normal, normal + 3);
    samples.albedo.insert(samples.albedo.end(), albedo, albedo + 3);
    if (distance[x] > 0) {
      // On the triangle's border: into the triangle, towards its centroid.
      float centroid[3] = {0, 0, 0}, step[3];
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a)
          centroid[a] += scene.positions[3 * scene.triangles[3 * t + size_t(k)] + size_t(a)] / 3;
      SectorStep(position, centroid, offset, step);
      samples.sectors.Add(step, 1.0f);
    }
    samples.sectors.EndPoint();
  }
  return samples;
}

Lightmap LightmapOf(const TransferContext& ctx, const TexelSamples& samples, std::span<const float> values) {
  Lightmap map;
  map.size = samples.size;
  map.lmax = ctx.options.lmax;
  map.channels = ctx.channels;
  const size_t n = map.size, stride = map.stride();
  map.coeffs.assign(n * n * stride, 0.f);
  map.state.assign(n * n, TexelState::kEmpty);
  for (size_t k = 0; k < samples.size_samples(); ++k) {
    std::copy_n(&values[k * stride], stride, map.texel(samples.texel[k]));
    map.state[samples.texel[k]] = TexelState::kTraced;
  }
  return map;
}

std::vector<uint8_t> InsideGeometry(const TransferContext& ctx, const Scene& scene, const PointSet& points,
                                    size_t& rays) {
  std::vector<uint8_t> inside(points.size(), 0);
  if (!ctx.rays) return inside;
  std::atomic<size_t> cast{0};
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, points.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        size_t local = 0;
        for (size_t k = r.begin(); k != r.end(); ++k) {
          const float* p = &points.positions[3 * k];
          const float* n = &points.normals[3 * k];
          const SectorView sectors = points.sectors ? ViewOf(*points.sectors, k) : SectorView{};
          size_t tried = 0, back = 0;
          for (size_t j = 0; j < ctx.directions.size() && tried < kInsideRays; ++j) {
            const float dir[3] = {ctx.directions.x[j], ctx.directions.y[j], ctx.directions.z[j]};
            if (n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2] <= 0) continue;
            float origin[3];
            RayOrigin(ctx, p, n, sectors, j, origin);
            const Hit hit = ctx.rays->Intersect(origin, dir, 0.0f);
            ++tried;
            if (!hit.hit()) continue;
            const uint32_t* c = &scene.triangles[3 * size_t(hit.triangle)];
            const std::array<double, 3> g = TriangleNormal(
                &scene.positions[3 * c[0]], &scene.positions[3 * c[1]], &scene.positions[3 * c[2]]);
            back += g[0] * dir[0] + g[1] * dir[1] + g[2] * dir[2] > 0;
          }
          local += tried;
          inside[k] = tried > 0 && double(back) > kInsideShare * double(tried);
        }
        cast += local;
      });
  rays += cast;
  return inside;
}

void DilateGutters(Lightmap& map, int rings) {
  const int64_t n = map.size;
  const size_t stride = map.stride();
  std::vector<double> sum(stride);
  for (int ring = 0; ring < rings; ++ring) {
    const std::vector<TexelState> before = map.state;
    for (int64_t j = 0; j < n; ++j)
      for (int64_t i = 0; i < n; ++i) {
        const size_t x = size_t(j * n + i);
        if (before[x] != TexelState::kEmpty && before[x] != TexelState::kInside) continue;
        std::fill(sum.begin(), sum.end(), 0.0);
        int held = 0;
        for (int64_t dj = -1; dj <= 1; ++dj)
          for (int64_t di = -1; di <= 1; ++di) {
            const int64_t a = i + di, b = j + dj;
            if (a < 0 || b < 0 || a >= n || b >= n) continue;
            const TexelState s = before[size_t(b * n + a)];
            if (s != TexelState::kTraced && s != TexelState::kDilated) continue;
            const float* v = map.texel(size_t(b * n + a));
            for (size_t c = 0; c < stride; ++c) sum[c] += v[c];
            ++held;
          }
        if (!held) continue;
        float* out = map.texel(x);
        for (size_t c = 0; c < stride; ++c) out[c] = float(sum[c] / held);
        map.state[x] = TexelState::kDilated;
      }
  }
}

void SampleLightmap(const Lightmap& map, double s, double t, float* out) {
  SampleTexels(map.coeffs, map.size, uint32_t(map.stride()), s, t, out);
}

SeamStats MeasureSeams(const Scene& scene, const LightmapAtlas& atlas, const Lightmap& map,
                       std::vector<SeamPoint>* where) {
  // Corners by exact position, so that the two sides of a seam (different vertices) pair up.
  struct Side {
    std::array<float, 6> ends;     // the edge's two positions, the smaller first
    std::array<float, 6> normals;  // the vertex normals there, in the same order
    uint32_t triangle;
    uint8_t edge;
    bool flipped;  // the triangle runs the edge from the larger position to the smaller
  };
  std::vector<Side> sides;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (atlas.chart[t] == kNoChart) continue;
    for (uint8_t e = 0; e < 3; ++e) {
      const float* a = &scene.positions[3 * scene.triangles[3 * t + e]];
      const float* b = &scene.positions[3 * scene.triangles[3 * t + (e + 1) % 3]];
      const float* na = &scene.normals[3 * scene.triangles[3 * t + e]];
      const float* nb = &scene.normals[3 * scene.triangles[3 * t + (e + 1) % 3]];
      const bool flip = std::lexicographical_compare(b, b + 3, a, a + 3);
      Side s{{}, {}, uint32_t(t), e, flip};
      std::copy_n(flip ? b : a, 3, s.ends.begin());
      std::copy_n(flip ? a : b, 3, s.ends.begin() + 3);
      std::copy_n(flip ? nb : na, 3, s.normals.begin());
      std::copy_n(flip ? na : nb, 3, s.normals.begin() + 3);
      sides.push_back(s);
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& x, const Side& y) {
    return x.ends != y.ends ? x.ends < y.ends : x.triangle < y.triangle;
  });
  const size_t stride = map.stride();
  std::vector<float> one(stride), other(stride);
  double difference = 0, values = 0;
  SeamStats stats;
  const auto st_at = [&](const Side& s, double u, double out[2], float bary[3]) {
    // u runs from the smaller position to the larger.
    const double along = s.flipped ? 1 - u : u;
    const float* c = &atlas.corner_st[6 * size_t(s.triangle)];
    const int a = s.edge, b = (s.edge + 1) % 3;
    for (int k = 0; k < 2; ++k) out[k] = (1 - along) * c[2 * a + k] + along * c[2 * b + k];
    bary[a] = float(1 - along), bary[b] = float(along), bary[(b + 1) % 3] = 0;
  };
  for (size_t i = 0; i + 1 < sides.size(); ++i) {
    const Side &x = sides[i], &y = sides[i + 1];
    if (x.ends != y.ends || (i + 2 < sides.size() && sides[i + 2].ends == x.ends) ||
        (i > 0 && sides[i - 1].ends == x.ends) || atlas.chart[x.triangle] == atlas.chart[y.triangle] ||
        x.normals != y.normals)
      continue;
    for (int k = 0; k < 8; ++k) {
      const double u = (k + 0.5) / 8;
      double p[2], q[2];
      SeamPoint point{{x.triangle, y.triangle}, {}};
      st_at(x, u, p, point.barycentric[0]);
      st_at(y, u, q, point.barycentric[1]);
      if (where) where->push_back(point);
      SampleLightmap(map, p[0], p[1], one.data());
      SampleLightmap(map, q[0], q[1], other.data());
      for (size_t c = 0; c < stride; ++c) {
        difference += double(one[c] - other[c]) * double(one[c] - other[c]);
        values += 0.5 * (double(one[c]) * one[c] + double(other[c]) * other[c]);
      }
      ++stats.points;
    }
  }
  stats.relative_rms = values > 0 ? std::sqrt(difference / values) : 0;
  return stats;
}

namespace {

// The texel samples traced so far, and tracing more of them: their transfer and inside flags.
class TexelTracer {
 public:
  TexelTracer(const TransferContext& ctx, const Scene& scene, const TexelSamples& samples,
              const StageCall& call, const GatherSource* gather)
      : ctx_(ctx),
        scene_(scene),
        samples_(samples),
        call_(call),
        gather_(gather),
        values_(samples.size_samples() * ctx.stride()),
        traced_(samples.size_samples(), 0),
        inside_(samples.size_samples(), 0) {}

  // Traces the samples of `which` not traced yet (in increasing order: the same rays for any order).
  void Trace(std::vector<uint32_t> which) {
    std::sort(which.begin(), which.end());
    which.erase(std::unique(which.begin(), which.end()), which.end());
    std::erase_if(which, [&](uint32_t k) { return traced_[k] != 0; });
    if (which.empty()) return;
    std::vector<float> positions, normals, albedo;
    for (uint32_t k : which)
      for (const auto& [from, to] :
           {std::pair{&samples_.positions, &positions}, std::pair{&samples_.normals, &normals},
            std::pair{&samples_.albedo, &albedo}})
        to->insert(to->end(), from->begin() + 3 * long(k), from->begin() + 3 * long(k) + 3);
    const PointSectors sectors = PickSectors(samples_.sectors, which);
    const PointSet points{positions, normals, &sectors};
    std::vector<float> out(which.size() * ctx_.stride());
    rays_ += TracePoints(ctx_, points, albedo, out.data(),
                         PartCall(call_, count_, samples_.size_samples(), "texels"), gather_);
    const std::vector<uint8_t> inside = InsideGeometry(ctx_, scene_, points, rays_);
    for (size_t i = 0; i < which.size(); ++i) {
      std::copy_n(&out[i * ctx_.stride()], ctx_.stride(), &values_[which[i] * ctx_.stride()]);
      traced_[which[i]] = 1;
      inside_[which[i]] = inside[i];
      largest_ = std::max(largest_, Norm(&out[i * ctx_.stride()], ctx_.stride()));
    }
    count_ += which.size();
  }
  const float* value(uint32_t k) const { return &values_[k * ctx_.stride()]; }
  float* value(uint32_t k) { return &values_[k * ctx_.stride()]; }
  bool traced(uint32_t k) const { return traced_[k]; }
  bool inside(uint32_t k) const { return inside_[k]; }
  size_t count() const { return count_; }
  size_t rays() const { return rays_; }
  double largest() const { return largest_; }
  std::vector<float>& values() { return values_; }

 private:
  const TransferContext& ctx_;
  const Scene& scene_;
  const TexelSamples& samples_;
  const StageCall& call_;
  const GatherSource* gather_;
  std::vector<float> values_;
  std::vector<uint8_t> traced_, inside_;
  size_t count_ = 0, rays_ = 0;
  double largest_ = 0;
};

constexpr uint32_t kNoSample = 0xffffffffu;

// TexelSampling's adaptive pass: every covered texel's value in `tracer`, traced or interpolated.
void SampleAdaptively(const TexelSamples& samples, const LightmapAtlas& atlas, const TexelSampling& sampling,
                      size_t stride, TexelTracer& tracer) {
  const int64_t n = samples.size;
  std::vector<uint32_t> sample_of(size_t(n * n), kNoSample);
  for (uint32_t k = 0; k < samples.size_samples(); ++k) sample_of[samples.texel[k]] = k;
  const auto at = [&](int64_t i, int64_t j) {
    return i < 0 || j < 0 || i >= n || j >= n ? kNoSample : sample_of[size_t(j * n + i)];
  };
  const auto chart = [&](uint32_t k) { return atlas.chart[samples.triangle[k]]; };
  struct Block {
    int64_t i0, j0;
  };
  int64_t size = std::max<int64_t>(1, sampling.coarse);
  std::vector<Block> active;
  {
    std::vector<uint8_t> seen(size_t(((n + size - 1) / size) * ((n + size - 1) / size)), 0);
    const int64_t per_row = (n + size - 1) / size;
    for (uint32_t x : samples.texel) {
      const int64_t b = (int64_t(x) / n / size) * per_row + (int64_t(x) % n) / size;
      if (!seen[size_t(b)]) seen[size_t(b)] = 1;
    }
    for (int64_t b = 0; b < int64_t(seen.size()); ++b)
      if (seen[size_t(b)]) active.push_back({(b % per_row) * size, (b / per_row) * size});
  }
  // Coefficient r of the bilinear interpolation of the corners c (samples, in corners' order) at (u, v).
  const auto blend = [&](const uint32_t c[4], double u, double v, size_t r) {
    const double w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
    double y = 0;
    for (int q = 0; q < 4; ++q) y += w[q] * tracer.value(c[q])[r];
    return y;
  };
  for (; !active.empty(); size /= 2) {
    const auto corners = [&](const Block& b, uint32_t out[4]) {
      out[0] = at(b.i0, b.j0), out[1] = at(b.i0 + size, b.j0), out[2] = at(b.i0, b.j0 + size),
      out[3] = at(b.i0 + size, b.j0 + size);
    };
    const int64_t h = size / 2;
    const auto tests = [&](const Block& b, uint32_t out[5]) {
      out[0] = at(b.i0 + h, b.j0), out[1] = at(b.i0, b.j0 + h), out[2] = at(b.i0 + h, b.j0 + h),
      out[3] = at(b.i0 + size, b.j0 + h), out[4] = at(b.i0 + h, b.j0 + size);
    };
    if (size == 1) {  // single texels: each traced
      std::vector<uint32_t> which;
      for (const Block& b : active)
        if (at(b.i0, b.j0) != kNoSample) which.push_back(at(b.i0, b.j0));
      tracer.Trace(std::move(which));
      break;
    }
    std::vector<uint32_t> which;
    for (const Block& b : active) {
      uint32_t c[4], t[5];
      corners(b, c);
      tests(b, t);
      for (uint32_t k : c)
        if (k != kNoSample) which.push_back(k);
      for (uint32_t k : t)
        if (k != kNoSample) which.push_back(k);
    }
    tracer.Trace(std::move(which));
    // Each block's score: infinite where it cannot be interpolated.
    std::vector<double> score(active.size(), INFINITY);
    const double scale = std::max(tracer.largest(), 1e-30);
    tbb::parallel_for(size_t(0), active.size(), [&](size_t a) {
      const Block& b = active[a];
      uint32_t c[4], t[5];
      corners(b, c);
      tests(b, t);
      for (uint32_t k : c)
        if (k == kNoSample || tracer.inside(k) || chart(k) != chart(c[0])) return;
      for (uint32_t k : t)
        if (k == kNoSample || tracer.inside(k) || chart(k) != chart(c[0])) return;
      for (int64_t j = b.j0; j < b.j0 + size; ++j)
        for (int64_t i = b.i0; i < b.i0 + size; ++i)
          if (const uint32_t k = at(i, j); k != kNoSample && chart(k) != chart(c[0])) return;
      static constexpr double kTestAt[5][2] = {{0.5, 0}, {0, 0.5}, {0.5, 0.5}, {1, 0.5}, {0.5, 1}};
      double worst = 0;
      for (int p = 0; p < 5; ++p) {
        double d2 = 0;
        for (size_t r = 0; r < stride; ++r) {
          const double y = blend(c, kTestAt[p][0], kTestAt[p][1], r);
          d2 += (y - tracer.value(t[p])[r]) * (y - tracer.value(t[p])[r]);
        }
        worst = std::max(worst, std::sqrt(d2) / scale);
      }
      score[a] = worst;
    });
    // Which blocks split: those over the tolerance and those that cannot be interpolated, unless
    // the budget stops the former (largest first, the block order breaking ties).
    std::vector<uint8_t> split(active.size(), 0);
    std::vector<size_t> candidates;
    for (size_t a = 0; a < active.size(); ++a) {
      if (std::isinf(score[a]))
        split[a] = 1;
      else if (score[a] > sampling.tolerance || (sampling.tolerance == 0 && sampling.budget))
        candidates.push_back(a);
    }
    std::stable_sort(candidates.begin(), candidates.end(),
                     [&](size_t x, size_t y) { return score[x] > score[y]; });
    // A split block's children trace at most 5 new corners each at the next level, 20 in all.
    size_t planned = tracer.count();
    for (size_t a = 0; a < active.size(); ++a) planned += split[a] ? 20 : 0;
    for (size_t a : candidates) {
      if (sampling.budget && planned + 20 > sampling.budget) break;
      split[a] = 1;
      planned += 20;
    }
    std::vector<Block> next;
    for (size_t a = 0; a < active.size(); ++a) {
      const Block& b = active[a];
      if (split[a]) {
        for (int q = 0; q < 4; ++q) {
          const Block child{b.i0 + (q & 1) * h, b.j0 + (q >> 1) * h};
          bool any = false;
          for (int64_t j = child.j0; j < child.j0 + h && !any; ++j)
            for (int64_t i = child.i0; i < child.i0 + h && !any; ++i) any = at(i, j) != kNoSample;
          if (any) next.push_back(child);
        }
        continue;
      }
      // Interpolated: every covered texel of the block that was not traced.
      uint32_t c[4];
      corners(b, c);
      for (int64_t j = b.j0; j < b.j0 + size; ++j)
        for (int64_t i = b.i0; i < b.i0 + size; ++i) {
          const uint32_t k = at(i, j);
          if (k == kNoSample || tracer.traced(k)) continue;
          const double u = double(i - b.i0) / double(size), v = double(j - b.j0) / double(size);
          float* out = tracer.value(k);
          for (size_t r = 0; r < stride; ++r) out[r] = float(blend(c, u, v, r));
        }
    }
    active = std::move(next);
  }
}

}  // namespace

Lightmap BakeTexels(const TransferContext& ctx, const Scene& scene, const LightmapAtlas& atlas,
                    const StageCall& call, const GatherSource* gather, TexelStats& stats,
                    const TexelSampling& sampling) {
  const TexelSamples samples = CoverTexels(scene, atlas, ctx.ray_offset);
  TexelTracer tracer(ctx, scene, samples, call, gather);
  if (sampling.adaptive()) {
    SampleAdaptively(samples, atlas, sampling, ctx.stride(), tracer);
  } else {
    std::vector<uint32_t> every(samples.size_samples());
    std::iota(every.begin(), every.end(), 0u);
    tracer.Trace(std::move(every));
  }
  stats.rays = tracer.rays();
  stats.traced = tracer.count();
  stats.samples = samples.size_samples();
  stats.charts = atlas.charts;
  stats.from_input = atlas.from_input;
  stats.utilisation = atlas.utilisation;
  stats.stretch_mean = atlas.stretch_mean;
  stats.stretch_max = atlas.stretch_max;
  Lightmap map = LightmapOf(ctx, samples, tracer.values());
  for (uint32_t k = 0; k < samples.size_samples(); ++k)
    if (tracer.inside(k)) map.state[samples.texel[k]] = TexelState::kInside, ++stats.inside;
  DilateGutters(map, int(kChartGutter / 2));
  stats.seams = MeasureSeams(scene, atlas, map);
  return map;
}

}  // namespace prt

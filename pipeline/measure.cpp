#include "pipeline/measure.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pipeline/transfer/matrix.h"

namespace prt {
namespace {

// Samples are traced this many at a time: bounded memory, enough points to keep every core busy.
constexpr size_t kChunk = 1 << 15;

}  // namespace

std::vector<double> CumulativeArea(const Scene& scene) {
  std::vector<double> cumulative(scene.triangle_count());
  double total = 0;
  // Occluders are not measured: no area, so no sample falls on them.
  for (size_t t = 0; t < cumulative.size(); ++t)
    cumulative[t] = total += scene.occluder_triangle(t) ? 0.0 : TriangleArea(scene, t);
  return cumulative;
}

SurfaceSamples PlaceSamples(const Scene& scene, const std::vector<double>& cumulative, size_t total,
                            size_t first, size_t count) {
  SurfaceSamples s;
  s.triangle.resize(count);
  s.barycentrics.resize(count);
  s.positions.resize(3 * count), s.normals.resize(3 * count), s.albedo.resize(3 * count);
  const double area = cumulative.empty() ? 0.0 : cumulative.back();
  tbb::parallel_for(size_t(0), count, [&](size_t k) {
    const size_t i = first + k;
    const double target = (double(i) + 0.5) / double(total) * area;
    const size_t t = std::min<size_t>(
        size_t(std::lower_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin()),
        cumulative.size() - 1);
    const std::array<double, 3> r2b = R2Barycentrics(i);
    s.triangle[k] = uint32_t(t);
    s.barycentrics[k] = {float(r2b[0]), float(r2b[1]), float(r2b[2])};
    SurfaceAttributes(scene, t, s.barycentrics[k].data(), &s.positions[3 * k], &s.normals[3 * k],
                      &s.albedo[3 * k]);
  });
  return s;
}

ErrorStats MeasureError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                        const ShLight& light, size_t samples, const StageCall& call,
                        const GatherSource* gather, const Lightmap* lightmap) {
  ErrorStats out;
  out.samples = samples;
  const size_t stride = transfer.stride();
  if (samples == 0 || scene.triangle_count() == 0) return out;
  const std::vector<double> cumulative = CumulativeArea(scene);
  // Per sample: the errors and the truth's norms, kept so that the sums below run in index order.
  struct Sample {
    double terr, rerr, tnorm, rnorm, halves;
    bool skipped;
  };
  std::vector<Sample> sample(samples);
  std::vector<float> traced;  // per sample: the truth, then its halves' difference
  for (size_t first = 0; first < samples; first += kChunk) {
    const size_t count = std::min(kChunk, samples - first);
    const SurfaceSamples at = PlaceSamples(scene, cumulative, samples, first, count);
    traced.resize(2 * count * stride);
    const StageCall chunk = PartCall(call, first, samples, "measure");
    out.rays_cast +=
        TracePointsWithHalves(ctx, {at.positions, at.normals}, at.albedo, traced.data(), chunk, gather);
    // A lightmap's texels inside closed geometry hold their neighbours' light (texels.h), which no
    // view sees: samples there are left out.
    const std::vector<uint8_t> inside =
        lightmap ? InsideGeometry(ctx, scene, {at.positions, at.normals}, out.rays_cast)
                 : std::vector<uint8_t>{};
    tbb::parallel_for(size_t(0), count, [&](size_t k) {
      float interp[kMaxChannels * ShCoeffCount(kMaxLmax)] = {};
      const size_t t = at.triangle[k];
      if (lightmap) {
        double st[2] = {0, 0};
        for (int c = 0; c < 3; ++c)
          for (int a = 0; a < 2; ++a)
            st[a] += at.barycentrics[k][c] * scene.lightmap_uv[2 * scene.triangles[3 * t + c] + a];
        SampleLightmap(*lightmap, st[0], st[1], interp);
      } else {
        for (int c = 0; c < 3; ++c) {
          const float* tv = transfer.vertex(scene.triangles[3 * t + c]);
          for (size_t q = 0; q < stride; ++q) interp[q] += at.barycentrics[k][c] * tv[q];
        }
      }
      const float* true_t = &traced[2 * k * stride];
      double d2 = 0;
      for (size_t q = 0; q < stride; ++q) d2 += double(interp[q] - true_t[q]) * (interp[q] - true_t[q]);
      const auto li = ExitRadiance(light, interp, transfer.channels);
      const auto lt = ExitRadiance(light, true_t, transfer.channels);
      double r2 = 0, l2 = 0;
      for (int c = 0; c < 3; ++c) r2 += double(li[c] - lt[c]) * (li[c] - lt[c]), l2 += double(lt[c]) * lt[c];
      sample[first + k] = {std::sqrt(d2),
                           std::sqrt(r2),
                           Norm(true_t, stride),
                           std::sqrt(l2),
                           Norm(true_t + stride, stride),
                           !inside.empty() && inside[k]};
    });
  }
  // The scale is the truth's: fitted vertex values can overshoot it (least squares does near
  // contacts, by up to half on the bunny), which would shrink every relative error.
  double tscale = 0, rscale = 1e-30;
  for (const Sample& x : sample)
    if (!x.skipped) tscale = std::max(tscale, x.tnorm), rscale = std::max(rscale, x.rnorm);
  tscale = std::max(tscale, 1e-30);
  double tsum = 0, rsum = 0, hsum = 0;
  for (const Sample& x : sample) {  // index order: the same sums for any thread or process count
    if (x.skipped) {
      ++out.inside;
      continue;
    }
    tsum += x.terr * x.terr;
    hsum += x.halves * x.halves;
    rsum += x.rerr * x.rerr;
    out.transfer_max = std::max(out.transfer_max, x.terr / tscale);
    out.radiance_max = std::max(out.radiance_max, x.rerr / rscale);
  }
  const double counted = double(std::max<size_t>(1, samples - out.inside));
  out.transfer_rms = std::sqrt(tsum / counted) / tscale;
  out.radiance_rms = std::sqrt(rsum / counted) / rscale;
  out.noise_rms = kHalvesToNoise * std::sqrt(hsum / counted) / tscale;
  return out;
}

GlossyErrorStats MeasureGlossyError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                                    const MatrixForm& form, const VertexMatrix& matrix_of,
                                    std::span<const float> specular, BrdfModel model, const ShLight& light,
                                    size_t samples, const StageCall& call, const BouncedTruth* bounced) {
  GlossyErrorStats out;
  out.samples = samples;
  if (samples == 0 || scene.triangle_count() == 0) return out;
  const int lmax = transfer.lmax, k = ShCoeffCount(lmax);
  const size_t stride = transfer.stride(), floats = form.floats();
  const std::optional<GgxTable> ggx = model == BrdfModel::kGgx ? std::optional<GgxTable>(lmax) : std::nullopt;
  // The views: a spherical Fibonacci set, the same at every sample.
  std::array<std::array<float, 3>, kMeasureViews> views;
  for (size_t i = 0; i < kMeasureViews; ++i) {
    const double z = 1 - (2 * double(i) + 1) / kMeasureViews, r = std::sqrt(1 - z * z),
                 phi = double(i) * std::numbers::pi * (3 - std::sqrt(5.0));
    views[i] = {float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)};
  }
  // The exit radiance of transfer t and matrix m with specular s at normal n towards v.
  const auto exit = [&](const float* t, const float* m, const float* s, const float n[3], const float v[3]) {
    const Brdf brdf{model, s[3], s[3]};
    float scale[ShCoeffCount(kMaxLmax)], bias[ShCoeffCount(kMaxLmax)];
    BrdfKernel(brdf, ggx ? &*ggx : nullptr, lmax, n, v, scale, bias);
    std::array<float, 3> l = ExitRadiance(light, t, transfer.channels);
    for (size_t c = 0; c < 3; ++c)
      l[c] += GlossyExit(form, m, int(c), &light.coeffs[c * size_t(k)], scale, bias, s[c]);
    return l;
  };
  const std::vector<double> cumulative = CumulativeArea(scene);
  std::vector<std::pair<double, double>> sample(samples);  // per sample: the squared error, the largest |L|
  std::vector<float> traced, traced_matrices;
  for (size_t first = 0; first < samples; first += kChunk) {
    const size_t count = std::min(kChunk, samples - first);
    const SurfaceSamples at = PlaceSamples(scene, cumulative, samples, first, count);
    const PointSet points{at.positions, at.normals};
    traced.resize(count * stride);
    traced_matrices.resize(count * floats);
    const StageCall chunk = PartCall(call, first, samples, "measure");
    if (!bounced) {
      out.rays_cast +=
          TraceTransferAndMatrices(ctx, points, at.albedo, traced.data(), traced_matrices.data(), chunk);
    } else {
      const BouncedMatrixRays rays =
          TraceBouncedMatrices(ctx, bounced->total, points, traced_matrices.data(), chunk);
      out.rays_cast += TracePoints(ctx, points, at.albedo, traced.data(), chunk, &bounced->through) +
                       rays.matrices + rays.bounced;
    }
    tbb::parallel_for(size_t(0), count, [&](size_t q) {
      thread_local std::vector<float> m, corner;
      m.assign(floats, 0.0f);
      corner.resize(floats);
      float t[kMaxChannels * ShCoeffCount(kMaxLmax)] = {}, s[4] = {};
      const size_t tri = at.triangle[q];
      for (int c = 0; c < 3; ++c) {
        const size_t v = scene.triangles[3 * tri + size_t(c)];
        const float b = at.barycentrics[q][size_t(c)];
        for (size_t i = 0; i < stride; ++i) t[i] += b * transfer.vertex(v)[i];
        matrix_of(uint32_t(v), corner.data());
        for (size_t i = 0; i < floats; ++i) m[i] += b * corner[i];
        for (size_t i = 0; i < 4; ++i) s[i] += b * specular[4 * v + i];
      }
      const float* n = &at.normals[3 * q];
      double err = 0, largest = 0;
      for (const std::array<float, 3>& w : views) {
        const float d = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
        const float v[3] = {w[0] - 2 * std::min(d, 0.0f) * n[0], w[1] - 2 * std::min(d, 0.0f) * n[1],
                            w[2] - 2 * std::min(d, 0.0f) * n[2]};
        const std::array<float, 3> shown = exit(t, m.data(), s, n, v),
                                   truth = exit(&traced[q * stride], &traced_matrices[q * floats], s, n, v);
        double e2 = 0, l2 = 0;
        for (size_t c = 0; c < 3; ++c)
          e2 += double(shown[c] - truth[c]) * (shown[c] - truth[c]), l2 += double(truth[c]) * truth[c];
        err += e2;
        largest = std::max(largest, std::sqrt(l2));
      }
      sample[first + q] = {err, largest};
    });
  }
  double scale = 1e-30, sum = 0, worst = 0;
  for (const auto& [err, largest] : sample) scale = std::max(scale, largest);
  for (const auto& [err, largest] : sample) {  // index order: the same sums for any thread count
    sum += err;
    worst = std::max(worst, err);
  }
  out.exit_rms = std::sqrt(sum / double(samples * kMeasureViews)) / scale;
  out.exit_max = std::sqrt(worst / kMeasureViews) / scale;
  return out;
}

}  // namespace prt

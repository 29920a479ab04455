#include "pipeline/measure.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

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
                        const GatherSource* gather) {
  ErrorStats out;
  out.samples = samples;
  const size_t stride = transfer.stride();
  if (samples == 0 || scene.triangle_count() == 0) return out;
  const std::vector<double> cumulative = CumulativeArea(scene);
  // Per sample: the errors and the truth's norms, kept so that the sums below run in index order.
  struct Sample {
    double terr, rerr, tnorm, rnorm, halves;
  };
  std::vector<Sample> sample(samples);
  std::vector<float> traced;  // per sample: the truth, then its halves' difference
  for (size_t first = 0; first < samples; first += kChunk) {
    const size_t count = std::min(kChunk, samples - first);
    const SurfaceSamples at = PlaceSamples(scene, cumulative, samples, first, count);
    traced.resize(2 * count * stride);
    StageCall chunk{.distribution = call.distribution, .label = "measure"};
    if (call.progress)
      chunk.progress = [&, first](std::string_view label, size_t done, size_t) {
        call.progress(label, first + done, samples);
      };
    out.rays_cast +=
        TracePointsWithHalves(ctx, {at.positions, at.normals}, at.albedo, traced.data(), chunk, gather);
    tbb::parallel_for(size_t(0), count, [&](size_t k) {
      float interp[kMaxChannels * ShCoeffCount(kMaxLmax)] = {};
      const size_t t = at.triangle[k];
      for (int c = 0; c < 3; ++c) {
        const float* tv = transfer.vertex(scene.triangles[3 * t + c]);
        for (size_t q = 0; q < stride; ++q) interp[q] += at.barycentrics[k][c] * tv[q];
      }
      const float* true_t = &traced[2 * k * stride];
      double d2 = 0;
      for (size_t q = 0; q < stride; ++q) d2 += double(interp[q] - true_t[q]) * (interp[q] - true_t[q]);
      const auto li = ExitRadiance(light, interp, transfer.channels);
      const auto lt = ExitRadiance(light, true_t, transfer.channels);
      double r2 = 0, l2 = 0;
      for (int c = 0; c < 3; ++c) r2 += double(li[c] - lt[c]) * (li[c] - lt[c]), l2 += double(lt[c]) * lt[c];
      sample[first + k] = {std::sqrt(d2), std::sqrt(r2), Norm(true_t, stride), std::sqrt(l2),
                           Norm(true_t + stride, stride)};
    });
  }
  // The scale is the truth's: fitted vertex values can overshoot it (least squares does near
  // contacts, by up to half on the bunny), which would shrink every relative error.
  double tscale = 0, rscale = 1e-30;
  for (const Sample& x : sample) tscale = std::max(tscale, x.tnorm), rscale = std::max(rscale, x.rnorm);
  tscale = std::max(tscale, 1e-30);
  double tsum = 0, rsum = 0, hsum = 0;
  for (const Sample& x : sample) {  // index order: the same sums for any thread or process count
    tsum += x.terr * x.terr;
    hsum += x.halves * x.halves;
    rsum += x.rerr * x.rerr;
    out.transfer_max = std::max(out.transfer_max, x.terr / tscale);
    out.radiance_max = std::max(out.radiance_max, x.rerr / rscale);
  }
  out.transfer_rms = std::sqrt(tsum / double(samples)) / tscale;
  out.radiance_rms = std::sqrt(rsum / double(samples)) / rscale;
  out.noise_rms = kHalvesToNoise * std::sqrt(hsum / double(samples)) / tscale;
  return out;
}

}  // namespace prt

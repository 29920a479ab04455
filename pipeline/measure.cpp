#include "pipeline/measure.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "pipeline/refine/scoring.h"

namespace prt {

ErrorStats MeasureError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                        const ShLight& light, size_t samples) {
  ErrorStats out;
  out.samples = samples;
  const size_t triangles = scene.triangle_count(), stride = transfer.stride();
  if (samples == 0 || triangles == 0) return out;
  std::vector<double> cumulative(triangles);
  double total = 0;
  for (size_t t = 0; t < triangles; ++t) {
    total += TriangleArea(scene, t);
    cumulative[t] = total;
  }
  // One record per sample, so that a distributed measurement gathers them in one exchange.
  struct Sample {
    double terr, rerr, tnorm, rnorm;
    uint64_t rays;
  };
  std::vector<Sample> sample(samples);
  const Block own = OwnBlock(ctx.distribution, samples);
  tbb::parallel_for(own.lo, own.hi, [&](size_t i) {
    std::vector<float> weights(ctx.directions.size()), truth(stride), interp(stride, 0.0f);
    const double target = (double(i) + 0.5) / double(samples) * total;
    const size_t t = std::min<size_t>(
        size_t(std::lower_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin()),
        triangles - 1);
    const std::array<double, 3> r2b = R2Barycentrics(i);
    const float b[3] = {float(r2b[0]), float(r2b[1]), float(r2b[2])};
    float p[3], n[3], albedo[3];
    SurfaceAttributes(scene, t, b, p, n, albedo);
    for (int k = 0; k < 3; ++k) {
      const float* tv = transfer.vertex(scene.triangles[3 * t + k]);
      for (size_t q = 0; q < stride; ++q) interp[q] += b[k] * tv[q];
    }
    Sample& out_i = sample[i];
    out_i.rays = PointTransfer(ctx, p, n, albedo, truth.data(), weights);
    double d2 = 0;
    for (size_t q = 0; q < stride; ++q) d2 += double(interp[q] - truth[q]) * (interp[q] - truth[q]);
    out_i.terr = std::sqrt(d2);
    out_i.tnorm = Norm(truth.data(), stride);
    const auto li = ExitRadiance(light, interp.data(), transfer.channels);
    const auto lt = ExitRadiance(light, truth.data(), transfer.channels);
    double r2 = 0, l2 = 0;
    for (int c = 0; c < 3; ++c) r2 += double(li[c] - lt[c]) * (li[c] - lt[c]), l2 += double(lt[c]) * lt[c];
    out_i.rerr = std::sqrt(r2);
    out_i.rnorm = std::sqrt(l2);
  });
  if (ctx.distribution) ctx.distribution->Gather(sample.data(), samples, sizeof(Sample), 1);
  double tscale = 0, rscale = 1e-30;
  for (const Sample& x : sample) tscale = std::max(tscale, x.tnorm), rscale = std::max(rscale, x.rnorm);
  for (size_t v = 0; v < scene.vertex_count(); ++v)
    tscale = std::max(tscale, Norm(transfer.vertex(v), stride));
  tscale = std::max(tscale, 1e-30);
  double tsum = 0, rsum = 0;
  for (const Sample& x : sample) {  // index order: the same sums for any thread or process count
    tsum += x.terr * x.terr;
    rsum += x.rerr * x.rerr;
    out.transfer_max = std::max(out.transfer_max, x.terr / tscale);
    out.radiance_max = std::max(out.radiance_max, x.rerr / rscale);
    out.rays_cast += x.rays;
  }
  out.transfer_rms = std::sqrt(tsum / double(samples)) / tscale;
  out.radiance_rms = std::sqrt(rsum / double(samples)) / rscale;
  return out;
}

}  // namespace prt

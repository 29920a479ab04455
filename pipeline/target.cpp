#include "pipeline/target.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pipeline/measure.h"
#include "pipeline/transfer/transfer.h"

namespace prt {
namespace {

// The ray noise of `transfer`'s estimate at kPilotRays rays, at kPilotSamples points spread over
// the surface by area, from their halves (measure.h), relative to the largest |t| among them.
Result<double> PilotNoise(const Scene& scene, TransferOptions transfer) {
  PRT_ASSIGN_OR_RETURN(const std::unique_ptr<RayScene> rays,
                       RayScene::Build(scene.positions, scene.triangles));
  transfer.rays = kPilotRays;
  const TransferContext ctx = MakeTransferContext(transfer, scene, rays.get());
  const SurfaceSamples at = PlaceSamples(scene, CumulativeArea(scene), kPilotSamples, 0, kPilotSamples);
  const size_t stride = ctx.stride();
  std::vector<float> traced(2 * at.size() * stride);
  TracePointsWithHalves(ctx, {at.positions, at.normals}, at.albedo, traced.data(), {.label = "pilot"});
  double scale = 0, sum = 0;
  for (size_t k = 0; k < at.size(); ++k) {
    scale = std::max(scale, Norm(&traced[2 * k * stride], stride));
    sum += std::pow(Norm(&traced[(2 * k + 1) * stride], stride), 2);
  }
  return scale > 0 ? kHalvesToNoise * std::sqrt(sum / double(at.size())) / scale : 0.0;
}

// The largest budget whose estimated peak memory fits `options`' limit, and at most what min_edge
// and max_depth allow (the input's triangle count when even one more does not fit: RunBake then
// says by how much); and whether the memory limit is what bounds it.
std::pair<size_t, bool> BudgetCap(const Scene& scene, BakeOptions options) {
  RefineOptions& r = *options.refine;
  r.budget = 0;
  size_t hi = std::max(ReachableTriangles(scene, r), scene.triangle_count());
  const auto fits = [&](size_t budget) {
    r.budget = budget;
    return EstimatedPeakBytes(scene, options) <= options.max_memory_bytes;
  };
  if (options.max_memory_bytes <= 0 || fits(hi)) return {hi, false};
  size_t lo = scene.triangle_count();
  while (hi - lo > 1) {  // fits(lo), or lo is the input's count; !fits(hi)
    const size_t mid = lo + (hi - lo) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  return {lo, true};
}

// The rays for a noise of `goal` from a noise of `noise` at `rays`, e ~ N^-0.75, before the cap.
double RaysFor(double noise, double rays, double goal) {
  return noise > 0 ? rays * std::pow(noise / goal, 4.0 / 3.0) : double(kMinRays);
}

}  // namespace

Result<BakeResult> BakeToTarget(const Scene& scene, BakeOptions options, double target, TargetReport& report,
                                const ProgressFn& progress) {
  if (!(target > 0 && target < 1))
    return InvalidInput("target error " + std::to_string(target) + ": must be in (0, 1)");
  if (!options.has_light())
    return InvalidInput("a target error is measured under the bake's light: it needs an environment");
  PRT_RETURN_IF_ERROR(CheckScene(scene));
  report = {};
  report.target = target;
  options.measure_samples = std::max(options.measure_samples, kTargetSamples);
  const double noise_goal = kPlanSlack * kNoiseShare * target,
               interpolation_goal = kPlanSlack * kInterpolationShare * target;
  PRT_ASSIGN_OR_RETURN(report.pilot_noise, PilotNoise(scene, options.transfer));
  double rays = RaysFor(report.pilot_noise, kPilotRays, noise_goal);
  if (rays > kMaxRays) {
    // Refused before any bake: at the cap it would trace for hours and still fall short.
    const double reachable =
        report.pilot_noise * std::pow(double(kPilotRays) / kMaxRays, 0.75) / (kPlanSlack * kNoiseShare);
    char text[256];
    std::snprintf(
        text, sizeof text,
        "target error %.3g%%: the pilot's ray noise (%.3g%% at %d rays) needs about %.3g rays per vertex, "
        "beyond the cap of %d; the smallest target within it is about %.2g%%",
        100 * target, 100 * report.pilot_noise, kPilotRays, rays, kMaxRays, 100 * reachable);
    return InvalidInput(text);
  }
  RefineOptions r = options.refine.value_or(RefineOptions{});
  r.tolerance = 0;
  r.uniform = false;
  r.estimator = Estimator::kSampled;
  r.target_rms = interpolation_goal;
  size_t growth_cap = SIZE_MAX;
  for (int pass = 1;; ++pass) {
    const bool capped = rays > kMaxRays;
    options.transfer.rays = int(std::clamp(16 * std::ceil(rays / 16), double(kMinRays), double(kMaxRays)));
    options.measure_rays = std::min(kTruthRaysFactor * options.transfer.rays, kMaxRays);
    options.refine = r;
    const auto [memory_budget, by_memory] = BudgetCap(scene, options);
    const size_t budget = std::min(memory_budget, growth_cap);
    options.refine->budget = budget;
    if (pass > 1 && options.output) {  // the last pass's file replaces this one's
      std::rewind(options.output);
      if (ftruncate(fileno(options.output), 0) != 0)
        return IoError("cannot truncate the output for another pass");
    }
    PRT_ASSIGN_OR_RETURN(BakeResult bake, RunBake(scene, options, progress));
    report.passes = pass;
    report.rays = options.transfer.rays;
    report.truth_rays = options.measure_rays;
    report.budget = budget;
    report.target_rms = r.target_rms;
    report.noise = report.pilot_noise * std::pow(double(kPilotRays) / options.transfer.rays, 0.75);
    report.interpolation = bake.refine.estimated_rms;
    report.reached = bake.error.transfer_rms;
    report.met = report.reached <= target;
    report.limit.clear();
    if (!report.met) {
      if (capped)
        report.limit = "the ray cap (" + std::to_string(kMaxRays) + " rays per vertex)";
      else if (bake.refine.stop == RefineStop::kBudget && by_memory && memory_budget <= growth_cap)
        report.limit =
            "the memory limit (--max-memory allows " + std::to_string(options.refine->budget) + " triangles)";
      else if (bake.refine.stop == RefineStop::kNothingLeft ||
               (bake.refine.stop == RefineStop::kBudget && !by_memory && budget == memory_budget))
        report.limit =
            "what --min-edge and --max-depth keep from splitting (a smaller --min-edge reaches further)";
    }
    if (report.met || !report.limit.empty() || pass == kMaxTargetPasses) return bake;
    // Missed by a factor: plan each part that much lower, but let refinement at most quadruple the
    // triangles of the pass before, since its cost can grow without bound near contacts (the bunny
    // at 0.5 %: a target a tenth lower took 909k triangles where 75k had nearly done).
    const double miss = report.reached / target;
    rays = options.transfer.rays * std::pow(miss, 4.0 / 3.0);
    r.target_rms /= miss;
    growth_cap = 4 * bake.scene.triangle_count();
  }
}

}  // namespace prt

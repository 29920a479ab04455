// Bakes to a target error (prtbake --target-error E): the bake chooses its rays per vertex and its
// refinement, then measures what it reached.
//
// The error is the relative RMS exit radiance error under the worst light of unit power, which by
// Cauchy-Schwarz is the surface's RMS of |t_interp(x) - t(x)|_2 over the largest |t| (--measure's
// transfer RMS), t being the converged transfer. It has two parts that add in quadrature:
//  - ray noise: the traced values' distance from the converged ones. A pilot estimates it (the
//    halves of the direction set at kPilotRays rays, at kPilotSamples points spread by area), and
//    it falls as N^-0.75 (docs/BENCHMARKS.md, "Convergence"), which gives the rays for a noise of
//    kNoiseShare * E;
//  - interpolation: refinement with the sampled estimator and the error-area order stops once its
//    own estimate of the surface's RMS interpolation error (RefineOptions::target_rms) is
//    kInterpolationShare * E (the shares' squares sum to 1).
// After the bake --measure's points (at least kTargetSamples) measure both parts on the final mesh:
// the interpolation error against the truth traced with the bake's own directions, and the noise
// from those points' halves. When their sum in quadrature is above E and nothing stopped the bake
// short, it runs again with each part's plan scaled by what it missed, up to kMaxTargetPasses.
// What stops it short: the ray cap (kMaxRays), the memory limit (the largest budget
// EstimatedPeakBytes allows is spent) or nothing left to split (min_edge, max_depth).
#pragma once

#include <string>

#include "pipeline/bake.h"

namespace prt {

inline constexpr int kPilotRays = 256;
inline constexpr size_t kPilotSamples = 1024;
inline constexpr size_t kTargetSamples = 4096;
inline constexpr int kMaxTargetPasses = 3;
inline constexpr double kNoiseShare = 0.5, kInterpolationShare = 0.866;

struct TargetReport {
  double target = 0;
  double pilot_noise = 0;  // at kPilotRays
  int rays = 0;            // per vertex, the last pass's
  double target_rms = 0;   // the last pass's refinement target
  int passes = 0;
  double reached = 0, interpolation = 0, noise = 0;  // measured after the last pass
  bool met = false;
  std::string limit;  // what stopped the bake short of the target; empty when nothing did
};

// Bakes `scene` to `target` (in (0, 1)) as described above. `options` gives everything else (lmax,
// bounces, vertex values, the light, the output); its rays and refinement are replaced, and its
// measurement samples raised to kTargetSamples. Fails as RunBake does, or when the options cannot
// take a target (no light to measure under).
Result<BakeResult> BakeToTarget(const Scene& scene, BakeOptions options, double target, TargetReport& report,
                                const ProgressFn& progress = {});

}  // namespace prt

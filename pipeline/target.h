// Bakes to a target error (prtbake --target-error E): the bake chooses its rays per vertex and its
// refinement, then measures what it reached (docs/METHOD.md section 9).
//
// The error is the relative RMS exit radiance error under the worst light of unit power, which by
// Cauchy-Schwarz is the surface's RMS of |t_interp(x) - t(x)|_2 over the largest |t|, t being the
// converged transfer. It has two parts that add in quadrature, each planned for its share of
// kPlanSlack * E:
//  - ray noise: the traced values' distance from the converged ones. A pilot estimates it (the
//    halves of the direction set at kPilotRays rays, at kPilotSamples points spread by area), and
//    it falls as N^-0.75 (docs/BENCHMARKS.md, "Convergence"), which gives the rays;
//  - interpolation: refinement with the sampled estimator and the error-area order stops once its
//    own estimate of the surface's RMS interpolation error (RefineOptions::target_rms) is its share.
// After the bake, kTargetSamples points on the final mesh measure the error against a truth of
// kTruthRaysFactor times the rays over an independent direction set (BakeOptions::measure_rays).
// When it is above E and nothing stopped the bake short, it runs again with both parts planned lower
// by the miss (refinement at most quadrupling the triangles: near contacts its cost can grow
// without bound), up to kMaxTargetPasses.
// What stops it short: the ray cap (kMaxRays), the memory limit (the largest budget
// EstimatedPeakBytes allows is spent) or what min_edge and max_depth keep from splitting.
#pragma once

#include <string>

#include "pipeline/bake.h"

namespace prt {

inline constexpr int kPilotRays = 256;
inline constexpr size_t kPilotSamples = 1024;
// The error over the surface is heavy-tailed (contact lines hold much of it on a small area): with
// 4,096 points the RMS came out 22 % below an 8,192-point truth's on the box scene at E = 1 %.
inline constexpr size_t kTargetSamples = 8192;
// The measurement's truth traces this many times the bake's rays over an independent set, so its own
// noise is a third of a point's at the bake's rays (4^-0.75). The error against it is the error
// against the converged transfer plus that in quadrature: a few per cent high where noise dominates,
// not low. (With twice the rays it read up to a sixth high and kept the box scene from meeting 1.5 %
// in three passes; subtracting the truth's estimated noise instead, as error_rms does, came out a
// fifth low there: the difference of two close squares magnifies the halves' estimate's error.)
inline constexpr int kTruthRaysFactor = 4;
inline constexpr int kMaxTargetPasses = 3;
inline constexpr double kNoiseShare = 0.7, kInterpolationShare = 0.714;
// The plan's parts are upper estimates: refinement's estimate takes the larger end of its range, and
// the least-squares fit averages noise out of the vertex values, which a point's halves do not see.
// Against the independent truth the error came to 0.45-0.63 of the plan on the bunny, the room and
// the box-on-plane scene (docs/BENCHMARKS.md, "Bakes to a target error"), so the plan is for this
// many times E, and the measurement decides.
inline constexpr double kPlanSlack = 1.5;

struct TargetReport {
  double target = 0;
  double pilot_noise = 0;  // at kPilotRays
  int rays = 0;            // per vertex, the last pass's
  int truth_rays = 0;      // the last pass's measurement truth
  size_t budget = 0;       // the last pass's refinement budget (the memory limit's)
  double target_rms = 0;   // the last pass's refinement target
  int passes = 0;
  // After the last pass: the error measured against an independent truth (ErrorStats::transfer_rms
  // with kTruthRaysFactor times the rays), and
  // the plan's two parts: the noise the pilot predicts at `rays`, refinement's estimate of the
  // interpolation error.
  double reached = 0, interpolation = 0, noise = 0;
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

// Error scoring: per-edge estimates of how badly linear interpolation of the transfer along an
// edge represents the true transfer; a triangle's error is the sum of its three edge errors.
// Norms are L2 over all coefficients and channels; docs/METHOD.md section 3 defines each estimate.
#pragma once

#include <cstddef>
#include <string_view>

#include "pipeline/core/scene.h"  // Norm
#include "prts/format.h"

namespace prt {

// Each value is the code META stores for it (FileEstimator), and so has its name there.
enum class Estimator : uint32_t {
  kRelative = uint32_t(FileEstimator::kRelative),    // (1) |t1 - t2| / max(eps, |t1|, |t2|)
  kAbsolute = uint32_t(FileEstimator::kAbsolute),    // (2) |t1 - t2|
  kCurvature = uint32_t(FileEstimator::kCurvature),  // (3) |t1 - t2| / max(theta_min, angle(n1, n2))
  kSampled = uint32_t(FileEstimator::kSampled),      // ours: |t_mid - (t1 + t2) / 2|, t_mid traced
};
inline constexpr Estimator kEstimators[] = {Estimator::kRelative, Estimator::kAbsolute, Estimator::kCurvature,
                                            Estimator::kSampled};

// The estimator called `name` (its kFileEstimatorNames spelling); fails naming the choices.
Result<Estimator> ParseEstimator(std::string_view name);
const char* EstimatorName(Estimator e);

// eps of the relative estimate, as a fraction of the scene's largest |t|: keeps fully dark
// edges (|t| ~ 0) from dividing by zero without favouring them (the paper's observed flaw of (1)
// is that small |t| inflates the ratio; this floor is where that stops).
inline constexpr double kRelativeFloor = 1e-2;
// theta_min of the curvature estimate in radians (about 11 degrees): below it, edges count as
// flat and their transfer difference is not amplified further.
inline constexpr double kCurvatureMinAngle = 0.2;

// The error of the edge between vertices with transfers t1, t2 (`stride` floats each) and unit
// normals n1, n2. `t_mid` is the traced midpoint transfer (only kSampled reads it); `t_scale` is
// the scene's largest |t| (only kRelative reads it).
double EdgeError(Estimator e, const float* t1, const float* t2, const float* t_mid, size_t stride,
                 const float n1[3], const float n2[3], double t_scale);

}  // namespace prt

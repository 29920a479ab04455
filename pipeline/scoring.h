// Error scoring: per-edge estimates of how badly linear interpolation of the transfer along an
// edge represents the true transfer; a triangle's error is the sum of its three edge errors.
// Norms are L2 over all coefficients and channels (docs/method.md section 4).
#pragma once

#include <cstddef>
#include <string>

namespace prt {

enum class Estimator {
  kRelative,   // (1) |t1 - t2| / max(eps, |t1|, |t2|)
  kAbsolute,   // (2) |t1 - t2|
  kCurvature,  // (3) |t1 - t2| / max(theta_min, angle(n1, n2)), the paper's final estimate
  kSampled,    // ours: |t_mid - (t1 + t2) / 2|, with t_mid traced at the edge midpoint
};

bool ParseEstimator(const std::string& name, Estimator& out);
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

// L2 norm of `stride` floats.
double Norm(const float* t, size_t stride);

}  // namespace prt

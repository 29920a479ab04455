// Error scoring: per-edge estimates of how badly linear interpolation of the transfer along an
// edge represents the true transfer; a triangle's error is the sum of its three edge errors.
// Norms are L2 over all coefficients and channels; docs/METHOD.md section 3 defines each estimate.
#pragma once

#include <cstddef>
#include <string_view>
#include <vector>

#include "pipeline/core/scene.h"  // Norm
#include "prts/format.h"
#include "prts/glossy.h"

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

// Glossy bakes score the exit radiance, diffuse and specular together. A glossy vertex sends
//   L_c(v) = l_c . t_c + (M l_c) . k_c(v),   k_c = F0_c scale(v) + bias(v)   (prts/glossy.h)
// towards the view v under channel c of the light, so a change (dt, dM) of its transfer and matrix
// changes L_c by (dt_c + dM k_c(v)) . l_c: at most |l_c| |dt_c + dM k_c(v)| (Cauchy-Schwarz, the
// worst light, as the diffuse estimators take it). Over views uniform on the hemisphere, with dM_l
// the columns of band l, and each band of the kernel taken as isotropic within its 2l + 1
// dimensions (turning the view about the normal turns k_l within its band),
//   E_v |dM k_c|^2 ~= sum_l |dM_l|_F^2 w_cl^2,   w_cl^2 = E_v |F0_c scale_l + bias_l|^2 / (2l + 1),
// and the estimate of a change is
//   |(dt, dM)| = sqrt(sum_c |dt_c|^2 + sum_l w_cl^2 |dM_l|_F^2),
// the RMS over views of the worst-light exit change. It is exact when each band of dM is a multiple
// of the identity, and with dM = 0 it is Norm, so every estimator keeps its meaning and its
// tolerance. Phong's kernel is zonal about the mirror direction, |k_l|^2 = Lambda_l^2 (2l + 1) / 4 pi
// at every view; GGX's means come from its table's rows. The largest change over views instead (the
// triangle inequality over bands) weighs the matrices about sqrt(2l + 1) too much, and refined worse
// (docs/RESULTS.md, "Glossy refinement").
class SpecularWeights {
 public:
  // Weights for parameters in [lowest, highest] (Of clamps to it). Requires a glossy model (Phong or
  // GGX) and 0 <= lmax <= kMaxLmax. GGX integrates the rows of its table that the range touches.
  SpecularWeights(BrdfModel model, int lmax, float lowest, float highest);
  int lmax() const { return lmax_; }
  // Floats per set of weights: 3 channels x (lmax + 1) bands.
  size_t size() const { return 3 * size_t(lmax_ + 1); }
  // out[c * (lmax + 1) + l] = w_cl for specular colour f0 and `parameter` (Phong's exponent,
  // GGX's roughness).
  void Of(const float f0[3], float parameter, float* out) const;

 private:
  BrdfModel model_;
  int lmax_;
  float lowest_, highest_;
  // GGX, at each of the table's roughness steps in the range, [step][l]: the view-mean |scale_l|^2,
  // |bias_l|^2 and scale_l.bias_l.
  std::vector<float> ggx_scale_, ggx_bias_, ggx_cross_;
};

// One vertex's (or midpoint's) value in a glossy bake: its transfer (`channels` x (lmax + 1)^2
// floats) and packed symmetric matrix (PackedMatrixSize(lmax) floats).
struct GlossyValue {
  const float* transfer;
  const float* matrix;
};

// EdgeError of a glossy edge, every change and norm measured by the estimate above with `weights`
// (SpecularWeights::Of of the edge's specular). Glossy values of lmax `lmax`, `channels` 1 or 3
// (grey transfer takes the largest channel's weights).
double GlossyEdgeError(Estimator e, GlossyValue v1, GlossyValue v2, GlossyValue mid, int channels, int lmax,
                       const float* weights, const float n1[3], const float n2[3], double t_scale);

// The estimate above of one value: the RMS over views of the most exit radiance it sends under a
// unit-power light.
double GlossyNorm(GlossyValue v, int channels, int lmax, const float* weights);

}  // namespace prt

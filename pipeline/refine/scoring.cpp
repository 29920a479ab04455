#include "pipeline/refine/scoring.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

#include "pipeline/core/names.h"

namespace prt {

Result<Estimator> ParseEstimator(std::string_view name) {
  // The file's names of the four estimators: relative to sampled, after "none".
  const std::span<const char* const> names =
      std::span(kFileEstimatorNames).subspan(uint32_t(Estimator::kRelative), std::size(kEstimators));
  PRT_ASSIGN_OR_RETURN(const uint32_t i, ParseName(names, "estimator", name));
  return kEstimators[i];
}

const char* EstimatorName(Estimator e) { return EstimatorName(FileEstimator(uint32_t(e))); }

double EdgeError(Estimator e, const float* t1, const float* t2, const float* t_mid, size_t stride,
                 const float n1[3], const float n2[3], double t_scale) {
  double diff = 0;
  if (e == Estimator::kSampled) {
    // The largest radiance error at the midpoint under any unit-power light (Cauchy-Schwarz).
    for (size_t i = 0; i < stride; ++i) {
      const double d = double(t_mid[i]) - 0.5 * (double(t1[i]) + double(t2[i]));
      diff += d * d;
    }
    return std::sqrt(diff);
  }
  for (size_t i = 0; i < stride; ++i) {
    const double d = double(t1[i]) - double(t2[i]);
    diff += d * d;
  }
  diff = std::sqrt(diff);
  switch (e) {
    case Estimator::kRelative:
      return diff / std::max({kRelativeFloor * t_scale, Norm(t1, stride), Norm(t2, stride), 1e-30});
    case Estimator::kAbsolute:
      return diff;
    case Estimator::kCurvature: {
      const double c =
          std::clamp(double(n1[0]) * n2[0] + double(n1[1]) * n2[1] + double(n1[2]) * n2[2], -1.0, 1.0);
      return diff / std::max(kCurvatureMinAngle, std::acos(c));
    }
    case Estimator::kSampled:
      break;
  }
  return diff;
}

}  // namespace prt

#include "pipeline/refine/scoring.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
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

namespace {

// The estimator's error from the norm of the edge's change: |t1 - t2|, or |t_mid - (t1 + t2) / 2|
// for kSampled; `norms` gives the ends' norms (kRelative alone asks for them).
template <class Norms>
double ErrorOfChange(Estimator e, double change, const Norms& norms, const float n1[3], const float n2[3],
                     double t_scale) {
  switch (e) {
    case Estimator::kRelative: {
      const auto [norm1, norm2] = norms();
      return change / std::max({kRelativeFloor * t_scale, norm1, norm2, 1e-30});
    }
    case Estimator::kCurvature: {
      const double c =
          std::clamp(double(n1[0]) * n2[0] + double(n1[1]) * n2[1] + double(n1[2]) * n2[2], -1.0, 1.0);
      return change / std::max(kCurvatureMinAngle, std::acos(c));
    }
    case Estimator::kAbsolute:
    case Estimator::kSampled:
      break;
  }
  return change;
}

// The difference the estimator measures of one coefficient: the midpoint's from the interpolation
// (kSampled) or between the ends.
double Change(Estimator e, const float* a, const float* b, const float* mid, size_t i) {
  return e == Estimator::kSampled ? double(mid[i]) - 0.5 * (double(a[i]) + double(b[i]))
                                  : double(a[i]) - double(b[i]);
}

// The estimate of SpecularWeights' comment for a value or change: `transfer` of `channels` x n
// coefficients and the packed matrix `matrix`, n = (lmax + 1)^2. Grey transfer (one channel) takes
// the largest channel's specular.
double ExitEstimate(const double* transfer, int channels, int lmax, const double* matrix,
                    const float* weights) {
  const size_t n = size_t(ShCoeffCount(lmax));
  // |M_l|_F^2 per band l: M_ij counted at (i, j) and, off the diagonal, at (j, i).
  double band[kMaxLmax + 1] = {};
  size_t band_of[ShCoeffCount(kMaxLmax)];
  for (size_t l = 0, i = 0; i < n; ++i) band_of[i] = (l + 1) * (l + 1) == i ? ++l : l;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i; j < n; ++j) {
      const double m2 = matrix[PackedIndex(i, j, n)] * matrix[PackedIndex(i, j, n)];
      band[band_of[j]] += m2;
      if (j != i) band[band_of[i]] += m2;
    }
  const size_t bands = size_t(lmax) + 1;
  double specular[3] = {};
  for (size_t c = 0; c < 3; ++c)
    for (size_t l = 0; l < bands; ++l) specular[c] += std::pow(double(weights[c * bands + l]), 2) * band[l];
  double sum = 0;
  for (int c = 0; c < channels; ++c) {
    double t2 = 0;
    for (size_t i = 0; i < n; ++i) t2 += transfer[size_t(c) * n + i] * transfer[size_t(c) * n + i];
    sum += t2 + (channels == 3 ? specular[c] : std::max({specular[0], specular[1], specular[2]}));
  }
  return std::sqrt(sum);
}

}  // namespace

double EdgeError(Estimator e, const float* t1, const float* t2, const float* t_mid, size_t stride,
                 const float n1[3], const float n2[3], double t_scale) {
  // kSampled: the largest radiance error at the midpoint under any unit-power light (Cauchy-Schwarz).
  double change = 0;
  for (size_t i = 0; i < stride; ++i) {
    const double d = Change(e, t1, t2, t_mid, i);
    change += d * d;
  }
  return ErrorOfChange(
      e, std::sqrt(change),
      [&] {
        return std::pair{Norm(t1, stride), Norm(t2, stride)};
      },
      n1, n2, t_scale);
}

SpecularWeights::SpecularWeights(BrdfModel model, int lmax, float lowest, float highest)
    : model_(model), lmax_(lmax), lowest_(lowest), highest_(std::max(lowest, highest)) {
  assert(model != BrdfModel::kLambert && lmax >= 0 && lmax <= kMaxLmax);
  if (model != BrdfModel::kGgx) return;
  const size_t bands = size_t(lmax) + 1, last = GgxTable::kRoughnessSteps - 1;
  ggx_scale_.assign(size_t(GgxTable::kRoughnessSteps) * bands, 0.0f);
  ggx_bias_.assign(ggx_scale_.size(), 0.0f);
  ggx_cross_.assign(ggx_scale_.size(), 0.0f);
  const auto step = [&](float roughness) { return std::clamp(double(roughness), 0.0, 1.0) * double(last); };
  // Means over views uniform on the hemisphere (weight sin t over the table's elevations) of the
  // band's |scale|^2, scale.bias and |bias|^2.
  float scale[ShCoeffCount(kMaxLmax)], bias[ShCoeffCount(kMaxLmax)];
  for (size_t r = std::min(size_t(step(lowest_)), last - 1);
       r <= std::min(size_t(std::ceil(step(highest_))), last); ++r) {
    double ss[kMaxLmax + 1] = {}, sb[kMaxLmax + 1] = {}, bb[kMaxLmax + 1] = {}, total = 0;
    for (int e = 0; e < GgxTable::kElevationSteps; ++e) {
      GgxTable::Integrate(lmax, float(r) / float(last), e, scale, bias);
      const double w = std::sin(double(e) / (GgxTable::kElevationSteps - 1) * (std::numbers::pi / 2)) *
                       (e == 0 || e == GgxTable::kElevationSteps - 1 ? 0.5 : 1.0);
      total += w;
      for (size_t l = 0; l < bands; ++l)
        for (size_t i = l * l; i < (l + 1) * (l + 1); ++i) {
          ss[l] += w * double(scale[i]) * scale[i];
          sb[l] += w * double(scale[i]) * bias[i];
          bb[l] += w * double(bias[i]) * bias[i];
        }
    }
    for (size_t l = 0; l < bands; ++l) {
      ggx_scale_[r * bands + l] = float(ss[l] / total);
      ggx_cross_[r * bands + l] = float(sb[l] / total);
      ggx_bias_[r * bands + l] = float(bb[l] / total);
    }
  }
}

void SpecularWeights::Of(const float f0[3], float parameter, float* out) const {
  parameter = std::clamp(parameter, lowest_, highest_);
  const size_t bands = size_t(lmax_) + 1;
  // Per band: the view-mean |scale_l|^2, scale_l.bias_l and |bias_l|^2.
  double ss[kMaxLmax + 1] = {}, sb[kMaxLmax + 1] = {}, bb[kMaxLmax + 1] = {};
  if (model_ == BrdfModel::kPhong) {
    // Lambda_l times Y_l at the mirror direction, whose band norm is sqrt((2l + 1) / 4 pi) for every
    // view.
    const std::vector<double> lambda = PhongZonal(std::max(0.0, double(parameter)), lmax_);
    for (size_t l = 0; l < bands; ++l)
      ss[l] = lambda[l] * lambda[l] * (2.0 * double(l) + 1) / (4 * std::numbers::pi);
  } else {
    // Linear in roughness between the table's steps, as its Lookup is.
    const double f = std::clamp(double(parameter), 0.0, 1.0) * (GgxTable::kRoughnessSteps - 1);
    const size_t r0 = std::min(size_t(f), size_t(GgxTable::kRoughnessSteps - 2));
    const double a = f - double(r0);
    const auto at = [&](const std::vector<float>& row, size_t l) {
      return (1 - a) * row[r0 * bands + l] + a * row[(r0 + 1) * bands + l];
    };
    for (size_t l = 0; l < bands; ++l)
      ss[l] = at(ggx_scale_, l), sb[l] = at(ggx_cross_, l), bb[l] = at(ggx_bias_, l);
  }
  for (size_t c = 0; c < 3; ++c)
    for (size_t l = 0; l < bands; ++l) {
      const double f = f0[c], mean_square = f * f * ss[l] + 2 * f * sb[l] + bb[l];
      out[c * bands + l] = float(std::sqrt(std::max(0.0, mean_square) / (2.0 * double(l) + 1)));
    }
}

double GlossyEdgeError(Estimator e, GlossyValue v1, GlossyValue v2, GlossyValue mid, int channels, int lmax,
                       const float* weights, const float n1[3], const float n2[3], double t_scale) {
  double transfer[3 * ShCoeffCount(kMaxLmax)] = {}, matrix[PackedMatrixSize(kMaxLmax)] = {};
  const size_t stride = size_t(channels) * size_t(ShCoeffCount(lmax)), packed = PackedMatrixSize(lmax);
  for (size_t i = 0; i < stride; ++i) transfer[i] = Change(e, v1.transfer, v2.transfer, mid.transfer, i);
  for (size_t i = 0; i < packed; ++i) matrix[i] = Change(e, v1.matrix, v2.matrix, mid.matrix, i);
  return ErrorOfChange(
      e, ExitEstimate(transfer, channels, lmax, matrix, weights),
      [&] {
        return std::pair{GlossyNorm(v1, channels, lmax, weights), GlossyNorm(v2, channels, lmax, weights)};
      },
      n1, n2, t_scale);
}

double GlossyNorm(GlossyValue v, int channels, int lmax, const float* weights) {
  double transfer[3 * ShCoeffCount(kMaxLmax)] = {}, matrix[PackedMatrixSize(kMaxLmax)] = {};
  std::copy_n(v.transfer, size_t(channels) * size_t(ShCoeffCount(lmax)), transfer);
  std::copy_n(v.matrix, PackedMatrixSize(lmax), matrix);
  return ExitEstimate(transfer, channels, lmax, matrix, weights);
}

}  // namespace prt

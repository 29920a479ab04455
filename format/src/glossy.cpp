#include "prts/glossy.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "prts/sh.h"

namespace prt {
namespace {

constexpr double kPi = std::numbers::pi;
// The smallest GGX alpha the table samples: roughness 0 is a mirror, whose kernel's low bands
// are those of this lobe to within float precision.
constexpr double kMinAlpha = 1e-3;

// glTF's height-correlated Smith visibility, V = G / (4 n.l n.v).
double SmithVisibility(double nl, double nv, double alpha2) {
  const double gv = nl * std::sqrt(nv * nv * (1 - alpha2) + alpha2),
               gl = nv * std::sqrt(nl * nl * (1 - alpha2) + alpha2);
  return gv + gl > 0 ? 0.5 / (gv + gl) : 0.0;
}

// Writes zonal coefficients Lambda_l Y_lm(axis) into out.
void Zonal(const std::vector<double>& lambda, int lmax, const double axis[3], float* out) {
  double y[ShCoeffCount(kMaxLmax)];
  EvalSh(lmax, axis[0], axis[1], axis[2], y);
  for (int l = 0; l <= lmax; ++l)
    for (int m = -l; m <= l; ++m) out[l * (l + 1) + m] = float(lambda[size_t(l)] * y[l * (l + 1) + m]);
}

void Normalize(double v[3]) {
  const double length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (int a = 0; a < 3; ++a) v[a] /= length;
}

// A unit vector perpendicular to the unit vector n.
void AnyPerpendicular(const double n[3], double out[3]) {
  const int a = std::abs(n[0]) < 0.9 ? 0 : 1;  // an axis not along n
  for (int c = 0; c < 3; ++c) out[c] = (c == a ? 1.0 : 0.0) - n[a] * n[c];
  Normalize(out);
}

}  // namespace

// With I_l = integral_0^1 t^N P_l(t) dt, Lambda_l = 2 pi (N + 1) / (2 pi) I_l = (N + 1) I_l.
// I_0 = 1 / (N + 1) and I_1 = 1 / (N + 2); Bonnet's recursion (l+1) P_{l+1} = (2l+1) t P_l - l P_{l-1}
// and integration by parts give I_l = (N - l + 2) / (N + l + 1) I_{l-2}.
std::vector<double> PhongZonal(double exponent, int lmax) {
  assert(exponent >= 0 && lmax >= 0);
  std::vector<double> integral(size_t(lmax) + 1);
  for (int l = 0; l <= lmax; ++l)
    integral[size_t(l)] = l == 0   ? 1 / (exponent + 1)
                          : l == 1 ? 1 / (exponent + 2)
                                   : (exponent - l + 2) / (exponent + l + 1) * integral[size_t(l) - 2];
  for (double& value : integral) value *= exponent + 1;
  return integral;
}

// Each cell integrates K(s) Y_k(s) over s with the half vector h drawn from D(h) (n.h), on a
// stratified grid of (u, w) (u crowded towards 1, below): tan^2 theta_h = alpha^2 u / (1 - u), phi_h = 2 pi
// w, s = reflect(v, h). The density of s is D (n.h) / (4 v.h), so each sample weighs K / pdf = 4 F V (n.s)
// (v.h) / (n.h), and D cancels: no sample is wasted on the lobe's tail, however small alpha is.
void GgxTable::Integrate(int lmax, float roughness, int elevation, float* scale, float* bias) {
  assert(lmax >= 0 && lmax <= kMaxLmax && elevation >= 0 && elevation < kElevationSteps);
  constexpr int kU = 96, kW = 48;
  const size_t count = size_t(ShCoeffCount(lmax));
  const double alpha = std::max(kMinAlpha, double(roughness) * roughness), alpha2 = alpha * alpha;
  const double t = kPi / 2 * elevation / (kElevationSteps - 1), v[3] = {std::sin(t), 0, std::cos(t)};
  double y[ShCoeffCount(kMaxLmax)], sum_scale[ShCoeffCount(kMaxLmax)] = {},
                                    sum_bias[ShCoeffCount(kMaxLmax)] = {};
  for (int iu = 0; iu < kU; ++iu) {
    // u = 1 - (1 - q)^3 over a midpoint grid of q, weighted by du/dq: the strata crowd towards
    // u = 1, the long tail of GGX's half vectors that grazing views reflect above the horizon.
    const double q = (iu + 0.5) / kU, tail = (1 - q) * (1 - q) * (1 - q), du_dq = 3 * (1 - q) * (1 - q),
                 cos_h = 1 / std::sqrt(1 + alpha2 * (1 - tail) / tail),
                 sin_h = std::sqrt(std::max(0.0, 1 - cos_h * cos_h));
    for (int iw = 0; iw < kW; ++iw) {
      const double phi = 2 * kPi * (iw + 0.5) / kW,
                   h[3] = {sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h};
      const double vh = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
      if (vh <= 0) continue;
      const double s[3] = {2 * vh * h[0] - v[0], 2 * vh * h[1] - v[1], 2 * vh * h[2] - v[2]};
      if (s[2] <= 0) continue;
      const double weight = 4 * SmithVisibility(s[2], v[2], alpha2) * s[2] * vh / cos_h * du_dq / (kU * kW),
                   fresnel = std::pow(1 - vh, 5);
      EvalSh(lmax, s[0], s[1], s[2], y);
      for (size_t k = 0; k < count; ++k) {
        sum_scale[k] += weight * (1 - fresnel) * y[k];
        sum_bias[k] += weight * fresnel * y[k];
      }
    }
  }
  // m < 0 vanishes by the mirror symmetry in y; the sums hold only the sampling's noise there.
  for (int l = 0; l <= lmax; ++l)
    for (int m = -l; m <= l; ++m) {
      const size_t k = size_t(l * (l + 1) + m);
      scale[k] = m < 0 ? 0.0f : float(sum_scale[k]);
      bias[k] = m < 0 ? 0.0f : float(sum_bias[k]);
    }
}

GgxTable::GgxTable(int lmax) : lmax_(lmax), zonal_count_(size_t(lmax + 1) * (lmax + 2) / 2) {
  assert(lmax >= 0 && lmax <= kMaxLmax);
  data_.assign(size_t(kRoughnessSteps) * kElevationSteps * 2 * zonal_count_, 0.0f);
  float scale[ShCoeffCount(kMaxLmax)], bias[ShCoeffCount(kMaxLmax)];
  for (int r = 0; r < kRoughnessSteps; ++r)
    for (int e = 0; e < kElevationSteps; ++e) {
      Integrate(lmax, float(r) / (kRoughnessSteps - 1), e, scale, bias);
      float* cell = &data_[(size_t(r) * kElevationSteps + size_t(e)) * 2 * zonal_count_];
      size_t z = 0;
      for (int l = 0; l <= lmax; ++l)
        for (int m = 0; m <= l; ++m, ++z) {
          cell[z] = scale[l * (l + 1) + m];
          cell[zonal_count_ + z] = bias[l * (l + 1) + m];
        }
    }
}

void GgxTable::Lookup(float roughness, float cos_view, float* scale, float* bias) const {
  const double fr = std::clamp(double(roughness), 0.0, 1.0) * (kRoughnessSteps - 1),
               fe = std::acos(std::clamp(double(cos_view), 0.0, 1.0)) / (kPi / 2) * (kElevationSteps - 1);
  const int r0 = std::min(int(fr), kRoughnessSteps - 2), e0 = std::min(int(fe), kElevationSteps - 2);
  const double ar = fr - r0, ae = fe - e0;
  const int count = ShCoeffCount(lmax_);
  std::fill(scale, scale + count, 0.0f);
  std::fill(bias, bias + count, 0.0f);
  for (int dr = 0; dr < 2; ++dr)
    for (int de = 0; de < 2; ++de) {
      const double w = (dr ? ar : 1 - ar) * (de ? ae : 1 - ae);
      const float* cell = &data_[(size_t(r0 + dr) * kElevationSteps + size_t(e0 + de)) * 2 * zonal_count_];
      size_t z = 0;
      for (int l = 0; l <= lmax_; ++l)
        for (int m = 0; m <= l; ++m, ++z) {
          scale[l * (l + 1) + m] += float(w * cell[z]);
          bias[l * (l + 1) + m] += float(w * cell[zonal_count_ + z]);
        }
    }
}

void BrdfKernel(const Brdf& brdf, const GgxTable* ggx, int lmax, const float normal[3], const float view[3],
                float* scale, float* bias) {
  const int count = ShCoeffCount(lmax);
  double n[3] = {normal[0], normal[1], normal[2]}, v[3] = {view[0], view[1], view[2]};
  Normalize(n);
  Normalize(v);
  double nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
  if (nv < 0) {  // seen from below its horizon: the grazing view above it
    for (int a = 0; a < 3; ++a) v[a] -= nv * n[a];
    if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < 1e-12) AnyPerpendicular(n, v);  // v = -n: any
    Normalize(v);
    nv = 0;
  }
  std::fill(bias, bias + count, 0.0f);
  if (brdf.model == BrdfModel::kLambert) {
    Zonal(PhongZonal(1, lmax), lmax, n, scale);
    return;
  }
  if (brdf.model == BrdfModel::kPhong) {
    double r[3] = {2 * nv * n[0] - v[0], 2 * nv * n[1] - v[1], 2 * nv * n[2] - v[2]};
    Normalize(r);
    Zonal(PhongZonal(brdf.exponent, lmax), lmax, r, scale);
    return;
  }
  assert(ggx && ggx->lmax() == lmax);
  // The local frame: z = n, x = the view's direction in the tangent plane (any, at v = n).
  double x[3] = {v[0] - nv * n[0], v[1] - nv * n[1], v[2] - nv * n[2]};
  if (std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) < 1e-6) AnyPerpendicular(n, x);
  Normalize(x);
  const double y[3] = {n[1] * x[2] - n[2] * x[1], n[2] * x[0] - n[0] * x[2], n[0] * x[1] - n[1] * x[0]};
  const Mat3 to_world = {x[0], y[0], n[0], x[1], y[1], n[1], x[2], y[2], n[2]};
  float local_scale[ShCoeffCount(kMaxLmax)], local_bias[ShCoeffCount(kMaxLmax)];
  ggx->Lookup(brdf.roughness, float(std::max(0.0, nv)), local_scale, local_bias);
  const ShRotation rotation(to_world, lmax);
  rotation.Apply(local_scale, scale);
  rotation.Apply(local_bias, bias);
}

void ApplyPackedMatrix(const float* matrix, const float* light, int lmax, float* out) {
  const size_t k = size_t(ShCoeffCount(lmax));
  for (size_t i = 0; i < k; ++i) {
    double sum = 0;
    for (size_t j = 0; j < k; ++j)
      sum += double(matrix[PackedIndex(std::min(i, j), std::max(i, j), k)]) * light[j];
    out[i] = float(sum);
  }
}

void ApplyMatrix(const MatrixForm& form, const float* matrix, int channel, const float* light, float* out) {
  if (!form.per_channel) return ApplyPackedMatrix(matrix, light, form.lmax, out);
  const size_t k = size_t(ShCoeffCount(form.lmax));
  const float* rows = matrix + size_t(channel % form.channels) * k * k;
  for (size_t i = 0; i < k; ++i) {
    double sum = 0;
    for (size_t j = 0; j < k; ++j) sum += double(rows[i * k + j]) * light[j];
    out[i] = float(sum);
  }
}

float TransferredExit(const float* transferred, int lmax, const float* scale, const float* bias, float f0) {
  double sum = 0;
  for (int i = 0; i < ShCoeffCount(lmax); ++i) sum += double(transferred[i]) * (f0 * scale[i] + bias[i]);
  return float(sum);
}

float GlossyExit(const MatrixForm& form, const float* matrix, int channel, const float* light,
                 const float* scale, const float* bias, float f0) {
  float transferred[ShCoeffCount(kMaxLmax)];
  ApplyMatrix(form, matrix, channel, light, transferred);
  return TransferredExit(transferred, form.lmax, scale, bias, f0);
}

CpcaMatrices CpcaOf(const GlossyTable& table, const Metadata& meta, std::span<const uint32_t> cluster,
                    std::span<const float> weights) {
  return {.form = table.form(int(meta.lmax), int(meta.channels)),
          .basis = int(table.basis),
          .means = table.means,
          .bases = table.bases,
          .weights = weights,
          .cluster = cluster};
}

void CpcaMatrix(const CpcaMatrices& cpca, size_t vertex, float* out) {
  const size_t floats = cpca.form.floats(), basis = size_t(cpca.basis), c = cpca.cluster[vertex];
  std::copy_n(&cpca.means[c * floats], floats, out);
  for (size_t k = 0; k < basis; ++k) {
    const float w = cpca.weights[vertex * basis + k];
    const float* b = &cpca.bases[(c * basis + k) * floats];
    for (size_t i = 0; i < floats; ++i) out[i] += w * b[i];
  }
}

void CpcaClusterLight(const CpcaMatrices& cpca, const float* light, int channel, std::vector<float>& out) {
  const size_t k = size_t(ShCoeffCount(cpca.form.lmax)), floats = cpca.form.floats(),
               terms = size_t(cpca.basis) + 1, clusters = cpca.means.size() / floats;
  out.resize(clusters * terms * k);
  for (size_t c = 0; c < clusters; ++c)
    for (size_t term = 0; term < terms; ++term) {
      const float* matrix =
          term == 0 ? &cpca.means[c * floats] : &cpca.bases[(c * size_t(cpca.basis) + term - 1) * floats];
      ApplyMatrix(cpca.form, matrix, channel, light, &out[(c * terms + term) * k]);
    }
}

void CpcaTransferred(const CpcaMatrices& cpca, const std::vector<float>& cluster_light, size_t vertex,
                     float* out) {
  const size_t k = size_t(ShCoeffCount(cpca.form.lmax)), terms = size_t(cpca.basis) + 1;
  const float* at = &cluster_light[size_t(cpca.cluster[vertex]) * terms * k];
  for (size_t i = 0; i < k; ++i) out[i] = at[i];
  for (size_t term = 1; term < terms; ++term) {
    const float w = cpca.weights[vertex * size_t(cpca.basis) + term - 1];
    for (size_t i = 0; i < k; ++i) out[i] += w * at[term * k + i];
  }
}

}  // namespace prt

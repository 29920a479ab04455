#include "prts/sh.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace prt {
namespace {

// K_lm = sqrt((2l+1)/(4 pi) * (l-m)!/(l+m)!), the normalisation that makes the basis orthonormal.
struct Normalisation {
  double k[kMaxLmax + 1][kMaxLmax + 1];
  Normalisation() {
    for (int l = 0; l <= kMaxLmax; ++l) {
      for (int m = 0; m <= l; ++m) {
        double ratio = 1.0;  // (l-m)!/(l+m)!
        for (int i = l - m + 1; i <= l + m; ++i) ratio /= i;
        k[l][m] = std::sqrt((2 * l + 1) / (4 * std::numbers::pi) * ratio);
      }
    }
  }
};
const Normalisation kNorm;

}  // namespace

// With z = cos(theta) and x + iy = sin(theta) e^{i phi}:
//   Y_l0  = K_l0 P_l^0(z)
//   Y_lm  = sqrt2 K_lm P_l^m(z) cos(m phi)  = sqrt2 K_lm Q_l^m(z) Re (x+iy)^m
//   Y_l-m = sqrt2 K_lm P_l^m(z) sin(m phi)  = sqrt2 K_lm Q_l^m(z) Im (x+iy)^m
// where P_l^m = Q_l^m sin^m(theta) and Q obeys the usual recurrences without the sin factor:
//   Q_m^m = (-1)^m (2m-1)!!  (the sign is the Condon-Shortley phase)
//   Q_{m+1}^m = (2m+1) z Q_m^m
//   Q_l^m = ((2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m) / (l-m)
// This needs no trigonometry, only polynomials in x, y, z.
void EvalSh(int lmax, double x, double y, double z, double* out) {
  assert(lmax >= 0 && lmax <= kMaxLmax);
  double re = 1.0, im = 0.0;  // (x+iy)^m
  double qmm = 1.0;           // Q_m^m
  for (int m = 0; m <= lmax; ++m) {
    double q_prev = 0.0, q = qmm;
    for (int l = m; l <= lmax; ++l) {
      if (l == m + 1) {
        q_prev = q;
        q = (2 * m + 1) * z * qmm;
      } else if (l > m + 1) {
        const double next = ((2 * l - 1) * z * q - (l + m - 1) * q_prev) / (l - m);
        q_prev = q;
        q = next;
      }
      const int centre = l * (l + 1);
      if (m == 0) {
        out[centre] = kNorm.k[l][0] * q;
      } else {
        const double s = std::numbers::sqrt2 * kNorm.k[l][m] * q;
        out[centre + m] = s * re;
        out[centre - m] = s * im;
      }
    }
    const double next_re = re * x - im * y;
    im = re * y + im * x;
    re = next_re;
    qmm *= -(2 * m + 1);
  }
}

Mat3 RotationYawPitch(double yaw_degrees, double pitch_degrees) {
  // Yaw turns about +y (the up axis of our scenes), pitch about +x; R = Ryaw * Rpitch.
  const double a = yaw_degrees * std::numbers::pi / 180, b = pitch_degrees * std::numbers::pi / 180;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  const Mat3 yaw = {ca, 0, sa, 0, 1, 0, -sa, 0, ca};
  const Mat3 pitch = {1, 0, 0, 0, cb, -sb, 0, sb, cb};
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[3 * i + j] += yaw[3 * i + k] * pitch[3 * k + j];
  return r;
}

Mat3 Transpose(const Mat3& m) { return {m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]}; }

std::array<double, 3> Apply(const Mat3& m, const std::array<double, 3>& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

// Band l of the rotation is B^l_mn = integral Y_lm(w) Y_ln(R^-1 w) dw. The integrand is a polynomial
// of degree 2l on the sphere, so a product rule is exact: Gauss-Legendre in z = cos(theta) with
// lmax+1 nodes (exact to degree 2 lmax + 1) times 2 lmax + 2 equally spaced azimuths (exact for
// trigonometric polynomials up to frequency 2 lmax + 1). Exactness means no approximation beyond
// rounding, for every rotation and every lmax, without the error-prone recurrences.
ShRotation::ShRotation(const Mat3& rotation, int lmax) : lmax_(lmax) {
  assert(lmax >= 0 && lmax <= kMaxLmax);
  const int nz = lmax + 1, nphi = 2 * lmax + 2, count = ShCoeffCount(lmax);
  std::vector<double> nodes(nz), weights(nz);
  for (int i = 0; i < nz; ++i) {  // Newton iteration on P_nz from the Chebyshev guess
    double z = std::cos(std::numbers::pi * (i + 0.75) / (nz + 0.5)), dp = 1;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= nz; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = nz * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    nodes[i] = z;
    weights[i] = 2 / ((1 - z * z) * dp * dp);
  }
  size_t total = 0;
  for (int l = 0; l <= lmax; ++l) total += size_t(2 * l + 1) * (2 * l + 1);
  blocks_.assign(total, 0.0);
  const Mat3 inverse = Transpose(rotation);
  std::vector<double> y(count), yr(count);
  for (int i = 0; i < nz; ++i) {
    const double z = nodes[i], s = std::sqrt(std::max(0.0, 1 - z * z));
    for (int j = 0; j < nphi; ++j) {
      const double phi = 2 * std::numbers::pi * j / nphi;
      const std::array<double, 3> w = {s * std::cos(phi), s * std::sin(phi), z};
      const std::array<double, 3> wr = prt::Apply(inverse, w);
      EvalSh(lmax, w[0], w[1], w[2], y.data());
      EvalSh(lmax, wr[0], wr[1], wr[2], yr.data());
      const double weight = weights[i] * 2 * std::numbers::pi / nphi;
      size_t offset = 0;
      for (int l = 0; l <= lmax; ++l) {
        const int n = 2 * l + 1, base = l * l;
        for (int a = 0; a < n; ++a)
          for (int b = 0; b < n; ++b) blocks_[offset + a * n + b] += weight * y[base + a] * yr[base + b];
        offset += size_t(n) * n;
      }
    }
  }
}

void ShRotation::Apply(const float* in, float* out) const {
  size_t offset = 0;
  for (int l = 0; l <= lmax_; ++l) {
    const int n = 2 * l + 1, base = l * l;
    for (int a = 0; a < n; ++a) {
      double sum = 0;
      for (int b = 0; b < n; ++b) sum += blocks_[offset + a * n + b] * in[base + b];
      out[base + a] = float(sum);
    }
    offset += size_t(n) * n;
  }
}

}  // namespace prt

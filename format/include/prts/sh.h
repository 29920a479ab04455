// Real spherical harmonics in the project's convention (format/FORMAT.md, "SH convention 1", which
// writes out the sixteen functions of lmax 3; the polar axis is z): orthonormal,
// Condon-Shortley phase included, coefficient index i = l(l+1)+m, (lmax+1)^2 coefficients,
// evaluated on unit directions of the world frame.
#pragma once

#include <array>
#include <vector>

#include "prts/format.h"  // kMaxLmax, ShCoeffCount

namespace prt {

// Writes Y_0..Y_{(lmax+1)^2-1} at the unit direction (x, y, z) into `out`.
// Requires 0 <= lmax <= kMaxLmax and a unit-length direction.
void EvalSh(int lmax, double x, double y, double z, double* out);

// A 3x3 rotation, row-major: v' = R v.
using Mat3 = std::array<double, 9>;
Mat3 RotationYawPitch(double yaw_degrees, double pitch_degrees);
Mat3 Transpose(const Mat3& m);
std::array<double, 3> Apply(const Mat3& m, const std::array<double, 3>& v);

// The linear map taking the SH coefficients of a function f to those of f rotated by R,
// i.e. of g(w) = f(R^-1 w), for any rotation and any lmax. R may also be a reflection (any
// orthogonal matrix): the map is built from R alone by an exact quadrature. Block-diagonal: one (2l+1)^2
// block per band, because rotation maps each band onto itself.
class ShRotation {
 public:
  ShRotation(const Mat3& rotation, int lmax);
  // Rotates one channel of (lmax+1)^2 coefficients; `in` and `out` must not alias.
  void Apply(const float* in, float* out) const;
  int lmax() const { return lmax_; }

 private:
  int lmax_;
  std::vector<double> blocks_;  // band l's block starts at sum_{j<l} (2j+1)^2, row-major
};

}  // namespace prt

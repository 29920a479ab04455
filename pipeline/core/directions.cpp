#include "pipeline/core/directions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "prts/sh.h"

namespace prt {
namespace {

uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double Uniform01(uint64_t& state) { return double(SplitMix64(state) >> 11) * 0x1.0p-53; }

// A uniformly distributed rotation (Shoemake's quaternion from three uniforms).
Mat3 RandomRotation(uint64_t seed) {
  uint64_t state = seed;
  const double u1 = Uniform01(state), u2 = Uniform01(state), u3 = Uniform01(state);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double qx = a * std::sin(2 * std::numbers::pi * u2), qy = a * std::cos(2 * std::numbers::pi * u2);
  const double qz = b * std::sin(2 * std::numbers::pi * u3), qw = b * std::cos(2 * std::numbers::pi * u3);
  return {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw),     2 * (qx * qz + qy * qw),
          2 * (qx * qy + qz * qw),     1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
          2 * (qx * qz - qy * qw),     2 * (qy * qz + qx * qw),     1 - 2 * (qx * qx + qy * qy)};
}

}  // namespace

DirectionSet MakeDirectionSet(int count, int lmax, uint64_t seed) {
  DirectionSet set;
  set.lmax = lmax;
  set.x.resize(count);
  set.y.resize(count);
  set.z.resize(count);
  const int k = set.coeff_count();
  set.sh.resize(size_t(count) * k);
  set.weight = 4 * std::numbers::pi / count;
  const Mat3 rotation = RandomRotation(seed);
  std::vector<double> y(k);
  for (int j = 0; j < count; ++j) {
    // Point j sits at the centre of the j-th of `count` equal-area bands in z, and turns by the
    // golden angle from its predecessor.
    const double z = 1 - (2 * j + 1) / double(count);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = 2 * std::numbers::pi * std::fmod(j * (std::numbers::phi - 1), 1.0);
    const std::array<double, 3> d = Apply(rotation, {r * std::cos(phi), r * std::sin(phi), z});
    const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    set.x[j] = float(d[0] / norm);
    set.y[j] = float(d[1] / norm);
    set.z[j] = float(d[2] / norm);
    EvalSh(lmax, d[0] / norm, d[1] / norm, d[2] / norm, y.data());
    for (int c = 0; c < k; ++c) set.sh[size_t(j) * k + c] = float(y[c]);
  }
  return set;
}

}  // namespace prt

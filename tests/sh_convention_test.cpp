// The light in each engine's SH convention, checked by evaluating both sides at random
// directions: this format's radiance (EvalSh) against three.js's SphericalHarmonics3.getAt, and
// this format's irradiance over pi against Unity's ShadeSH9 and Filament's shader, each engine's
// side written out here from its own formula.
#include "prts/sh_convention.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "pipeline/core/environment.h"
#include "prts/sh.h"
#include "pipeline/light.h"

namespace prt {
namespace {

constexpr double kPi = std::numbers::pi;
using Dir = std::array<double, 3>;

std::vector<Dir> RandomDirections(int n) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  std::vector<Dir> out;
  for (int i = 0; i < n; ++i) {
    Dir d{g(rng), g(rng), g(rng)};
    const double len = std::hypot(d[0], d[1], d[2]);
    for (double& x : d) x /= len;
    out.push_back(d);
  }
  return out;
}

std::array<float, 9> RandomLight(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  std::array<float, 9> l;
  for (float& x : l) x = u(rng);
  l[0] = 3;  // a light is mostly its mean
  return l;
}

// This format's radiance and irradiance / pi at d: sum_k l_k Y_k, and the same with band l
// scaled by the clamped cosine's A_l = pi, 2 pi / 3, pi / 4, over pi.
double Radiance(const std::array<float, 9>& l, const Dir& d, bool irradiance_over_pi = false) {
  double y[9];
  EvalSh(2, d[0], d[1], d[2], y);
  const double band[3] = {kPi, 2 * kPi / 3, kPi / 4};
  double sum = 0;
  for (int k = 0; k < 9; ++k)
    sum += l[k] * y[k] * (irradiance_over_pi ? band[k == 0 ? 0 : k < 4 ? 1 : 2] / kPi : 1);
  return sum;
}

// three.js SphericalHarmonics3.getAt.
double ThreeJsGetAt(const float c[9], const Dir& n) {
  const double x = n[0], y = n[1], z = n[2];
  return c[0] * 0.282095 + c[1] * 0.488603 * y + c[2] * 0.488603 * z + c[3] * 0.488603 * x +
         c[4] * 1.092548 * (x * y) + c[5] * 1.092548 * (y * z) + c[6] * 0.315392 * (3.0 * z * z - 1.0) +
         c[7] * 1.092548 * (x * z) + c[8] * 0.546274 * (x * x - y * y);
}

// Unity: SphericalHarmonicsL2 to unity_SHAr/SHBr/SHC (x, y, z, constant; xy, yz, zz, zx; x^2 - y^2)
// as Unity feeds its shader, then ShadeSH9's two dot products and the last term.
double UnityShadeSh9(const float sh[9], const Dir& n) {
  const double a[4] = {sh[3], sh[1], sh[2], sh[0] - sh[6]}, b[4] = {sh[4], sh[5], 3 * sh[6], sh[7]};
  const double x = n[0], y = n[1], z = n[2];
  return a[0] * x + a[1] * y + a[2] * z + a[3] + b[0] * x * y + b[1] * y * z + b[2] * z * z + b[3] * z * x +
         sh[8] * (x * x - y * y);
}

// Filament's Irradiance_SphericalHarmonics.
double FilamentIrradiance(const float f[9], const Dir& n) {
  const double x = n[0], y = n[1], z = n[2];
  return f[0] + f[1] * y + f[2] * z + f[3] * x + f[4] * (y * x) + f[5] * (y * z) + f[6] * (3 * z * z - 1) +
         f[7] * (z * x) + f[8] * (x * x - y * y);
}

TEST(ShConvention, ThreeJsSeesTheSameRadiance) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const std::array<float, 9> l = RandomLight(seed);
    float three[9], back[9];
    LightToThreeJs(l.data(), three);
    for (const Dir& d : RandomDirections(100)) EXPECT_NEAR(ThreeJsGetAt(three, d), Radiance(l, d), 1e-5);
    LightFromThreeJs(three, back);
    for (int k = 0; k < 9; ++k) EXPECT_EQ(back[k], l[k]);
  }
}

TEST(ShConvention, UnityShowsTheIrradianceOverPiInItsMirroredFrame) {
  for (const MirrorAxis mirror : {MirrorAxis::kX, MirrorAxis::kZ}) {
    const std::array<float, 9> l = RandomLight(5);
    float unity[9], back[9];
    LightToUnity(l.data(), mirror, unity);
    for (const Dir& d : RandomDirections(100)) {
      Dir in_unity = d;
      in_unity[mirror == MirrorAxis::kX ? 0 : 2] *= -1;
      EXPECT_NEAR(UnityShadeSh9(unity, in_unity), Radiance(l, d, true), 1e-5);
    }
    LightFromUnity(unity, mirror, back);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(back[k], l[k], 1e-6);
  }
}

TEST(ShConvention, FilamentShowsTheIrradianceOverPi) {
  const std::array<float, 9> l = RandomLight(6);
  float filament[9], back[9];
  LightToFilament(l.data(), filament);
  for (const Dir& d : RandomDirections(100))
    EXPECT_NEAR(FilamentIrradiance(filament, d), Radiance(l, d, true), 1e-5);
  LightFromFilament(filament, back);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(back[k], l[k], 1e-6);
}

// A constant environment of radiance 1: a white Lambertian surface shows 1 from every side, so
// Unity's flat ambient colour (its coefficient 0) and Filament's f0 are 1 and the rest 0.
TEST(ShConvention, AConstantEnvironmentIsAmbientOne) {
  const ShLight light = ProjectEnvironment(ConstantEnvironment(1.0f), 2);
  float unity[9], filament[9];
  LightToUnity(light.coeffs.data(), MirrorAxis::kX, unity);
  LightToFilament(light.coeffs.data(), filament);
  EXPECT_NEAR(unity[0], 1.0f, 1e-5);
  EXPECT_NEAR(filament[0], 1.0f, 1e-5);
  for (int k = 1; k < 9; ++k) {
    EXPECT_NEAR(unity[k], 0.0f, 1e-5);
    EXPECT_NEAR(filament[k], 0.0f, 1e-5);
  }
}

}  // namespace
}  // namespace prt

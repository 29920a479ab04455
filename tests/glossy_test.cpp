// The glossy runtime (prts/glossy.h) against direct integration of its BRDFs over a fine grid of the
// sphere: the Phong lobe's closed form, the GGX table, the furnace, reciprocity and rotation.
#include "prts/glossy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "prts/sh.h"
#include "tests/sphere_grid.h"

namespace prt {
namespace {

using testing::ForEachGridDirection;
constexpr double kPi = std::numbers::pi;
constexpr int kLmax = 3, kCount = ShCoeffCount(kLmax);

using Vec = std::array<double, 3>;
double Dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec Unit(Vec v) {
  const double length = std::sqrt(Dot(v, v));
  return {v[0] / length, v[1] / length, v[2] / length};
}
Vec RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return Unit({g(rng), g(rng), g(rng)});
}

// The identity, packed: the transfer matrix of an unoccluded vertex.
std::vector<float> PackedIdentity() {
  std::vector<float> m(PackedMatrixSize(kLmax), 0.0f);
  for (size_t i = 0; i < kCount; ++i) m[PackedIndex(i, i, kCount)] = 1;
  return m;
}

// GGX as glTF writes it, from scratch: D, the height-correlated Smith visibility, Schlick's F,
// times the cosine; zero below the horizon.
double GgxKernel(const Vec& n, const Vec& v, const Vec& s, double roughness, double f0) {
  const double nl = Dot(n, s), nv = std::max(Dot(n, v), 1e-9);
  if (nl <= 0) return 0;
  const Vec h = Unit({v[0] + s[0], v[1] + s[1], v[2] + s[2]});
  const double a = std::max(1e-3, roughness * roughness), a2 = a * a, nh = Dot(n, h);
  const double d = a2 / (kPi * std::pow(nh * nh * (a2 - 1) + 1, 2));
  const double vis =
      0.5 / (nl * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(nl * nl * (1 - a2) + a2));
  const double f = f0 + (1 - f0) * std::pow(1 - Dot(v, h), 5);
  return d * vis * f * nl;
}

// The exit radiance of one channel through the runtime, for an unoccluded vertex.
double RuntimeExit(const Brdf& brdf, const GgxTable* table, const Vec& n, const Vec& v, const double* light,
                   float f0) {
  const float nf[3] = {float(n[0]), float(n[1]), float(n[2])},
              vf[3] = {float(v[0]), float(v[1]), float(v[2])};
  float scale[kCount], bias[kCount], l[kCount];
  for (int k = 0; k < kCount; ++k) l[k] = float(light[k]);
  BrdfKernel(brdf, table, kLmax, nf, vf, scale, bias);
  return GlossyExit({.lmax = kLmax}, PackedIdentity().data(), 0, l, scale, bias, f0);
}

// A band-limited random light, positive enough to look like one.
std::array<double, kCount> RandomLight(std::mt19937& rng) {
  std::normal_distribution<double> g;
  std::array<double, kCount> l{};
  for (int k = 0; k < kCount; ++k) l[size_t(k)] = 0.4 * g(rng);
  l[0] = 3;
  return l;
}

double LightAt(const std::array<double, kCount>& l, double x, double y, double z) {
  double basis[kCount];
  EvalSh(kLmax, x, y, z, basis);
  double sum = 0;
  for (int k = 0; k < kCount; ++k) sum += l[size_t(k)] * basis[k];
  return sum;
}

const GgxTable& Table() {
  static const GgxTable table(kLmax);
  return table;
}

// Lambda_l = (N + 1) integral_0^1 t^N P_l(t) dt, by a fine midpoint rule with Legendre polynomials
// from their explicit formulas.
TEST(Glossy, PhongZonalFactorsAreTheLobesLegendreIntegrals) {
  const auto legendre = [](int l, double t) {
    switch (l) {
      case 0:
        return 1.0;
      case 1:
        return t;
      case 2:
        return 0.5 * (3 * t * t - 1);
      default:
        return 0.5 * (5 * t * t * t - 3 * t);
    }
  };
  for (const double n : {0.0, 1.0, 7.0, 64.0, 500.0}) {
    const std::vector<double> lambda = PhongZonal(n, 3);
    for (int l = 0; l <= 3; ++l) {
      constexpr int kSteps = 400000;
      double sum = 0;
      for (int i = 0; i < kSteps; ++i) {
        const double t = (i + 0.5) / kSteps;
        sum += std::pow(t, n) * legendre(l, t);
      }
      EXPECT_NEAR(lambda[size_t(l)], (n + 1) * sum / kSteps, 1e-6) << "N " << n << " l " << l;
    }
  }
  // N = 1 is the clamped cosine over pi: pi, 2 pi / 3, pi / 4, 0 and -pi / 24, over pi.
  const std::vector<double> cosine = PhongZonal(1, 4);
  const double expected[] = {1, 2.0 / 3, 0.25, 0, -1.0 / 24};
  for (int l = 0; l <= 4; ++l) EXPECT_NEAR(cosine[size_t(l)], expected[l], 1e-12) << l;
}

// The closed form: an unshadowed Phong surface's exit radiance is the light convolved with the
// lobe, at the mirror direction of the view. Against integral L(s) (N+1)/(2 pi) max(0, r.s)^N ds.
TEST(Glossy, UnshadowedPhongIsTheLightConvolvedAtTheMirrorDirection) {
  std::mt19937 rng(3);
  for (const float exponent : {1.0f, 8.0f, 40.0f}) {
    for (int trial = 0; trial < 4; ++trial) {
      const auto light = RandomLight(rng);
      const Vec n = RandomUnit(rng);
      Vec v = RandomUnit(rng);
      if (Dot(n, v) < 0) v = {-v[0], -v[1], -v[2]};
      const double nv = Dot(n, v);
      const Vec r = {2 * nv * n[0] - v[0], 2 * nv * n[1] - v[1], 2 * nv * n[2] - v[2]};
      double direct = 0;
      ForEachGridDirection(600, [&](double x, double y, double z, double w) {
        const double c = r[0] * x + r[1] * y + r[2] * z;
        if (c > 0) direct += w * LightAt(light, x, y, z) * (exponent + 1) / (2 * kPi) * std::pow(c, exponent);
      });
      const double runtime = RuntimeExit({BrdfModel::kPhong, exponent, 0}, nullptr, n, v, light.data(), 1.0f);
      EXPECT_NEAR(runtime, direct, 2e-3 * std::abs(direct)) << "N " << exponent << " trial " << trial;
    }
  }
}

// The GGX table, turned into the world frame, against the BRDF integrated directly (a different
// quadrature: a uniform grid of the sphere, no importance sampling), for the coefficients of the
// kernel at several roughnesses, views and normals.
TEST(Glossy, GgxKernelMatchesTheBrdfIntegratedDirectly) {
  std::mt19937 rng(5);
  for (const float roughness : {0.35f, 0.6f, 1.0f}) {
    for (const double view_degrees : {0.0, 30.0, 60.0, 80.0}) {
      const Vec n = RandomUnit(rng);
      // A view at that angle from n, about a random axis.
      const Vec side = RandomUnit(rng);
      const Vec t =
          Unit({side[0] - Dot(side, n) * n[0], side[1] - Dot(side, n) * n[1], side[2] - Dot(side, n) * n[2]});
      const double a = view_degrees * kPi / 180;
      const Vec v = Unit({std::cos(a) * n[0] + std::sin(a) * t[0], std::cos(a) * n[1] + std::sin(a) * t[1],
                          std::cos(a) * n[2] + std::sin(a) * t[2]});
      for (const double f0 : {0.04, 1.0}) {
        double direct[kCount] = {}, basis[kCount];
        ForEachGridDirection(700, [&](double x, double y, double z, double w) {
          const double k = GgxKernel(n, v, {x, y, z}, roughness, f0);
          if (k == 0) return;
          EvalSh(kLmax, x, y, z, basis);
          for (int i = 0; i < kCount; ++i) direct[i] += w * k * basis[i];
        });
        const float nf[3] = {float(n[0]), float(n[1]), float(n[2])},
                    vf[3] = {float(v[0]), float(v[1]), float(v[2])};
        float scale[kCount], bias[kCount];
        BrdfKernel({BrdfModel::kGgx, 0, roughness}, &Table(), kLmax, nf, vf, scale, bias);
        for (int i = 0; i < kCount; ++i)
          EXPECT_NEAR(f0 * scale[i] + bias[i], direct[i], 0.01 * std::abs(direct[0]) + 1e-4)
              << "roughness " << roughness << " view " << view_degrees << " f0 " << f0 << " k " << i;
      }
    }
  }
}

// A white surface that absorbs nothing, under a constant light, returns that light: Lambert and
// the Phong lobe exactly, GGX with F0 = 1 nearly so when smooth (single scattering loses a little
// to masking, more as it roughens, never gains).
TEST(Glossy, WhiteSurfacesInTheFurnaceReturnTheLight) {
  std::array<double, kCount> light{};
  light[0] = 2 * std::sqrt(4 * kPi);  // radiance 2 from every direction
  std::mt19937 rng(9);
  for (int trial = 0; trial < 5; ++trial) {
    const Vec n = RandomUnit(rng);
    Vec v = RandomUnit(rng);
    if (Dot(n, v) < 0.2) v = Unit({v[0] + n[0], v[1] + n[1], v[2] + n[2]});
    EXPECT_NEAR(RuntimeExit({BrdfModel::kLambert, 1, 0}, nullptr, n, v, light.data(), 1), 2, 1e-5);
    for (const float e : {0.0f, 5.0f, 300.0f})
      EXPECT_NEAR(RuntimeExit({BrdfModel::kPhong, e, 0}, nullptr, n, v, light.data(), 1), 2, 1e-5) << e;
    const double smooth = RuntimeExit({BrdfModel::kGgx, 0, 0.1f}, &Table(), n, v, light.data(), 1),
                 rough = RuntimeExit({BrdfModel::kGgx, 0, 1.0f}, &Table(), n, v, light.data(), 1);
    EXPECT_GT(smooth, 0.97 * 2);
    EXPECT_LE(smooth, 2 * 1.001);
    EXPECT_LT(rough, smooth);
    EXPECT_GT(rough, 0.2 * 2);
  }
}

// Reciprocity, f(v, s) = f(s, v), seen through the table: C_ij = integral over views of
// Y_i(v) (n.v) k_j(v) dv is the double projection of f (n.s)(n.v), which must be symmetric.
TEST(Glossy, GgxTableIsReciprocal) {
  for (const float roughness : {0.3f, 0.7f}) {
    double c[kCount][kCount] = {}, basis[kCount];
    const float n[3] = {0, 0, 1};
    ForEachGridDirection(120, [&](double x, double y, double z, double w) {
      if (z <= 0) return;
      const float v[3] = {float(x), float(y), float(z)};
      float scale[kCount], bias[kCount];
      BrdfKernel({BrdfModel::kGgx, 0, roughness}, &Table(), kLmax, n, v, scale, bias);
      EvalSh(kLmax, x, y, z, basis);
      for (int i = 0; i < kCount; ++i)
        for (int j = 0; j < kCount; ++j) c[i][j] += w * basis[i] * z * (0.5 * scale[j] + bias[j]);
    });
    double largest = 0;
    for (int i = 0; i < kCount; ++i)
      for (int j = 0; j < kCount; ++j) largest = std::max(largest, std::abs(c[i][j]));
    for (int i = 0; i < kCount; ++i)
      for (int j = i + 1; j < kCount; ++j)
        EXPECT_NEAR(c[i][j], c[j][i], 0.01 * largest) << "roughness " << roughness << " " << i << "," << j;
  }
}

// Turning the normal, the view and the light together changes nothing, including views that
// approach the normal, where the local frame's tangent is arbitrary.
TEST(Glossy, ExitRadianceIsIndependentOfTheFrame) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    const auto light = RandomLight(rng);
    const Vec n = RandomUnit(rng);
    const Vec side = RandomUnit(rng);
    for (const double tilt : {0.5, 1e-3, 1e-7, 0.0}) {
      const Vec v = Unit({n[0] + tilt * side[0], n[1] + tilt * side[1], n[2] + tilt * side[2]});
      const Mat3 turn = RotationYawPitch(37 + 50 * trial, 11 - 7 * trial);
      const auto turned = [&](const Vec& a) { return prt::Apply(turn, a); };
      std::array<float, kCount> lf, lt;
      for (int k = 0; k < kCount; ++k) lf[size_t(k)] = float(light[size_t(k)]);
      ShRotation(turn, kLmax).Apply(lf.data(), lt.data());
      std::array<double, kCount> light_turned{};
      for (int k = 0; k < kCount; ++k) light_turned[size_t(k)] = lt[size_t(k)];
      for (const Brdf& brdf : {Brdf{BrdfModel::kGgx, 0, 0.4f}, Brdf{BrdfModel::kPhong, 20, 0}}) {
        const double here = RuntimeExit(brdf, &Table(), n, v, light.data(), 0.3f),
                     there = RuntimeExit(brdf, &Table(), turned(n), turned(v), light_turned.data(), 0.3f);
        EXPECT_NEAR(here, there, 1e-4 * std::abs(here) + 1e-5) << "trial " << trial << " tilt " << tilt;
      }
    }
  }
}

// A view from below the horizon (interpolated normals give them at silhouettes) is the grazing view
// above it: continuous across n.v = 0, never a lobe turned into the surface.
TEST(Glossy, ViewsBelowTheHorizonAreTakenAsGrazing) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 5; ++trial) {
    const auto light = RandomLight(rng);
    const Vec n = RandomUnit(rng), side = RandomUnit(rng);
    const Vec t =
        Unit({side[0] - Dot(side, n) * n[0], side[1] - Dot(side, n) * n[1], side[2] - Dot(side, n) * n[2]});
    const Vec below = Unit({t[0] - 0.4 * n[0], t[1] - 0.4 * n[1], t[2] - 0.4 * n[2]});
    for (const Brdf& brdf : {Brdf{BrdfModel::kGgx, 0, 0.5f}, Brdf{BrdfModel::kPhong, 10, 0}})
      EXPECT_NEAR(RuntimeExit(brdf, &Table(), n, below, light.data(), 0.5f),
                  RuntimeExit(brdf, &Table(), n, t, light.data(), 0.5f), 1e-4)
          << "trial " << trial;
    const Vec opposite = {-n[0], -n[1], -n[2]};
    EXPECT_TRUE(
        std::isfinite(RuntimeExit({BrdfModel::kGgx, 0, 0.5f}, &Table(), n, opposite, light.data(), 0.5f)));
  }
}

}  // namespace
}  // namespace prt

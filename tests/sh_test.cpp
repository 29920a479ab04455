// SH basis, rotation and projection against independent definitions.
#include "prts/sh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "io/image_io.h"
#include "pipeline/core/environment.h"
#include "pipeline/light.h"
#include "tests/sphere_grid.h"

namespace prt {
namespace {

using testing::ForEachGridDirection;

constexpr double kPi = std::numbers::pi;

// The sixteen functions of lmax 3 exactly as format/FORMAT.md writes them (polar axis z,
// Condon-Shortley phase, k = l(l+1)+m), against EvalSh's recurrence at random directions.
TEST(Sh, TheSixteenFunctionsOfTheFormatSpec) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    double x = normal(rng), y = normal(rng), z = normal(rng);
    const double n = std::sqrt(x * x + y * y + z * z);
    x /= n, y /= n, z /= n;
    const double spec[16] = {0.282094792,
                             -0.488602512 * y,
                             0.488602512 * z,
                             -0.488602512 * x,
                             1.092548431 * x * y,
                             -1.092548431 * y * z,
                             0.315391565 * (3 * z * z - 1),
                             -1.092548431 * x * z,
                             0.546274215 * (x * x - y * y),
                             -0.590043590 * y * (3 * x * x - y * y),
                             2.890611442 * x * y * z,
                             -0.457045799 * y * (5 * z * z - 1),
                             0.373176333 * z * (5 * z * z - 3),
                             -0.457045799 * x * (5 * z * z - 1),
                             1.445305721 * z * (x * x - y * y),
                             -0.590043590 * x * (x * x - 3 * y * y)};
    double got[16];
    EvalSh(3, x, y, z, got);
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(got[k], spec[k], 1e-8) << "k = " << k;
  }
}

TEST(Sh, OrthonormalUpToLmax7) {
  const int lmax = 7, k = ShCoeffCount(lmax);
  std::vector<double> gram(size_t(k) * k, 0.0), y(k);
  ForEachGridDirection(400, [&](double x, double yy, double z, double w) {
    EvalSh(lmax, x, yy, z, y.data());
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b) gram[a * k + b] += w * y[a] * y[b];
  });
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b) EXPECT_NEAR(gram[a * k + b], a == b ? 1.0 : 0.0, 2e-4) << a << "," << b;
}

TEST(Sh, RotationMovesTheFunction) {
  const int lmax = 6, k = ShCoeffCount(lmax);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> f(k), g(k);
  for (float& c : f) c = u(rng);
  const Mat3 r = RotationYawPitch(37, -71);
  ShRotation(r, lmax).Apply(f.data(), g.data());
  std::vector<double> y(k), yr(k);
  for (int trial = 0; trial < 40; ++trial) {
    std::array<double, 3> w = {u(rng), u(rng), u(rng)};
    const double l = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (double& c : w) c /= l;
    const std::array<double, 3> rw = Apply(r, w);
    EvalSh(lmax, w[0], w[1], w[2], y.data());
    EvalSh(lmax, rw[0], rw[1], rw[2], yr.data());
    double fw = 0, grw = 0;
    for (int i = 0; i < k; ++i) fw += f[i] * y[i], grw += g[i] * yr[i];
    EXPECT_NEAR(fw, grw, 1e-4);
  }
}

TEST(Sh, RotationByIdentityAndFullTurnIsIdentity) {
  const int lmax = 7, k = ShCoeffCount(lmax);
  std::vector<float> f(k), g(k);
  for (int i = 0; i < k; ++i) f[i] = float(std::sin(i + 1.0));
  for (double yaw : {0.0, 360.0}) {
    ShRotation(RotationYawPitch(yaw, 0), lmax).Apply(f.data(), g.data());
    for (int i = 0; i < k; ++i) EXPECT_NEAR(g[i], f[i], 1e-5);
  }
}

// L(w) = a + b y projects onto Y0 and Y1 only: with Y0 = c0 and Y1 = -c1 y,
// l0 = a / c0 * (c0^2 * 4 pi) ... = a sqrt(4 pi) and l1 = -b / c1 (since y = -Y1 / c1).
TEST(Sh, ProjectionOfASyntheticExrMatchesTheKnownCoefficients) {
  const int width = 256, height = 128;
  const double a = 2.0, b = 0.5;
  std::vector<float> rgb(size_t(width) * height * 3);
  for (int j = 0; j < height; ++j) {
    // The pixel-average of cos(theta) over the row, so the discretisation is exact.
    const double t0 = kPi * j / height, t1 = kPi * (j + 1) / height;
    const double mean_y =
        (std::sin(t1) * std::sin(t1) - std::sin(t0) * std::sin(t0)) / 2 / (std::cos(t0) - std::cos(t1));
    for (int i = 0; i < width; ++i)
      for (int c = 0; c < 3; ++c) rgb[(size_t(j) * width + i) * 3 + c] = float((a + b * mean_y) * (c + 1));
  }
  const std::string path = (std::filesystem::temp_directory_path() / "prt_sh_test.exr").string();
  ASSERT_TRUE(WriteExr(path, width, height, rgb).ok());
  Result<Environment> env = ReadExrEnvironment(path);
  ASSERT_TRUE(env.ok()) << env.status().message();
  const ShLight light = ProjectEnvironment(env.value(), 2);
  const double c1 = std::sqrt(3 / (4 * kPi));
  for (int c = 0; c < 3; ++c) {
    const float* l = &light.coeffs[c * 9];
    EXPECT_NEAR(l[0], a * std::sqrt(4 * kPi) * (c + 1), 1e-3 * (c + 1));
    EXPECT_NEAR(l[1], -b / c1 * (c + 1), 2e-3 * (c + 1));
    for (int i = 2; i < 9; ++i) EXPECT_NEAR(l[i], 0.0, 2e-3 * (c + 1)) << i;
  }
  std::filesystem::remove(path);
}

// A marker map: red at the image centre, green a quarter of the width to its right, blue at the
// top. Read by default as Blender and three.js do (three.js's equirectUv, written out here:
// u = atan2(z, x) / 2 pi + 0.5, v = asin(y) / pi + 0.5 with v = 1 the top row), red lies along +x
// and green along +z; with --env-centre -z, red along -z and green along +x. Checked both by
// looking up the map and by the direction of each colour's band-1 SH (Y_1 = c (-y, z, -x)).
TEST(Sh, EnvironmentMarkersFaceWhereBlenderAndThreeJsPutThem) {
  const int width = 256, height = 128;
  std::vector<float> rgb(size_t(width) * height * 3, 0.0f);
  const auto mark = [&](double u, double v, int channel) {
    for (int dj = -3; dj < 3; ++dj)
      for (int di = -3; di < 3; ++di) {
        const int i = (int(u * width) + di + width) % width,
                  j = std::clamp(int((1 - v) * height) + dj, 0, height - 1);
        rgb[(size_t(j) * width + i) * 3 + channel] = 100.0f;
      }
  };
  mark(0.5, 0.5, 0);
  mark(0.75, 0.5, 1);
  for (int i = 0; i < width; ++i) rgb[size_t(i) * 3 + 2] = 100.0f;  // the top row
  const std::string path = (std::filesystem::temp_directory_path() / "prt_marker_test.exr").string();
  ASSERT_TRUE(WriteExr(path, width, height, rgb).ok());
  const auto dominant = [](const ShLight& l, int c) {
    const float* k = &l.coeffs[size_t(c) * 4];
    const double d[3] = {-k[3], -k[1], k[2]}, n = std::hypot(d[0], d[1], d[2]);
    return std::array<double, 3>{d[0] / n, d[1] / n, d[2] / n};
  };
  const auto expect_along = [](const std::array<double, 3>& d, const std::array<double, 3>& want,
                               const char* what) {
    EXPECT_GT(d[0] * want[0] + d[1] * want[1] + d[2] * want[2], 0.99) << what;
  };
  for (const LatLongCentre centre : {LatLongCentre::kPlusX, LatLongCentre::kMinusZ}) {
    Result<Environment> env = LoadEnvironment(path, centre);
    ASSERT_TRUE(env.ok()) << env.status().message();
    const bool plus_x = centre == LatLongCentre::kPlusX;
    const std::array<double, 3> red =
        plus_x ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 0, -1};
    const std::array<double, 3> green =
        plus_x ? std::array<double, 3>{0, 0, 1} : std::array<double, 3>{1, 0, 0};
    EXPECT_GT(Lookup(env.value(), red)[0], 50.0f);
    EXPECT_GT(Lookup(env.value(), green)[1], 50.0f);
    EXPECT_GT(Lookup(env.value(), {0, 1, 0})[2], 50.0f);
    const ShLight light = ProjectEnvironment(env.value(), 1);
    expect_along(dominant(light, 0), red, plus_x ? "red, +x" : "red, -z");
    expect_along(dominant(light, 1), green, plus_x ? "green, +x" : "green, -z");
    expect_along(dominant(light, 2), {0, 1, 0}, "blue");
  }
  // three.js's own mapping at random directions against the default Lookup, pixel for pixel:
  // a map whose every pixel holds its own column index.
  Environment columns;
  columns.width = width;
  columns.height = height;
  columns.rgb.resize(size_t(width) * height * 3);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) columns.rgb[(size_t(j) * width + i) * 3] = float(i);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int n = 0; n < 200; ++n) {
    std::array<double, 3> d{g(rng), g(rng), g(rng)};
    const double len = std::hypot(d[0], d[1], d[2]);
    for (double& x : d) x /= len;
    const double u = std::atan2(d[2], d[0]) / (2 * kPi) + 0.5;
    const double column = u * width - 0.5;               // between pixel centres
    if (column < 0.5 || column > width - 1.5) continue;  // away from the wrap
    EXPECT_NEAR(Lookup(columns, d)[0], column, 1e-3) << "u " << u;
  }
  std::filesystem::remove(path);
}

TEST(Sh, NegativePixelsAreClampedBeforeProjection) {
  Environment env = ConstantEnvironment(1.0f);
  for (size_t i = 0; i < env.rgb.size(); i += 2) env.rgb[i] = -5.0f;  // half the samples negative
  Environment clamped = env;
  for (float& v : clamped.rgb) v = std::max(v, 0.0f);
  const ShLight a = ProjectEnvironment(env, 2), b = ProjectEnvironment(clamped, 2);
  for (size_t i = 0; i < a.coeffs.size(); ++i) EXPECT_FLOAT_EQ(a.coeffs[i], b.coeffs[i]);
  EXPECT_GT(a.coeffs[0], 0.0f);
}

// The projection's row factorisation and frame rotation against the plain sum it replaces: per
// pixel, per Gauss-Legendre node, EvalSh at the node's world direction. Random radiance, every
// band up to kMaxLmax, both map centres, a width that is not a power of two.
TEST(Sh, FactorisedProjectionMatchesThePerPixelSum) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> radiance(0.0f, 4.0f);
  for (const LatLongCentre centre : {LatLongCentre::kPlusX, LatLongCentre::kMinusZ}) {
    Environment env;
    env.width = 90;
    env.height = 44;
    env.centre = centre;
    env.rgb.resize(size_t(env.width) * env.height * 3);
    for (float& v : env.rgb) v = radiance(rng);
    const int lmax = kMaxLmax, k = ShCoeffCount(lmax);
    std::vector<double> slow(size_t(3) * k, 0.0), y(k);
    for (int j = 0; j < env.height; ++j) {
      const double z0 = std::cos(kPi * j / env.height), z1 = std::cos(kPi * (j + 1) / env.height);
      const double zmid = 0.5 * (z0 + z1), zhalf = 0.5 * (z0 - z1), solid = 2 * kPi / env.width * (z0 - z1);
      for (int i = 0; i < env.width; ++i)
        for (const double z : {zmid - zhalf / std::sqrt(3.0), zmid + zhalf / std::sqrt(3.0)}) {
          const std::array<double, 3> d =
              LatLongDirection(centre, (i + 0.5) / env.width, z, std::sqrt(1 - z * z));
          EvalSh(lmax, d[0], d[1], d[2], y.data());
          for (int c = 0; c < 3; ++c)
            for (int q = 0; q < k; ++q)
              slow[size_t(c) * k + q] += 0.5 * solid * env.rgb[(size_t(j) * env.width + i) * 3 + c] * y[q];
        }
    }
    const ShLight fast = ProjectEnvironment(env, lmax);
    ASSERT_EQ(fast.coeffs.size(), slow.size());
    for (size_t q = 0; q < slow.size(); ++q)
      EXPECT_NEAR(fast.coeffs[q], slow[q], 2e-6 * std::abs(slow[0]) + 1e-6)
          << "coefficient " << q % k << " channel " << q / k
          << (centre == LatLongCentre::kPlusX ? " +x" : " -z");
  }
}

TEST(Sh, ConstantEnvironmentProjectsOntoDcOnly) {
  const ShLight light = ProjectEnvironment(ConstantEnvironment(1.0f), 3);
  EXPECT_NEAR(light.coeffs[0], std::sqrt(4 * kPi), 1e-5);
  for (int i = 1; i < 16; ++i) EXPECT_NEAR(light.coeffs[i], 0.0, 1e-5);
}

}  // namespace
}  // namespace prt

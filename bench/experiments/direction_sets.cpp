// The direction-set experiment (docs/BENCHMARKS.md, "Direction sets tried"): would another set of
// directions reach the same transfer error with fewer rays than the bake's shared spherical
// Fibonacci lattice (pipeline/core/directions.h)?
//
// Each candidate traces the same vertices, from the same contact-robust origins (RayOrigin with
// the bake's sectors), shadowed, lmax 3, grey albedo 1, and is measured against its own converged
// answer at --reference-rays, as prtbench convergence measures the bake. The candidates that live
// in a vertex's own frame (z along its normal, F = Rz(a) Ry(b)) evaluate the SH at each world
// direction here; a bake would project over one local table and turn the result by the SH rotation
// of F, which gives the same numbers up to rounding, so the errors here are the errors such a bake
// would have. Only the error per ray is compared: a ray costs the same in every set.
//
// Under the bake's own row it also asks whether the rays could be spread unevenly: the share of
// vertices with no blocked ray, an oracle's per-vertex count (a bound), and a pilot-based count a
// bake could actually run (AdaptiveTrace). The nested sets (direction i the same whatever the
// count) are also studied with counts per vertex that throw no ray away (ProgressiveStudy).
//
//   build/bin/direction_sets [--mesh M] [--reference-rays R] [--json]
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "prts/sh.h"
#include "pipeline/transfer/transfer.h"

namespace {

using namespace prt;
using nlohmann::ordered_json;

constexpr int kLmax = 3, kCoeffs = 16;
constexpr double kPi = std::numbers::pi, kGolden = std::numbers::phi - 1;

// A set in the vertex's frame: directions with z > 0, each with its factor c_j (the cosine when the
// density is uniform, 1 when it is the cosine itself) and the set's weight, so that
// integral V max(0, n.w) f(w) dw ~= weight * sum_j c_j V_j f(w_j).
struct LocalSet {
  std::vector<std::array<double, 3>> dirs;
  std::vector<double> factor;
  double weight = 0;
};

// The disc's Fibonacci spiral (ring j at r^2 = (j + 1/2) / n, the golden angle apart) lifted to the
// hemisphere by Malley's method: cosine-distributed, its centre on the normal.
LocalSet CosineSpiral(int n) {
  LocalSet s;
  for (int j = 0; j < n; ++j) {
    const double r2 = (j + 0.5) / n, r = std::sqrt(r2), phi = 2 * kPi * std::fmod(j * kGolden, 1.0);
    s.dirs.push_back({r * std::cos(phi), r * std::sin(phi), std::sqrt(1 - r2)});
    s.factor.push_back(1);
  }
  s.weight = kPi / n;
  return s;
}

// A golden-ratio lattice in the unit square, mapped to the disc by Shirley and Chiu's concentric
// map (no spiral centre, little distortion), lifted by Malley's method: cosine-distributed.
LocalSet CosineSquare(int n) {
  LocalSet s;
  for (int j = 0; j < n; ++j) {
    const double u = 2 * (j + 0.5) / n - 1, v = 2 * std::fmod(j * kGolden + 0.5, 1.0) - 1;
    double r = 0, phi = 0;
    if (std::abs(u) > std::abs(v)) {
      r = u, phi = kPi / 4 * (v / u);
    } else if (v != 0) {
      r = v, phi = kPi / 2 - kPi / 4 * (u / v);
    }
    const double x = r * std::cos(phi), y = r * std::sin(phi);
    s.dirs.push_back({x, y, std::sqrt(std::max(0.0, 1 - x * x - y * y))});
    s.factor.push_back(1);
  }
  s.weight = kPi / n;
  return s;
}

// The upper half of the bake's 2n-point spherical Fibonacci lattice, with its pole on the normal
// (uniform in z, one point per band), each weighted by its cosine.
LocalSet UniformSpiral(int n) {
  LocalSet s;
  for (int j = 0; j < n; ++j) {
    const double z = 1 - (j + 0.5) / n, r = std::sqrt(1 - z * z), phi = 2 * kPi * std::fmod(j * kGolden, 1.0);
    s.dirs.push_back({r * std::cos(phi), r * std::sin(phi), z});
    s.factor.push_back(z);
  }
  s.weight = 2 * kPi / n;
  return s;
}

// The bake's own lattice of 2n points turned by the bake's rotation for seed 1, read in the vertex's
// frame: the points above the frame's horizon (about n), each weighted by its cosine. The world
// set's quality, but the same half for every vertex, so a tracer loops over n directions, not 2n.
LocalSet TurnedLattice(int n) {
  const DirectionSet world = MakeDirectionSet(2 * n, 0, 1);
  LocalSet s;
  for (size_t j = 0; j < world.size(); ++j)
    if (world.z[j] > 0) {
      s.dirs.push_back({world.x[j], world.y[j], world.z[j]});
      s.factor.push_back(world.z[j]);
    }
  s.weight = world.weight;
  return s;
}

// The 2n-point lattice turned by the rotation `seed` draws, in the world: the points above the
// vertex's horizon, each weighted by its cosine.
LocalSet WorldLattice(int n, uint64_t seed, const float normal[3]) {
  const DirectionSet world = MakeDirectionSet(2 * n, 0, seed);
  LocalSet s;
  for (size_t j = 0; j < world.size(); ++j) {
    const double c = normal[0] * world.x[j] + normal[1] * world.y[j] + normal[2] * world.z[j];
    if (c > 0) {
      s.dirs.push_back({world.x[j], world.y[j], world.z[j]});
      s.factor.push_back(c);
    }
  }
  s.weight = world.weight;
  return s;
}

// The bake's own lattice (seed 1).
LocalSet BakeLattice(int n, size_t, const float normal[3]) { return WorldLattice(n, 1, normal); }

// The lattice turned by a rotation of the vertex's own (seeded by its id): neighbouring vertices
// sample different directions, scrambling the set across them.
LocalSet ScrambledLattice(int n, size_t vertex, const float normal[3]) {
  return WorldLattice(n, 0x9e3779b97f4a7c15ull * (vertex + 1), normal);
}

// Nested sequences: direction i is the same whatever the count, so that a vertex's first rays are
// part of any larger set of its own (what a progressive, per-vertex ray count needs). Each maps a
// sequence in the unit square to the sphere as the bake's lattice does (z = 1 - 2u, phi = 2 pi v,
// equal-area), shifted by fixed offsets (a Cranley-Patterson rotation) so that no point sits on a pole.
uint32_t ReverseBits(uint32_t x) {
  x = (x << 16) | (x >> 16);
  x = ((x & 0x00ff00ffu) << 8) | ((x & 0xff00ff00u) >> 8);
  x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
  x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
  return ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
}

// The first 2n points of a nested sequence (u_i, v_i in [0, 1) as 32-bit fractions), all of them, each
// weighted by its cosine (0 below the horizon: not traced), so that index i is the sequence's own.
LocalSet NestedSet(int n, const float normal[3], void (*point)(uint32_t, uint32_t&, uint32_t&)) {
  LocalSet s;
  for (uint32_t i = 0; i < uint32_t(2 * n); ++i) {
    uint32_t u = 0, v = 0;
    point(i, u, v);
    const double z = 1 - 2 * std::fmod(u * 0x1p-32 + 0.3183, 1.0), r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = 2 * kPi * std::fmod(v * 0x1p-32 + 0.6180, 1.0);
    const std::array<double, 3> d = {r * std::cos(phi), r * std::sin(phi), z};
    s.dirs.push_back(d);
    s.factor.push_back(std::max(0.0, normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2]));
  }
  s.weight = 2 * kPi / n;
  return s;
}

// An extensible rank-1 lattice in base 2 (Hickernell et al. 2000): u_i the bit reversal of i, v_i = u_i g
// mod 1, so that the first 2^m points are the Korobov lattice (j / 2^m, j g / 2^m) for every m. The
// generator g = 6769 was searched for (over odd g < 2^13) for the smallest largest partial quotient of
// g / 2^m over m = 7..13 (64 to 4,096 rays): it is 8. A Fibonacci lattice's are all 1, and no odd g
// does better than 8 over those m, so some counts are always worse than the bake's lattice.
void ExtensibleLattice(uint32_t i, uint32_t& u, uint32_t& v) {
  u = ReverseBits(i);
  v = u * 6769u;  // mod 2^32
}

// Sobol's first two dimensions, each scrambled by Owen's nested uniform scrambling (the hash form of
// Burley 2020): every prefix of 2^m points is a (0, m, 2)-net.
uint32_t OwenScramble(uint32_t x, uint32_t seed) {
  x = ReverseBits(x);
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return ReverseBits(x);
}
void OwenSobol(uint32_t i, uint32_t& u, uint32_t& v) {
  uint32_t second = 0, direction = 1u << 31;
  for (uint32_t bits = i; bits; bits >>= 1, direction ^= direction >> 1)
    if (bits & 1) second ^= direction;
  u = OwenScramble(ReverseBits(i), 0x2545f491u);
  v = OwenScramble(second, 0x9e3779b9u);
}

LocalSet NestedLattice(int n, size_t, const float normal[3]) {
  return NestedSet(n, normal, ExtensibleLattice);
}
LocalSet NestedSobol(int n, size_t, const float normal[3]) { return NestedSet(n, normal, OwenSobol); }

struct Candidate {
  const char* name;
  LocalSet (*make)(int);  // in the vertex's frame; null: a world set (below)
  // Without `make`: null for the bake's own set, traced by PointTransfer, else a world set per vertex.
  LocalSet (*make_world)(int, size_t, const float*) = nullptr;
  // Estimate only what is blocked: T = (1/pi) (integral max(0, n.w) Y dw - weight sum_blocked c_j Y_j),
  // the first term exact by Funk-Hecke (lambda_l Y(n)). Exact where nothing is blocked.
  bool control_variate = false;
  // A nested world set: also studied with a progressive count per vertex (ProgressiveStudy).
  bool nested = false;
};
constexpr Candidate kCandidates[] = {{"bake: world spherical Fibonacci", nullptr},
                                     {"cosine: disc spiral", CosineSpiral},
                                     {"cosine: square lattice", CosineSquare},
                                     {"uniform: spiral, pole on the normal", UniformSpiral},
                                     {"uniform: the bake's lattice turned", TurnedLattice},
                                     {"world: lattice turned per vertex", nullptr, ScrambledLattice},
                                     {"world: the bake's, control variate", nullptr, BakeLattice, true},
                                     {"nested: extensible lattice", nullptr, NestedLattice, false, true},
                                     {"nested: Owen-scrambled Sobol", nullptr, NestedSobol, false, true}};

// Transfer of every vertex (kCoeffs per vertex) with `rays` directions above the horizon.
// Transfer of every vertex; with the bake's set, `unblocked` counts the vertices none of whose rays
// was blocked (the ones a per-vertex adaptive ray count could stop early on).
std::vector<double> Trace(const Candidate& c, const Scene& scene, const RayScene& rays,
                          const PointSectors& sectors, int n, std::atomic<size_t>* unblocked = nullptr) {
  TransferOptions o;
  o.lmax = kLmax;
  o.rays = n;
  const TransferContext ctx = MakeTransferContext(o, scene, &rays);  // the origins' offsets and sectors
  const LocalSet local = c.make ? c.make(n) : LocalSet{};
  std::vector<double> out(scene.vertex_count() * kCoeffs);
  tbb::parallel_for(size_t(0), scene.vertex_count(), [&](size_t v) {
    const float* p = &scene.positions[3 * v];
    const float* nrm = &scene.normals[3 * v];
    const float white[3] = {1, 1, 1};
    if (!c.make && !c.make_world) {
      std::vector<float> weights(ctx.directions.size()), t(kCoeffs);
      PointTransfer(ctx, p, nrm, white, t.data(), weights, ViewOf(sectors, v));
      for (int k = 0; k < kCoeffs; ++k) out[v * kCoeffs + k] = t[k];
      bool open = true;  // every direction above the horizon kept its cosine weight
      for (size_t j = 0; j < weights.size(); ++j) {
        const float cosine =
            nrm[0] * ctx.directions.x[j] + nrm[1] * ctx.directions.y[j] + nrm[2] * ctx.directions.z[j];
        open &= !(cosine > 0) || weights[j] > 0;
      }
      if (unblocked && open) ++*unblocked;
      return;
    }
    const LocalSet own = c.make_world ? c.make_world(n, v, nrm) : LocalSet{};
    const LocalSet& set = c.make_world ? own : local;
    const double s = std::hypot(double(nrm[0]), double(nrm[1])), len = std::hypot(s, double(nrm[2]));
    const double cb = nrm[2] / len, sb = s / len, ca = s > 0 ? nrm[0] / s : 1, sa = s > 0 ? nrm[1] / s : 0;
    const double identity[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const double tangent[3][3] = {{ca * cb, sa * cb, -sb}, {-sa, ca, 0}, {ca * sb, sa * sb, cb}};  // t, s, n
    const auto& frame = c.make_world ? identity : tangent;
    double sum[kCoeffs] = {}, all[kCoeffs] = {}, y[kCoeffs];
    for (size_t j = 0; j < set.dirs.size(); ++j) {
      if (!(set.factor[j] > 0)) continue;  // a nested set's direction below the horizon
      double w[3];
      for (int a = 0; a < 3; ++a)
        w[a] = set.dirs[j][0] * frame[0][a] + set.dirs[j][1] * frame[1][a] + set.dirs[j][2] * frame[2][a];
      const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      const float dir[3] = {float(w[0] / norm), float(w[1] / norm), float(w[2] / norm)};
      float origin[3];
      RayOrigin(ctx, p, nrm, ViewOf(sectors, v), j, origin);
      EvalSh(kLmax, w[0] / norm, w[1] / norm, w[2] / norm, y);
      for (int k = 0; k < kCoeffs; ++k) all[k] += set.factor[j] * y[k];
      if (rays.Occluded(origin, dir, 0.0f)) continue;
      for (int k = 0; k < kCoeffs; ++k) sum[k] += set.factor[j] * y[k];
    }
    double correction[kCoeffs] = {};  // exact unshadowed integral minus its estimate
    if (c.control_variate) {
      const double lambda[kLmax + 1] = {kPi, 2 * kPi / 3, kPi / 4, 0};  // the clamped cosine's
      EvalSh(kLmax, nrm[0] / len, nrm[1] / len, nrm[2] / len, y);
      for (int k = 0; k < kCoeffs; ++k)
        correction[k] = lambda[int(std::sqrt(k + 0.5))] * y[k] - set.weight * all[k];
    }
    for (int k = 0; k < kCoeffs; ++k) out[v * kCoeffs + k] = (sum[k] * set.weight + correction[k]) / kPi;
  });
  return out;
}

// prtbench convergence's e: RMS over vertices of the coefficient error over RMS of the reference t0.
double RelativeError(const std::vector<double>& t, const std::vector<double>& ref) {
  double sum = 0, dc = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    sum += (t[i] - ref[i]) * (t[i] - ref[i]);
    if (i % kCoeffs == 0) dc += ref[i] * ref[i];
  }
  return std::sqrt(sum / dc);
}

// An upper bound on what a per-vertex ray count could gain: each vertex's error taken as
// e_i(m) = c_i m^-0.75, c_i read off its actual error at n rays (which a real bake would have to
// estimate), and the same mean of n rays spread as n_i ~ c_i^0.8, which minimises sum_i c_i^2 n_i^-1.5.
// Returns the factor on the rays that the uniform count needs for the same RMS error.
double OracleRayFactor(const std::vector<double>& t, const std::vector<double>& ref) {
  const size_t vertices = ref.size() / kCoeffs;
  std::vector<double> c2(vertices);
  double uniform = 0, weights = 0;
  for (size_t v = 0; v < vertices; ++v) {
    for (int k = 0; k < kCoeffs; ++k) c2[v] += std::pow(t[v * kCoeffs + k] - ref[v * kCoeffs + k], 2);
    uniform += c2[v];
    weights += std::pow(c2[v], 0.4);  // c_i^0.8
  }
  double adaptive = 0;  // sum c_i^2 (n_i / n)^-1.5, with n_i / n = V c_i^0.8 / sum c^0.8
  for (size_t v = 0; v < vertices; ++v)
    if (c2[v] > 0) adaptive += c2[v] * std::pow(double(vertices) * std::pow(c2[v], 0.4) / weights, -1.5);
  return std::pow(std::sqrt(adaptive / uniform), 1 / 0.75);
}

// A per-vertex ray count a bake could run: a pilot of n/4 rays (at least 16) whose two halves (the
// lattice's even and odd directions) disagree by d_i, then each vertex traced afresh with the bake's
// set of n_i rays, n_i ~ d_i^0.8 spending the rest of the mean n, rounded to a power of two in
// [16, 8192]. The pilot's rays are counted and its estimate discarded. Returns the transfer and the
// mean rays per vertex it cast.
std::pair<std::vector<double>, double> AdaptiveTrace(const Scene& scene, const RayScene& rays,
                                                     const PointSectors& sectors, int n) {
  const size_t vertices = scene.vertex_count();
  const auto context = [&](int count) {
    TransferOptions o;
    o.lmax = kLmax;
    o.rays = count;
    return MakeTransferContext(o, scene, &rays);
  };
  const int pilot = std::max(16, n / 4);
  const TransferContext pilot_ctx = context(pilot);
  std::vector<double> disagreement(vertices);
  tbb::parallel_for(size_t(0), vertices, [&](size_t v) {
    const float* p = &scene.positions[3 * v];
    const float* nrm = &scene.normals[3 * v];
    const DirectionSet& d = pilot_ctx.directions;
    double half[2][kCoeffs] = {}, y[kCoeffs];
    for (size_t j = 0; j < d.size(); ++j) {
      const float cosine = nrm[0] * d.x[j] + nrm[1] * d.y[j] + nrm[2] * d.z[j];
      if (!(cosine > 0)) continue;
      const float dir[3] = {d.x[j], d.y[j], d.z[j]};
      float origin[3];
      RayOrigin(pilot_ctx, p, nrm, ViewOf(sectors, v), j, origin);
      if (rays.Occluded(origin, dir, 0.0f)) continue;
      EvalSh(kLmax, d.x[j], d.y[j], d.z[j], y);
      for (int k = 0; k < kCoeffs; ++k) half[j % 2][k] += cosine * y[k];
    }
    double sum = 0;
    for (int k = 0; k < kCoeffs; ++k) sum += std::pow(half[0][k] - half[1][k], 2);
    disagreement[v] = std::sqrt(sum);
  });
  double weights = 0;
  for (const double d : disagreement) weights += std::pow(d, 0.8);
  const double rest = std::max(0, n - pilot);
  std::vector<int> count(vertices);
  double cast = 0;
  for (size_t v = 0; v < vertices; ++v) {
    const double share = weights > 0 ? double(vertices) * std::pow(disagreement[v], 0.8) / weights : 1.0;
    const double want = std::clamp(rest * share, 16.0, 8192.0);
    count[v] = 1 << int(std::lround(std::log2(want)));
    cast += pilot + count[v];
  }
  std::vector<TransferContext> contexts;  // one per power of two, 16 to 8192
  for (int c = 16; c <= 8192; c *= 2) contexts.push_back(context(c));
  std::vector<double> out(vertices * kCoeffs);
  tbb::parallel_for(size_t(0), vertices, [&](size_t v) {
    const TransferContext& ctx = contexts[size_t(std::log2(count[v]) - 4)];
    std::vector<float> weights_scratch(ctx.directions.size()), t(kCoeffs);
    const float white[3] = {1, 1, 1};
    PointTransfer(ctx, &scene.positions[3 * v], &scene.normals[3 * v], white, t.data(), weights_scratch,
                  ViewOf(sectors, v));
    for (int k = 0; k < kCoeffs; ++k) out[v * kCoeffs + k] = t[k];
  });
  return {out, cast / double(vertices)};
}

// Rays to reach `target`: log-log interpolation between the rows, (rays, e) with e falling.
double RaysTo(const std::vector<std::pair<double, double>>& rows, double target) {
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i - 1].second >= target && rows[i].second <= target) {
      const double f = std::log(rows[i - 1].second / target) / std::log(rows[i - 1].second / rows[i].second);
      return std::exp(std::log(rows[i - 1].first) + f * std::log(rows[i].first / rows[i - 1].first));
    }
  return NAN;
}

// The points of `points` (mean rays, e) that no other beats on both, by rays.
std::vector<std::pair<double, double>> ParetoFront(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end());
  std::vector<std::pair<double, double>> front;
  for (const auto& p : points)
    if (front.empty() || p.second < front.back().second) front.push_back(p);
  return front;
}

// Each vertex and its neighbours along edges, as CSR.
struct Rings {
  std::vector<uint32_t> begin, vertex;
};
Rings OneRings(const Scene& scene) {
  std::vector<std::vector<uint32_t>> ring(scene.vertex_count());
  for (size_t v = 0; v < ring.size(); ++v) ring[v].push_back(uint32_t(v));
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k)
      ring[scene.triangles[3 * t + k]].push_back(scene.triangles[3 * t + (k + 1) % 3]),
          ring[scene.triangles[3 * t + (k + 1) % 3]].push_back(scene.triangles[3 * t + k]);
  Rings r;
  r.begin.push_back(0);
  for (auto& one : ring) {
    std::sort(one.begin(), one.end());
    one.erase(std::unique(one.begin(), one.end()), one.end());
    r.vertex.insert(r.vertex.end(), one.begin(), one.end());
    r.begin.push_back(uint32_t(r.vertex.size()));
  }
  return r;
}

// A count per vertex with a nested set, where no ray is thrown away. The levels are 32 to 4,096
// rays; a vertex at level m holds the set's first 2m directions, so level m/2's estimate is the first
// half of its own. Two ways to choose each vertex's level:
//  - the oracle: each vertex's level minimises err_i(m)^2 + lambda m for its actual error, swept over
//    lambda: the best any rule could do with this set;
//  - progressive: every vertex starts at 64 rays; in rounds, a vertex still going doubles its rays
//    while the disagreement of its two halves, |t(m) - t(m/2)|^2 averaged over its 1-ring (one
//    vertex's alone is too noisy a guide, issue 18's pilot), is above tau^2, swept over tau. A bake
//    could run it: each round needs only the rays already cast.
// Returns the rays each needs to reach 2 % and 1 % (mean per vertex).
struct Progressive {
  double oracle_2 = NAN, oracle_1 = NAN, progressive_2 = NAN, progressive_1 = NAN, allocated_2 = NAN,
         allocated_1 = NAN;
};
Progressive ProgressiveStudy(const Candidate& c, const Scene& scene, const RayScene& rays,
                             const PointSectors& sectors, const std::vector<double>& ref) {
  const size_t vertices = scene.vertex_count();
  std::vector<int> levels;
  std::vector<std::vector<double>> t;
  for (int n = 32; n <= 4096; n *= 2) levels.push_back(n), t.push_back(Trace(c, scene, rays, sectors, n));
  double dc = 0;
  for (size_t v = 0; v < vertices; ++v) dc += ref[v * kCoeffs] * ref[v * kCoeffs];
  const auto distance2 = [&](const std::vector<double>& a, const std::vector<double>& b, size_t v) {
    double sum = 0;
    for (int k = 0; k < kCoeffs; ++k) sum += std::pow(a[v * kCoeffs + k] - b[v * kCoeffs + k], 2);
    return sum;
  };
  std::vector<std::vector<double>> err2(levels.size(), std::vector<double>(vertices));
  for (size_t l = 0; l < levels.size(); ++l)
    for (size_t v = 0; v < vertices; ++v) err2[l][v] = distance2(t[l], ref, v);
  // (mean rays, e) of a choice of level per vertex.
  const auto measure = [&](const std::vector<size_t>& level) {
    double cast = 0, sum = 0;
    for (size_t v = 0; v < vertices; ++v) cast += levels[level[v]], sum += err2[level[v]][v];
    return std::pair(cast / double(vertices), std::sqrt(sum / dc));
  };
  std::vector<std::pair<double, double>> oracle, progressive;
  std::vector<size_t> level(vertices);
  for (double lambda = 1e-12; lambda < 1e-2; lambda *= 1.5) {
    for (size_t v = 0; v < vertices; ++v) {
      size_t best = 0;
      for (size_t l = 1; l < levels.size(); ++l)
        if (err2[l][v] + lambda * levels[l] < err2[best][v] + lambda * levels[best]) best = l;
      level[v] = best;
    }
    oracle.push_back(measure(level));
  }
  const Rings rings = OneRings(scene);
  for (double tau = 1e-5; tau < 0.1; tau *= 1.25) {
    std::fill(level.begin(), level.end(), size_t(1));  // 64 rays
    std::vector<char> going(vertices, 1);
    for (size_t l = 1; l + 1 < levels.size(); ++l) {
      std::vector<double> half2(vertices);
      for (size_t v = 0; v < vertices; ++v) half2[v] = distance2(t[l], t[l - 1], v);
      std::vector<char> next(vertices, 0);
      for (size_t v = 0; v < vertices; ++v) {
        if (!going[v]) continue;
        double pooled = 0;
        for (uint32_t r = rings.begin[v]; r < rings.begin[v + 1]; ++r) pooled += half2[rings.vertex[r]];
        pooled /= double(rings.begin[v + 1] - rings.begin[v]);
        if (pooled > tau * tau) next[v] = 1, level[v] = l + 1;
      }
      going.swap(next);
    }
    progressive.push_back(measure(level));
  }
  // Allocated once: the 1-ring-pooled disagreement d_i of the 64-ray estimate's halves predicts the
  // vertex's error constant, and it gets n_i ~ d_i^0.8 rays (the oracle's law, OracleRayFactor),
  // rounded to a level, at or above the 64 already cast; swept over the scale.
  std::vector<double> pooled(vertices);
  for (size_t v = 0; v < vertices; ++v) {
    for (uint32_t r = rings.begin[v]; r < rings.begin[v + 1]; ++r)
      pooled[v] += distance2(t[1], t[0], rings.vertex[r]);
    pooled[v] = std::sqrt(pooled[v] / double(rings.begin[v + 1] - rings.begin[v]));
  }
  std::vector<std::pair<double, double>> allocated;
  for (double scale = 1; scale < 1e7; scale *= 1.25) {
    for (size_t v = 0; v < vertices; ++v) {
      const double want = std::clamp(scale * std::pow(pooled[v], 0.8), 64.0, 4096.0);
      level[v] = size_t(std::lround(std::log2(want))) - 5;
    }
    allocated.push_back(measure(level));
  }
  oracle = ParetoFront(oracle), progressive = ParetoFront(progressive), allocated = ParetoFront(allocated);
  return {RaysTo(oracle, 0.02),      RaysTo(oracle, 0.01),    RaysTo(progressive, 0.02),
          RaysTo(progressive, 0.01), RaysTo(allocated, 0.02), RaysTo(allocated, 0.01)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "direction sets against the bake's: transfer error per ray, each against its own converged answer"};
  std::string mesh = std::string(PRT_SOURCE_DIR) + "/tests/data/bunny.obj";
  int reference_rays = 8192;
  bool json = false;
  app.add_option("--mesh", mesh, "input mesh")->capture_default_str();
  app.add_option("--reference-rays", reference_rays, "rays of each set's converged answer")
      ->check(CLI::Range(2048, 65536))
      ->capture_default_str();
  app.add_flag("--json", json, "print one JSON object");
  CLI11_PARSE(app, argc, argv);
  Result<Scene> scene = LoadScene(mesh);
  if (!scene.ok()) {
    std::fprintf(stderr, "direction_sets: %s\n", scene.status().message().c_str());
    return 2;
  }
  Result<std::unique_ptr<RayScene>> rays = RayScene::Build(scene->positions, scene->triangles);
  if (!rays.ok()) {
    std::fprintf(stderr, "direction_sets: %s\n", rays.status().message().c_str());
    return 2;
  }
  const float offset = kRayOffsetScale * ComputeBounds(scene->positions).diagonal();
  const Scene& mesh_scene = scene.value();
  const RayScene& ray_scene = *rays.value();
  const PointSectors sectors = VertexSectors(mesh_scene, 0, offset);
  std::FILE* table = json ? stderr : stdout;  // with --json, stdout holds the JSON alone
  ordered_json j = {{"mesh", mesh},
                    {"vertices", scene->vertex_count()},
                    {"lmax", kLmax},
                    {"reference_rays", reference_rays},
                    {"candidates", ordered_json::array()}};
  std::fprintf(table,
               "direction sets on %s (%zu vertices, shadowed, lmax 3; each against itself at %d rays)\n",
               mesh.c_str(), mesh_scene.vertex_count(), reference_rays);
  std::fprintf(table, "  %-38s %8s %8s %8s %8s %8s %8s %9s %9s %8s\n", "set", "64", "128", "256", "512",
               "1024", "2048", "rays@2%", "rays@1%", "ref gap");
  std::vector<double> bake_reference;
  double bake_rays_2 = NAN, bake_rays_1 = NAN;
  for (const Candidate& c : kCandidates) {
    std::fprintf(stderr, "direction_sets: %s...\n", c.name);
    const std::vector<double> ref = Trace(c, mesh_scene, ray_scene, sectors, reference_rays);
    if (bake_reference.empty()) bake_reference = ref;
    std::vector<std::pair<double, double>> rows;
    ordered_json r = {{"set", c.name}, {"rows", ordered_json::array()}};
    std::fprintf(table, "  %-38s", c.name);
    const bool bake = !c.make && !c.make_world;
    std::vector<double> unblocked_share, oracle;
    for (int n = 64; n <= 2048; n *= 2) {
      std::atomic<size_t> unblocked{0};
      const std::vector<double> t = Trace(c, mesh_scene, ray_scene, sectors, n, &unblocked);
      const double e = RelativeError(t, ref);
      rows.push_back({n, e});
      r["rows"].push_back({{"rays", n}, {"e", e}});
      if (bake) {
        unblocked_share.push_back(double(unblocked) / double(mesh_scene.vertex_count()));
        oracle.push_back(OracleRayFactor(t, ref));
        r["rows"].back()["unblocked_vertices"] = unblocked_share.back();
        r["rows"].back()["oracle_adaptive_ray_factor"] = oracle.back();
      }
      std::fprintf(table, " %7.3f%%", 100 * e);
    }
    const double at2 = RaysTo(rows, 0.02), at1 = RaysTo(rows, 0.01), gap = RelativeError(ref, bake_reference);
    if (bake) bake_rays_2 = at2, bake_rays_1 = at1;
    r["rays_to_2_percent"] = at2;
    r["rays_to_1_percent"] = at1;
    r["rays_over_the_bakes_to_2_percent"] = at2 / bake_rays_2;
    r["rays_over_the_bakes_to_1_percent"] = at1 / bake_rays_1;
    r["reference_gap"] = gap;
    std::fprintf(table, " %9.0f %9.0f %7.3f%%\n", at2, at1, 100 * gap);
    if (bake) {
      // The adaptive count against the same reference, at the same mean rays per vertex.
      std::fprintf(stderr, "direction_sets: adaptive ray counts...\n");
      std::vector<std::pair<double, double>> adaptive;
      ordered_json a = {{"set", "bake's set, adaptive count per vertex"}, {"rows", ordered_json::array()}};
      std::string errors, used;
      for (int n = 64; n <= 2048; n *= 2) {
        const auto [t, mean] = AdaptiveTrace(mesh_scene, ray_scene, sectors, n);
        const double e = RelativeError(t, ref);
        adaptive.push_back({mean, e});
        a["rows"].push_back({{"rays", n}, {"mean_rays_cast", mean}, {"e", e}});
        char cell[32];
        std::snprintf(cell, sizeof cell, " %7.3f%%", 100 * e);
        errors += cell;
        std::snprintf(cell, sizeof cell, " %8.0f", mean);
        used += cell;
      }
      const double a2 = RaysTo(adaptive, 0.02), a1 = RaysTo(adaptive, 0.01);
      a["rays_to_2_percent"] = a2;
      a["rays_to_1_percent"] = a1;
      a["rays_over_the_bakes_to_2_percent"] = a2 / at2;
      a["rays_over_the_bakes_to_1_percent"] = a1 / at1;
      j["adaptive"] = a;
      std::fprintf(table, "  %-38s%s %9.0f %9.0f\n  %-38s%s\n", "  adaptive count (pilot + allocation)",
                   errors.c_str(), a2, a1, "    its mean rays cast per vertex", used.c_str());
      std::fprintf(table, "  %-38s", "  vertices with no ray blocked");
      for (const double share : unblocked_share) std::fprintf(table, " %7.1f%%", 100 * share);
      std::fprintf(table, "\n  %-38s", "  rays with an oracle's count per vertex");
      for (const double factor : oracle) std::fprintf(table, " %7.2fx", factor);
      std::fprintf(table, "\n");
    }
    if (c.nested) {
      std::fprintf(stderr, "direction_sets: %s, counts per vertex...\n", c.name);
      const Progressive p = ProgressiveStudy(c, mesh_scene, ray_scene, sectors, ref);
      r["oracle_count_rays_to_2_percent"] = p.oracle_2;
      r["oracle_count_rays_to_1_percent"] = p.oracle_1;
      r["progressive_count_rays_to_2_percent"] = p.progressive_2;
      r["progressive_count_rays_to_1_percent"] = p.progressive_1;
      r["allocated_count_rays_to_2_percent"] = p.allocated_2;
      r["allocated_count_rays_to_1_percent"] = p.allocated_1;
      std::fprintf(table, "  %-38s %62.0f %9.0f\n  %-38s %62.0f %9.0f\n  %-38s %62.0f %9.0f\n",
                   "  an oracle's count per vertex", p.oracle_2, p.oracle_1,
                   "  progressive count (1-ring halves)", p.progressive_2, p.progressive_1,
                   "  allocated from 64 rays' halves", p.allocated_2, p.allocated_1);
    }
    j["candidates"].push_back(r);
  }
  if (json) std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

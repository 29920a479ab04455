// prtbench convergence: the error against the bake's own converged answer per ray count, on one
// thread, and the seconds to reach 2 % and 1 %.
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>

#include "bench/prtbench/common.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/measure.h"
#include "pipeline/transfer/matrix.h"
#include "pipeline/transfer/transfer.h"

namespace prt::bench {
namespace {

// The seconds to reach 2 % and 1 % on `curve` ((seconds, e) by rows of rising rays), interpolated on a
// log-log scale between the rows that straddle each, into `j` and `table`.
void TimesToTargets(const std::vector<std::pair<double, double>>& curve, ordered_json& j,
                    std::string& table) {
  for (const double target : {0.02, 0.01}) {
    double at = NAN;
    for (size_t i = 1; i < curve.size(); ++i)
      if (curve[i - 1].second >= target && curve[i].second <= target) {
        const double f =
            std::log(curve[i - 1].second / target) / std::log(curve[i - 1].second / curve[i].second);
        at = std::exp(std::log(curve[i - 1].first) + f * std::log(curve[i].first / curve[i - 1].first));
        break;
      }
    j[target == 0.02 ? "seconds_to_2_percent" : "seconds_to_1_percent"] = at;
    table += Format("  time to e = %.0f%%: %.3f s\n", 100 * target, at);
  }
}

// The transfer matrices alone (matrix.h), at the input's vertices with no refinement: e = RMS over
// vertices of |M_N - M_ref|_F / RMS over vertices of |M_ref|_F (the symmetric matrices in full), and
// the seconds of ComputeMatrices on one thread.
int MatrixConvergence(const std::string& input, int reference_rays, bool json) {
  tbb::task_arena one(1);
  one.execute([&] {
    const Scene scene = LoadOrDie(input, false);
    Result<std::unique_ptr<RayScene>> rays = RayScene::Build(scene.positions, scene.triangles);
    if (!rays.ok()) {
      std::fprintf(stderr, "prtbench: %s: %s\n", input.c_str(), rays.status().message().c_str());
      std::exit(2);
    }
    const auto trace = [&](int count, std::vector<float>& out) {
      TransferOptions t;
      t.rays = count;
      const TransferContext ctx = MakeTransferContext(t, scene, rays.value().get());
      const Stopwatch clock;
      ComputeMatrices(ctx, scene, 0, out);
      return clock.Seconds();
    };
    std::fprintf(stderr, "convergence: the reference matrices at %d rays per vertex...\n", reference_rays);
    std::vector<float> ref, m;
    trace(reference_rays, ref);
    const size_t n = scene.vertex_count(), packed = ref.size() / std::max<size_t>(n, 1);
    const int lmax = TransferOptions{}.lmax;
    const size_t k = size_t(ShCoeffCount(lmax));
    // |A|_F^2 of a packed symmetric matrix: the off-diagonal entries count twice.
    const auto frobenius2 = [&](const float* a, const float* b) {
      double sum = 0;
      for (size_t i = 0; i < k; ++i)
        for (size_t c = i; c < k; ++c) {
          const double d = double(a[PackedIndex(i, c, k)]) - (b ? b[PackedIndex(i, c, k)] : 0.0f);
          sum += (c == i ? 1 : 2) * d * d;
        }
      return sum;
    };
    double scale = 0;
    for (size_t v = 0; v < n; ++v) scale += frobenius2(&ref[v * packed], nullptr);
    scale = std::sqrt(scale / double(n));
    ordered_json j = {{"mesh", input},
                      {"vertices", n},
                      {"lmax", lmax},
                      {"matrices", true},
                      {"reference_rays", reference_rays},
                      {"threads", 1},
                      {"rows", ordered_json::array()}};
    std::string table = Format(
        "matrix convergence on %s (%zu vertices, lmax %d, shadowed, 1 thread; reference %d rays)\n"
        "  %6s %9s %10s\n",
        input.c_str(), n, lmax, reference_rays, "rays", "e", "matrix s");
    std::vector<std::pair<double, double>> curve;
    for (int count = 64; count <= 4096; count *= 2) {
      const double seconds = trace(count, m);
      double sum = 0;
      for (size_t v = 0; v < n; ++v) sum += frobenius2(&m[v * packed], &ref[v * packed]);
      const double e = std::sqrt(sum / double(n)) / scale;
      curve.push_back({seconds, e});
      j["rows"].push_back({{"rays", count}, {"e", e}, {"matrix_s", seconds}});
      table += Format("  %6d %8.3f%% %10.3f\n", count, 100 * e, seconds);
    }
    TimesToTargets(curve, j, table);
    Emit(json, j, table);
  });
  return 0;
}

// e = RMS over vertices of |t_N - t_ref|_2 (every coefficient and channel) / RMS over vertices of
// |t_ref|'s constant terms; on one thread, the bake's transfer node timed apart from the fixed
// cost (loading, the BVH, the light's projection, compression and writing).
int Convergence(const std::string& input, int reference_rays, bool json) {
  tbb::task_arena one(1);
  one.execute([&] {
    const Stopwatch loading;
    const Scene scene = LoadOrDie(input, false);
    const double load_s = loading.Seconds();
    const auto bake = [&](int rays) {
      BakeOptions o = DefaultBakeOptions(rays);
      o.vertex_values = VertexValues::kPoint;
      o.environment = ProceduralSky();
      return BakeIntoTemporary(scene, o);
    };
    std::fprintf(stderr, "convergence: the reference at %d rays per vertex...\n", reference_rays);
    const BakeResult ref = bake(reference_rays);
    const size_t stride = ref.transfer.stride(), n = ref.scene.vertex_count();
    double dc = 0;
    for (size_t v = 0; v < n; ++v)
      for (int c = 0; c < ref.transfer.channels; ++c) {
        const double t0 = ref.transfer.vertex(v)[size_t(c) * size_t(ref.transfer.coeff_count())];
        dc += t0 * t0;
      }
    dc = std::sqrt(dc / double(n));
    ordered_json j = {{"mesh", input},
                      {"vertices", n},
                      {"lmax", ref.transfer.lmax},
                      {"reference_rays", reference_rays},
                      {"threads", 1},
                      {"rows", ordered_json::array()}};
    std::string table = Format(
        "convergence on %s (%zu vertices, lmax %d, shadowed, 1 thread; reference %d rays)\n"
        "  %6s %9s %10s %10s %10s %10s\n",
        input.c_str(), n, ref.transfer.lmax, reference_rays, "rays", "e", "transfer s", "fixed s", "total s",
        "e (halves)");
    std::vector<std::pair<double, double>> curve;  // (total s, e)
    for (int rays = 64; rays <= 4096; rays *= 2) {
      const BakeResult b = bake(rays);
      double sum = 0;
      for (size_t i = 0; i < n * stride; ++i) {
        const double d = double(b.transfer.coeffs[i]) - ref.transfer.coeffs[i];
        sum += d * d;
      }
      const double e = std::sqrt(sum / double(n)) / dc;
      // The ray noise the halves of the set predict (measure.h), the same normalisation: traced
      // again, outside the timed bake.
      std::vector<float> halves(2 * n * stride);
      const PointSectors sectors = VertexSectors(b.scene, 0, b.context.ray_offset);
      TracePointsWithHalves(b.context, {b.scene.positions, b.scene.normals, &sectors}, b.scene.albedo,
                            halves.data());
      double split = 0;
      for (size_t v = 0; v < n; ++v)
        for (size_t q = 0; q < stride; ++q) split += std::pow(double(halves[(2 * v + 1) * stride + q]), 2);
      const double predicted = kHalvesToNoise * std::sqrt(split / double(n)) / dc;
      const double transfer_s = Get(b.seconds, "transfer"), total_s = b.wall_seconds + load_s;
      curve.push_back({total_s, e});
      j["rows"].push_back({{"rays", rays},
                           {"e", e},
                           {"transfer_s", transfer_s},
                           {"fixed_s", total_s - transfer_s},
                           {"total_s", total_s},
                           {"e_predicted_by_halves", predicted}});
      table += Format("  %6d %8.3f%% %10.3f %10.3f %10.3f %9.3f%%\n", rays, 100 * e, transfer_s,
                      total_s - transfer_s, total_s, 100 * predicted);
    }
    TimesToTargets(curve, j, table);
    Emit(json, j, table);
  });
  return 0;
}

}  // namespace

Command AddConvergence(CLI::App& app, Shared&) {
  struct Args {
    std::string mesh = DefaultMesh();
    int reference_rays = 32768;
    bool json = false, matrices = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "convergence", "error against the bake's own converged answer, 64 to 4096 rays, 1 thread");
  cmd->add_option("--mesh", a->mesh, "input mesh")->capture_default_str();
  cmd->add_option("--reference-rays", a->reference_rays, "the converged answer's rays per vertex")
      ->check(CLI::Range(4096, 1048576))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print one JSON object");
  cmd->add_flag("--matrices", a->matrices,
                "the glossy transfer matrices instead, at the input's vertices (no refinement), timed alone");
  return {cmd, [a] {
            return a->matrices ? MatrixConvergence(a->mesh, a->reference_rays, a->json)
                               : Convergence(a->mesh, a->reference_rays, a->json);
          }};
}

}  // namespace prt::bench

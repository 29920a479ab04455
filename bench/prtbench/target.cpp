// prtbench target: do bakes to a target error (prtbake --target-error) reach it, and at what cost
// against the cheapest bake that does? For each scene, E = 2 %, 1 % and 0.5 % (--targets):
//  - the truth: the transfer at --truth-samples points spread over the input surface by area,
//    traced once at --truth-rays rays; a bake's true error is the RMS over those points of
//    |t_interp - t_truth|_2 over the largest |t_truth| (ray noise and interpolation together),
//    t_interp read at the point on the bake's final mesh (found by a ray down the point's normal);
//  - the target bake: its CPU seconds (user + sys, measurement included), what it says it reached
//    and its true error;
//  - a grid of default bakes (least squares) over rays and budgets: the cheapest whose true error
//    is at most E, and the target bake's CPU time over it.
// On the threads --threads gives (all by default).
#include "pipeline/target.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "bench/prtbench/common.h"
#include "io/image_io.h"
#include "pipeline/measure.h"
#include "pipeline/transfer/transfer.h"

namespace prt::bench {
namespace {

struct Args {
  std::vector<std::string> scenes = {"bunny", "room", "box"};
  std::string env;
  std::vector<double> targets = {0.02, 0.01, 0.005};
  std::vector<int> rays = {64, 128, 256, 512, 1024, 2048};
  size_t max_triangles = 400000;
  int truth_rays = 8192;
  size_t truth_samples = 8192;
  bool json = false;
};

// The converged transfer at points of the input surface.
struct Truth {
  SurfaceSamples at;
  std::vector<float> t;
  size_t stride = 0;
  double scale = 0;  // the largest |t|
};

Truth TraceTruth(const Scene& input, const TransferOptions& transfer, int rays, size_t samples) {
  std::unique_ptr<RayScene> scene_rays = RayScene::Build(input.positions, input.triangles).value();
  TransferOptions o = transfer;
  o.rays = rays;
  const TransferContext ctx = MakeTransferContext(o, input, scene_rays.get());
  Truth truth;
  truth.at = PlaceSamples(input, CumulativeArea(input), samples, 0, samples);
  truth.stride = ctx.stride();
  truth.t.resize(samples * truth.stride);
  TracePoints(ctx, {truth.at.positions, truth.at.normals}, truth.at.albedo, truth.t.data(),
              {.label = "truth"});
  for (size_t k = 0; k < samples; ++k)
    truth.scale = std::max(truth.scale, Norm(&truth.t[k * truth.stride], truth.stride));
  return truth;
}

// The bake's true error against `truth`: each point found on the final mesh by a ray from just above
// it down its normal (refinement does not move the surface), the nearest hit on a face turned the
// same way; points with no such hit are left out.
double TrueError(const Truth& truth, const BakeResult& bake) {
  const Scene& mesh = bake.scene;
  const std::unique_ptr<RayScene> mesh_rays = RayScene::Build(mesh.positions, mesh.triangles).value();
  const float lift = 4 * bake.context.ray_offset;
  double sum = 0;
  size_t counted = 0;
  for (size_t k = 0; k < truth.at.size(); ++k) {
    const float* p = &truth.at.positions[3 * k];
    const float* n = &truth.at.normals[3 * k];
    const float origin[3] = {p[0] + lift * n[0], p[1] + lift * n[1], p[2] + lift * n[2]};
    const float down[3] = {-n[0], -n[1], -n[2]};
    const Hit hit = mesh_rays->Intersect(origin, down, 0.0f);
    if (!hit.hit() || hit.t > 2 * lift) continue;
    const uint32_t* corner = &mesh.triangles[3 * size_t(hit.triangle)];
    const float* face_normal = &mesh.normals[3 * size_t(corner[0])];
    if (face_normal[0] * n[0] + face_normal[1] * n[1] + face_normal[2] * n[2] < 0.5f) continue;
    const float weight[3] = {1 - hit.u - hit.v, hit.u, hit.v};
    double d2 = 0;
    for (size_t q = 0; q < truth.stride; ++q) {
      double interp = 0;
      for (int c = 0; c < 3; ++c) interp += weight[c] * bake.transfer.vertex(corner[c])[q];
      d2 += std::pow(interp - truth.t[k * truth.stride + q], 2);
    }
    sum += d2;
    ++counted;
  }
  return counted ? std::sqrt(sum / double(counted)) / truth.scale : NAN;
}

struct GridPoint {
  int rays = 0;
  size_t budget = 0, triangles = 0;
  double cpu = 0, error = 0;
};

int Target(const Args& a) {
  Result<Environment> env = LoadEnvironment(a.env);
  if (!env.ok()) {
    std::fprintf(stderr, "prtbench target: %s\n", env.status().message().c_str());
    return 2;
  }
  ordered_json j = {{"threads", ThreadCount()},
                    {"env", a.env},
                    {"truth_rays", a.truth_rays},
                    {"truth_samples", a.truth_samples},
                    {"scenes", ordered_json::array()}};
  std::string table = Format(
      "target on %d threads under %s: bakes to a target error against the cheapest grid bake reaching it "
      "(true error: %zu points against %d rays)\n",
      ThreadCount(), std::filesystem::path(a.env).filename().c_str(), a.truth_samples, a.truth_rays);
  for (const std::string& text : a.scenes) {
    const SceneSpec spec = ParseScene(text, "target");
    const Scene input = LoadOrDie(spec.input, spec.ground);
    std::fprintf(stderr, "target: %s: the truth at %d rays...\n", spec.name.c_str(), a.truth_rays);
    const Truth truth = TraceTruth(input, TransferOptions{}, a.truth_rays, a.truth_samples);
    const double smallest = *std::min_element(a.targets.begin(), a.targets.end());
    // The grid: per ray count, budgets doubling from the input's triangles until the error is below
    // the smallest target or stops falling (its noise floor), or the mesh passes max_triangles.
    std::vector<GridPoint> grid;
    for (const int rays : a.rays) {
      double last = INFINITY;
      for (size_t budget = input.triangle_count(); budget <= a.max_triangles; budget *= 2) {
        BakeOptions o = DefaultBakeOptions(rays, budget == input.triangle_count() ? 0 : budget);
        o.environment = env.value();
        std::fprintf(stderr, "target: %s, grid %d rays, budget %zu\n", spec.name.c_str(), rays, budget);
        const double before = CpuSeconds();
        const BakeResult bake = BakeIntoTemporary(input, o);
        GridPoint g{rays, budget, bake.scene.triangle_count(), CpuSeconds() - before, TrueError(truth, bake)};
        grid.push_back(g);
        if (g.error <= 0.9 * smallest || g.error > 0.97 * last) break;
        last = g.error;
      }
    }
    ordered_json s = {
        {"scene", spec.name}, {"grid", ordered_json::array()}, {"targets", ordered_json::array()}};
    for (const GridPoint& g : grid)
      s["grid"].push_back({{"rays", g.rays},
                           {"budget", g.budget},
                           {"triangles", g.triangles},
                           {"cpu_s", g.cpu},
                           {"true_error", g.error}});
    table += Format("\n%s (%zu triangles)\n  %6s | %5s %9s %6s %8s %8s %7s | %5s %9s %8s %7s | %6s\n",
                    spec.name.c_str(), input.triangle_count(), "E", "rays", "triangles", "passes", "said",
                    "true", "cpu s", "rays", "triangles", "true", "cpu s", "ratio");
    for (const double target : a.targets) {
      BakeOptions o = DefaultBakeOptions(TransferOptions{}.rays);
      o.environment = env.value();
      o.final_rays = false;  // as the grid's bakes (BakeIntoTemporary), into a file
      std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::tmpfile(), &std::fclose);
      o.output = file.get();
      std::fprintf(stderr, "target: %s, target %.3g%%\n", spec.name.c_str(), 100 * target);
      TargetReport report;
      const double before = CpuSeconds();
      Result<BakeResult> bake = BakeToTarget(input, o, target, report);
      const double cpu = CpuSeconds() - before;
      if (!bake.ok()) {
        std::fprintf(stderr, "prtbench target: %s\n", bake.status().message().c_str());
        return bake.status().exit_code();
      }
      const double true_error = TrueError(truth, bake.value());
      const GridPoint* cheapest = nullptr;
      for (const GridPoint& g : grid)
        if (g.error <= target && (!cheapest || g.cpu < cheapest->cpu)) cheapest = &g;
      s["targets"].push_back({{"target", target},
                              {"rays", report.rays},
                              {"triangles", bake->scene.triangle_count()},
                              {"passes", report.passes},
                              {"reached_as_measured", report.reached},
                              {"met", report.met},
                              {"limit", report.limit},
                              {"true_error", true_error},
                              {"cpu_s", cpu},
                              {"cheapest_grid", cheapest ? ordered_json{{"rays", cheapest->rays},
                                                                        {"budget", cheapest->budget},
                                                                        {"true_error", cheapest->error},
                                                                        {"cpu_s", cheapest->cpu}}
                                                         : ordered_json()},
                              {"cpu_over_cheapest", cheapest ? cpu / cheapest->cpu : NAN}});
      table +=
          Format("  %5.2f%% | %5d %9zu %6d %7.3f%% %7.3f%% %7.2f |", 100 * target, report.rays,
                 bake->scene.triangle_count(), report.passes, 100 * report.reached, 100 * true_error, cpu);
      table += cheapest ? Format(" %5d %9zu %7.3f%% %7.2f | %5.2fx\n", cheapest->rays, cheapest->triangles,
                                 100 * cheapest->error, cheapest->cpu, cpu / cheapest->cpu)
                        : Format(" %5s %9s %8s %7s | %6s\n", "-", "-", "none", "-", "-");
    }
    j["scenes"].push_back(s);
  }
  Emit(a.json, j, table);
  return 0;
}

}  // namespace

Command AddTarget(CLI::App& app, Shared& shared) {
  auto a = std::make_shared<Args>();
  a->env = DataFile("studio.exr");
  if (!std::filesystem::exists(a->env)) a->env = "sky";
  CLI::App* cmd =
      app.add_subcommand("target", "bakes to a target error against the cheapest grid bake reaching it");
  cmd->add_option("--scene", a->scenes, "bunny | room | box | NAME=INPUT[,+ground] (repeatable)")
      ->capture_default_str();
  cmd->add_option("--env", a->env, "the environment")->capture_default_str();
  cmd->add_option("--targets", a->targets, "target errors (a list: 0.02,0.01)")
      ->delimiter(',')
      ->check(CLI::Range(1e-4, 0.5))
      ->capture_default_str();
  cmd->add_option("--rays", a->rays, "the grid's rays per vertex (a list)")
      ->delimiter(',')
      ->check(CLI::Range(kMinRays, kMaxRays))
      ->capture_default_str();
  cmd->add_option("--max-triangles", a->max_triangles, "the grid's largest budget")->capture_default_str();
  cmd->add_option("--truth-rays", a->truth_rays, "rays per point of the truth")
      ->check(CLI::Range(1024, kMaxRays))
      ->capture_default_str();
  cmd->add_option("--truth-samples", a->truth_samples, "points of the truth")
      ->check(CLI::Range(size_t(256), size_t(1) << 22))
      ->capture_default_str();
  cmd->add_option("--threads", shared.threads, "threads (0: all)");
  cmd->add_flag("--json", a->json, "print one JSON object");
  return {cmd, [a] { return Target(*a); }};
}

}  // namespace prt::bench

// prtbake: bakes per-vertex PRT transfer onto a mesh and writes what was asked for
// (a picture, a PLY, stats). Argument parsing, orchestration and printing only: the work is in
// pipeline/ and io/.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/mesh_io.h"
#include "io/ply_export.h"
#include "pipeline/bake.h"
#include "pipeline/compress.h"
#include "pipeline/measure.h"
#include "tools/cli_common.h"
#include "tools/render.h"

namespace {

using prt::Status;

struct Args {
  std::string input = "builtin:box-on-plane";
  int lmax = 3;
  int rays = 1024;
  std::string transfer = "shadowed";
  std::string albedo;
  std::string env = "sky";
  std::string render, export_ply, stats;
  int threads = 0;
  uint64_t seed = 1;
  bool quiet = false;
  bool ground = false;
  size_t budget = 0;
  double tolerance = 0;
  std::string estimator = "sampled";
  bool uniform = false;
  double min_edge = -1;  // negative: kDefaultMinEdge * scene diagonal
  int max_depth = 16;
  size_t measure = 0;
  bool wireframe = false;
  std::string priority = "error-area";
  std::string output;  // empty: input stem + .prts
  uint32_t sh_bits = 10, position_bits = 14, cluster_vertices = prt::kMaxClusterVertices;
  double max_memory_mib = 0;  // 0: 90% of physical memory
};

// The bake's peak memory, modelled on measurements (docs/BENCHMARKS.md: `prtbench growth` and the
// 2.6M-triangle field, plain and refined): a fixed 64 MiB, the loader's ~200 bytes per input
// triangle, ~100 bytes per output vertex of mesh and BVH plus 4 per transfer coefficient and
// channel, ~600 bytes per vertex that refinement adds (edges, queue, sample cache), and, when
// refining, ~220 bytes per input triangle for the connectivity and the initial scoring's midpoint
// samples. It errs on the high side.
double EstimatedPeakBytes(const prt::Scene& scene, bool refine, size_t budget, int lmax, int channels) {
  const double added = double(budget > scene.triangle_count() ? budget - scene.triangle_count() : 0) / 2;
  const double stride = double(channels) * (lmax + 1) * (lmax + 1);
  return 64.0 * (1 << 20) + (refine ? 420.0 : 200.0) * double(scene.triangle_count()) +
         (100.0 + 4.0 * stride) * (double(scene.vertex_count()) + added) + 600.0 * added;
}

double PhysicalMemoryBytes() { return double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE)); }

// Default --min-edge as a fraction of the scene's bounding-box diagonal: fine enough to follow a
// shadow edge to a few pixels in a full-scene view, coarse enough that a hard shadow cannot
// consume the budget at one spot.
constexpr double kDefaultMinEdge = 1e-3;

Status ParseAlbedo(const std::string& text, float out[3]) {
  float v[3];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f%c", &v[0], &v[1], &v[2], &tail) != 3)
    return prt::InvalidInput("--albedo " + text + ": expected R,G,B");
  for (int i = 0; i < 3; ++i) {
    if (!(v[i] >= 0 && v[i] <= 1))
      return prt::InvalidInput("--albedo " + text + ": components must be in [0, 1]");
    out[i] = v[i];
  }
  return Status::Ok();
}

// The .prts name when -o is absent: the input's stem in the current directory.
std::string DefaultOutput(const std::string& input) {
  const std::string name = input.starts_with("builtin:") ? input.substr(8) : input;
  return std::filesystem::path(name).stem().string() + ".prts";
}

prt::FileEstimator EstimatorCode(const Args& args) {
  if (!args.budget && !(args.tolerance > 0)) return prt::FileEstimator::kNone;
  if (args.uniform) return prt::FileEstimator::kUniform;
  for (uint32_t e = 0; e < std::size(prt::kFileEstimatorNames); ++e)
    if (args.estimator == prt::kFileEstimatorNames[e]) return prt::FileEstimator(e);
  return prt::FileEstimator::kSampled;  // unreachable: CLI11 checks --estimator against the four names
}

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// What the bake made, with nothing that depends on time or thread count: it goes into the .prts
// file, which must be byte-identical for any thread count.
nlohmann::ordered_json DescribeBake(const Args& args, const prt::LoadReport& report,
                                    const prt::BakeResult& bake, const prt::RefineOptions* refine,
                                    const prt::ErrorStats& error) {
  nlohmann::ordered_json j;
  j["input"] = args.input;
  j["vertices"] = bake.scene.vertex_count();
  j["triangles"] = bake.scene.triangle_count();
  j["lmax"] = args.lmax;
  j["coefficients"] = bake.transfer.coeff_count();
  j["channels"] = bake.transfer.channels;
  j["transfer"] = args.transfer;
  j["rays_per_vertex"] = args.rays;
  j["rays_cast"] = bake.rays_cast;
  j["seed"] = args.seed;
  j["env"] = args.env;
  j["degenerate_dropped"] = report.degenerate_dropped;
  j["initial"] = {{"vertices", bake.initial_vertices}, {"triangles", bake.initial_triangles}};
  if (refine) {
    j["estimator"] = args.uniform ? "uniform" : args.estimator;
    j["budget"] = args.budget;
    j["tolerance"] = args.tolerance;
    j["min_edge"] = refine->min_edge;
    j["max_depth"] = args.max_depth;
    j["priority"] = args.priority;
    j["rounds"] = bake.refine.rounds;
    j["splits"] = bake.refine.splits;
    j["refused_splits"] = bake.refine.refused_splits;
    j["midpoint_samples"] = bake.refine.midpoint_samples;
    j["budget_overshoot"] = bake.refine.overshoot;
  }
  if (args.measure)
    j["error"] = {{"samples", error.samples},           {"transfer_rms", error.transfer_rms},
                  {"transfer_max", error.transfer_max}, {"radiance_rms", error.radiance_rms},
                  {"radiance_max", error.radiance_max}, {"rays_cast", error.rays_cast}};
  return j;
}

int Run(const Args& args) {
  const auto total_start = std::chrono::steady_clock::now();
  const prt::ProgressFn progress = prt::MakeProgressBar(!args.quiet);
  const auto say = [&](const std::string& line) {
    if (!args.quiet) std::fprintf(stderr, "%s\n", line.c_str());
  };

  float albedo[3] = {0, 0, 0};
  if (!args.albedo.empty())
    if (Status s = ParseAlbedo(args.albedo, albedo); !s.ok()) return prt::ReportError("prtbake", s);
  const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));

  auto start = std::chrono::steady_clock::now();
  prt::LoadReport report;
  prt::Result<prt::Scene> loaded = prt::LoadScene(args.input, {}, &report);
  if (!loaded.ok()) return prt::ReportError("prtbake", loaded.status());
  prt::Scene scene = std::move(loaded).value();
  if (args.ground) prt::AddGroundPlane(scene);
  if (!args.albedo.empty())
    for (size_t v = 0; v < scene.vertex_count(); ++v)
      for (int c = 0; c < 3; ++c) scene.albedo[3 * v + c] = albedo[c];
  const double load_seconds = Since(start);
  {
    const double allowed =
        args.max_memory_mib > 0 ? args.max_memory_mib * 1048576 : 0.9 * PhysicalMemoryBytes();
    const double need = EstimatedPeakBytes(scene, args.budget || args.tolerance > 0, args.budget, args.lmax,
                                           prt::ChannelCount(scene));
    if (need > allowed)
      return prt::ReportError(
          "prtbake",
          prt::Status(prt::StatusCode::kOutOfMemory,
                      args.input + ": the bake needs an estimated " +
                          std::to_string(int64_t(need / 1048576)) + " MiB, more than the " +
                          std::to_string(int64_t(allowed / 1048576)) +
                          " MiB allowed (--max-memory); lower --budget or --lmax, or split the scene"));
  }
  if (report.degenerate_dropped)
    say("dropped " + std::to_string(report.degenerate_dropped) + " degenerate triangles");
  say("loaded " + args.input + ": " + std::to_string(scene.vertex_count()) + " vertices, " +
      std::to_string(scene.triangle_count()) + " triangles");

  start = std::chrono::steady_clock::now();
  prt::Result<prt::Environment> env = prt::LoadEnvironment(args.env);
  if (!env.ok()) return prt::ReportError("prtbake", env.status());
  const prt::ShLight light = prt::ProjectEnvironment(env.value(), args.lmax);
  const double light_seconds = Since(start);

  prt::BakeOptions options;
  options.transfer.lmax = args.lmax;
  options.transfer.rays = args.rays;
  options.transfer.mode =
      args.transfer == "unshadowed" ? prt::TransferMode::kUnshadowed : prt::TransferMode::kShadowed;
  options.transfer.seed = args.seed;
  if (args.budget || args.tolerance > 0) {
    prt::RefineOptions r;
    r.budget = args.budget;
    r.tolerance = args.tolerance;
    prt::ParseEstimator(args.estimator, r.estimator);
    r.uniform = args.uniform;
    r.min_edge =
        args.min_edge >= 0 ? args.min_edge : kDefaultMinEdge * prt::ComputeBounds(scene.positions).diagonal();
    r.max_depth = args.max_depth;
    r.area_weighted = args.priority == "error-area";
    options.refine = r;
  } else if (args.uniform) {
    return prt::ReportError("prtbake", prt::InvalidInput("--uniform needs --budget"));
  }
  // The .prts file is written by the graph's compression node, while the BVH over the refined mesh
  // (needed only for --render) is built; --measure runs first, since its numbers go into the file.
  const std::string output = args.output.empty() ? DefaultOutput(args.input) : args.output;
  prt::AtomicFile file(output);
  if (Status s = file.Open(); !s.ok()) return prt::ReportError("prtbake", s);
  nlohmann::ordered_json j;
  prt::ErrorStats error;
  prt::CompressStats written;
  double measure_seconds = 0;
  options.final_rays = !args.render.empty();
  options.compress = [&](const prt::BakeResult& bake) -> Status {
    if (args.measure) {
      const auto measure_start = std::chrono::steady_clock::now();
      error = prt::MeasureError(bake.context, bake.scene, bake.transfer, light, args.measure);
      measure_seconds = Since(measure_start);
      say("error over " + std::to_string(args.measure) + " samples: transfer rms " +
          std::to_string(error.transfer_rms) + " max " + std::to_string(error.transfer_max) +
          ", radiance rms " + std::to_string(error.radiance_rms));
    }
    j = DescribeBake(args, report, bake, options.refine ? &*options.refine : nullptr, error);
    prt::Metadata meta;
    prt::DescribeTransfer(bake.context, meta);
    meta.estimator = EstimatorCode(args);
    meta.budget = args.budget;
    meta.tolerance = float(args.tolerance);
    meta.provenance = nlohmann::ordered_json{
        {"tool", "prtbake"},
        {"version", PRTBAKE_VERSION},
        {"input", args.input},
        {"env", args.env},
        {"priority",
         args.priority}}.dump();
    prt::CompressOptions compress;
    compress.sh_bits = args.sh_bits;
    compress.position_bits = args.position_bits;
    compress.cluster_vertices = args.cluster_vertices;
    PRT_ASSIGN_OR_RETURN(
        written, prt::WritePrts(bake.scene, bake.transfer, meta, compress, j.dump(), file.file(), progress));
    return Status::Ok();
  };
  prt::Result<prt::BakeResult> baked = prt::RunBake(std::move(scene), options, progress);
  prt::FinishProgress();
  if (!baked.ok()) return prt::ReportError("prtbake", baked.status());
  if (Status s = file.Commit(); !s.ok()) return prt::ReportError("prtbake", s);
  prt::BakeResult& bake = baked.value();
  // All tracing: the initial transfer plus refinement's new vertices and midpoint samples.
  const auto stage_seconds = [&](const char* stage) {
    const auto it = bake.seconds.find(stage);
    return it == bake.seconds.end() ? 0.0 : it->second;
  };
  const double transfer_seconds = stage_seconds("transfer") + stage_seconds("refine_transfer");
  say("transfer: " + std::to_string(bake.rays_cast) + " rays in " + std::to_string(transfer_seconds) +
      " s (" + std::to_string(transfer_seconds > 0 ? double(bake.rays_cast) / transfer_seconds / 1e6 : 0.0) +
      " Mrays/s, " + std::to_string(threads) + " threads)");
  if (options.refine)
    say("refined " + std::to_string(bake.initial_triangles) + " -> " +
        std::to_string(bake.scene.triangle_count()) + " triangles in " + std::to_string(bake.refine.rounds) +
        " rounds (" + (args.uniform ? std::string("uniform") : args.estimator) + ")");
  say("wrote " + output + ": " + std::to_string(written.file_bytes) + " bytes, " +
      std::to_string(written.clusters) + " clusters, " +
      std::to_string(double(written.file_bytes) / double(std::max<uint64_t>(written.vertices, 1))) +
      " bytes/vertex");

  std::map<std::string, double> seconds = bake.seconds;
  seconds["load"] = load_seconds;
  seconds["light"] = light_seconds;
  seconds["bake"] = bake.wall_seconds;
  if (args.measure) {
    seconds["measure"] = measure_seconds;
    seconds["compress"] -= measure_seconds;  // the compression node measured before writing
  }
  const std::vector<float> radiance = prt::VertexRadiance(bake.transfer, light);
  if (!args.render.empty()) {
    start = std::chrono::steady_clock::now();
    prt::RenderOptions ro;
    ro.wireframe = args.wireframe;
    const prt::Image image = prt::RenderRadiance(bake.scene, *bake.rays, radiance, &env.value(), ro);
    const float exposure = prt::AutoExposure(image);
    Status s = std::filesystem::path(args.render).extension() == ".exr"
                   ? prt::WriteExr(args.render, image.width, image.height, image.rgb)
                   : prt::WritePng(args.render, image.width, image.height, prt::ToneMap(image, exposure));
    if (!s.ok()) return prt::ReportError("prtbake", s);
    seconds["render"] = Since(start);
    say("wrote " + args.render);
  }
  if (!args.export_ply.empty()) {
    if (Status s =
            prt::WriteBakedPly(args.export_ply, bake.scene, bake.transfer, prt::VertexColours(radiance));
        !s.ok())
      return prt::ReportError("prtbake", s);
    say("wrote " + args.export_ply);
  }

  seconds["total"] = Since(total_start);
  if (!args.stats.empty()) {
    j["mrays_per_second"] = transfer_seconds > 0 ? double(bake.rays_cast) / transfer_seconds / 1e6 : 0.0;
    j["threads"] = threads;
    j["output"] = {{"path", output},
                   {"bytes", written.file_bytes},
                   {"geometry_bytes", written.geometry_bytes},
                   {"clusters", written.clusters},
                   {"vertices_written", written.vertices},
                   {"position_error_bound", written.position_error_bound},
                   {"sh_error_bound", written.sh_error_bound}};
    j["seconds"] = seconds;
    if (Status s = prt::WriteFileAtomically(args.stats, j.dump(2) + "\n"); !s.ok())
      return prt::ReportError("prtbake", s);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"prtbake: bake precomputed radiance transfer (per-vertex SH exit transfer) onto a mesh"};
  Args args;
  app.add_option("input", args.input,
                 "mesh file (.obj .ply .off .gltf .glb) or builtin:box-on-plane | builtin:sphere-on-plane | "
                 "builtin:sphere")
      ->capture_default_str();
  app.add_option("--lmax", args.lmax, "highest SH band l (coefficients: (lmax+1)^2)")
      ->check(CLI::Range(0, prt::kMaxLmax))
      ->capture_default_str();
  app.add_option("--rays", args.rays,
                 "rays per vertex above its horizon (the shared direction set holds twice as many)")
      ->check(CLI::Range(16, 1 << 20))
      ->capture_default_str();
  app.add_option("--transfer", args.transfer, "transfer mode")
      ->check(CLI::IsMember({"unshadowed", "shadowed"}))
      ->capture_default_str();
  app.add_option("--albedo", args.albedo, "R,G,B in [0,1]: replaces the albedo of every vertex");
  app.add_option("--env", args.env, "lighting: sky | constant:V | FILE.exr (2:1 lat-long, +y up)")
      ->capture_default_str();
  app.add_flag("--ground", args.ground, "add a ground plane under the input mesh");
  app.add_option("--render", args.render, "write a picture (.png tone-mapped sRGB, .exr linear)");
  app.add_option("--export-ply", args.export_ply,
                 "write the baked mesh as binary PLY with colours and t coefficients");
  app.add_option("--stats", args.stats, "write statistics as JSON (schema: docs/STATS.md)");
  app.add_option("--threads", args.threads, "worker threads (0: all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "seed of the direction set's rotation")->capture_default_str();
  app.add_flag("--quiet", args.quiet, "no progress or messages on stderr");
  app.add_option("--budget", args.budget, "refine until the mesh has this many triangles");
  app.add_option("--tolerance", args.tolerance,
                 "refine until every triangle's error (relative to the largest |t|) is at most this; with "
                 "'sampled' it bounds the radiance error under any unit-power light")
      ->check(CLI::PositiveNumber);
  app.add_option("--estimator", args.estimator, "edge error estimate")
      ->check(CLI::IsMember({"relative", "absolute", "curvature", "sampled"}))
      ->capture_default_str();
  app.add_flag("--uniform", args.uniform, "refine by triangle area only (the uniform baseline)");
  app.add_option("--min-edge", args.min_edge,
                 "do not split triangles whose longest edge is shorter (default 1e-3 x scene diagonal)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-depth", args.max_depth, "do not split a triangle bisected this often")
      ->check(CLI::Range(1, 60))
      ->capture_default_str();
  app.add_option("--measure", args.measure,
                 "measure interpolation error at N area-distributed points (stats: error)")
      ->check(CLI::Range(size_t(1), size_t(1) << 26));
  app.add_option(
         "--priority", args.priority,
         "queue order: error-area (error x sqrt(area), lowers RMS error fastest) or error (the paper's)")
      ->check(CLI::IsMember({"error", "error-area"}))
      ->capture_default_str();
  app.add_flag("--wireframe", args.wireframe, "draw the mesh's edges over --render");
  app.add_option("--max-memory", args.max_memory_mib,
                 "refuse bakes whose estimated peak memory exceeds this many MiB (default: 90% of RAM)")
      ->check(CLI::PositiveNumber);
  app.add_option("-o,--output", args.output, "the .prts file to write (default: the input's stem + .prts)");
  app.add_option("--sh-bits", args.sh_bits,
                 "bits per quantized SH coefficient (range fitted per coefficient)")
      ->check(CLI::Range(8, 16))
      ->capture_default_str();
  app.add_option("--position-bits", args.position_bits, "bits per position axis on the scene's bounding cube")
      ->check(CLI::Range(8, 24))
      ->capture_default_str();
  app.add_option("--cluster-vertices", args.cluster_vertices, "most vertices per cluster")
      ->check(CLI::Range(64u, prt::kMaxClusterVertices))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return prt::RunReportingExceptions(
      "prtbake", [&] { return Run(args); },
      ": lower --budget or --lmax (--max-memory refuses bakes estimated not to fit)");
}

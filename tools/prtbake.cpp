// prtbake: bakes per-vertex PRT transfer onto a mesh. Run reads as parse -> load -> bake ->
// outputs: the bake itself (every stage, the .prts file, the description of what it made) is
// pipeline/bake.h's; this file turns flags into options and writes what else was asked for.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/mesh_io.h"
#include "io/ply_export.h"
#include "pipeline/bake.h"
#include "pipeline/core/json_text.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/describe.h"
#include "pipeline/light.h"
#include "pipeline/target.h"
#include "pipeline/transfer/matrix.h"
#include "tools/cli_common.h"
#include "tools/processes.h"
#include "tools/view/glossy.h"
#include "tools/view/render.h"

namespace {

using prt::Result;
using prt::Status;

// What a single bake bakes when it is given options but no input: the demo scene.
constexpr const char* kDefaultInput = "builtin:box-on-plane";

// The flags; their defaults are the options' own (pipeline/bake.h and what it includes).
const prt::TransferOptions kTransfer;
const prt::RefineOptions kRefine;
const prt::CompressOptions kCompress;
const prt::BakeOptions kBake;

struct Args {
  std::vector<std::string> inputs;  // empty: kDefaultInput, for a single bake
  std::string inputs_from;          // a list file: one input per line
  std::string out_dir;              // a batch: each input's .prts and stats go here
  std::string input;                // the one being baked
  int lmax = kTransfer.lmax;
  int rays = kTransfer.rays;
  std::string transfer = prt::TransferModeName(kTransfer.mode);
  int bounces = kBake.bounces;
  std::string refine_on = "direct";
  std::string albedo;
  std::string env = "sky", env_centre = "+x";
  std::string render, export_ply, stats;
  std::string camera = "auto";
  int threads = 0;
  uint64_t seed = kTransfer.seed;
  bool quiet = false;
  bool ground = false, ground_occluder = false;
  bool keep_textures = false;
  std::string ground_albedo;
  size_t budget = 0;
  double tolerance = 0;
  std::string target_error;  // empty: none; a fraction or a percentage
  bool rays_given = false, estimator_given = false;
  std::string estimator = prt::EstimatorName(kRefine.estimator);
  bool uniform = false;
  std::optional<double> min_edge;
  int max_depth = kRefine.max_depth;
  size_t measure = 0;
  int measure_rays = 0;
  bool wireframe = false;
  std::string priority = prt::PriorityName(kRefine.priority);
  std::string vertex_values = prt::VertexValuesName(kBake.vertex_values);
  double lsq_density = kBake.least_squares.density;
  double lsq_rays = kBake.least_squares.ray_share;
  std::string output;  // empty: input stem + .prts
  uint32_t texel_bits = kCompress.texel_bits;
  uint32_t sh_bits = kCompress.sh_bits, position_bits = kCompress.position_bits,
           cluster_vertices = kCompress.cluster_vertices;
  bool measure_sh_bytes = false;
  double max_memory_mib = 0;  // 0: 90% of physical memory
  std::string brdf = "lambert";
  std::string specular = "0.04,0.04,0.04";
  double cpca_error = prt::GlossyOptions{}.cpca_error;
  std::string glossy_score = "exit";
  uint32_t texels = 0;  // 0: no lightmap
  std::string texel_uv = "auto";
  double texel_tolerance = 0;
  size_t texel_budget = 0;
};

Status ParseAlbedo(const std::string& flag, const std::string& text, float out[3]) {
  float v[3];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f%c", &v[0], &v[1], &v[2], &tail) != 3)
    return prt::InvalidInput(flag + " " + text + ": expected R,G,B");
  for (int i = 0; i < 3; ++i) {
    if (!(v[i] >= 0 && v[i] <= 1))
      return prt::InvalidInput(flag + " " + text + ": components must be in [0, 1]");
    out[i] = v[i];
  }
  return Status::Ok();
}

// --albedo: every vertex of the scene so far.
Status PaintAlbedo(const std::string& text, prt::Scene& scene) {
  float albedo[3];
  PRT_RETURN_IF_ERROR(ParseAlbedo("--albedo", text, albedo));
  for (size_t v = 0; v < scene.vertex_count(); ++v)
    for (int c = 0; c < 3; ++c) scene.albedo[3 * v + c] = albedo[c];
  return Status::Ok();
}

// The .prts name when -o is absent: the input's stem in the current directory.
std::string DefaultOutput(const std::string& input) {
  const std::string name = input.starts_with("builtin:") ? input.substr(8) : input;
  return std::filesystem::path(name).stem().string() + ".prts";
}

// --target-error's value: a fraction in (0, 1), or a percentage ("1%"); 0 when not given.
Result<double> ParseTargetError(const std::string& text) {
  if (text.empty()) return 0.0;
  const bool percent = text.back() == '%';
  double value = 0;
  char tail = 0;
  const std::string number = percent ? text.substr(0, text.size() - 1) : text;
  if (std::sscanf(number.c_str(), "%lf%c", &value, &tail) != 1 || !((percent ? value / 100 : value) > 0) ||
      !((percent ? value / 100 : value) < 1))
    return prt::InvalidInput("--target-error " + text +
                             ": expected a fraction in (0, 1) or a percentage (1%)");
  return percent ? value / 100 : value;
}

// The flags as bake options; the mesh-dependent parts (the memory limit's default aside) are the
// pipeline's.
Result<prt::BakeOptions> MakeOptions(const Args& args) {
  prt::BakeOptions o;
  o.transfer.lmax = args.lmax;
  o.transfer.rays = args.rays;
  PRT_ASSIGN_OR_RETURN(o.transfer.mode, [&]() -> Result<prt::TransferMode> {
    Result<prt::TransferMode> mode = prt::ParseTransferMode(args.transfer);
    if (!mode.ok()) return prt::WithFlag("--transfer", mode.status());
    return mode;
  }());
  o.transfer.seed = args.seed;
  PRT_ASSIGN_OR_RETURN(const double target, ParseTargetError(args.target_error));
  if (target > 0) {
    const char* chosen = args.rays_given        ? "--rays"
                         : args.budget          ? "--budget"
                         : args.tolerance > 0   ? "--tolerance"
                         : args.uniform         ? "--uniform"
                         : args.estimator_given ? "--estimator"
                                                : nullptr;
    if (chosen)
      return prt::InvalidInput(std::string("--target-error chooses the rays and the refinement: drop ") +
                               chosen);
  }
  if (args.budget || args.tolerance > 0 || target > 0) {
    prt::RefineOptions r;
    r.budget = args.budget;
    r.tolerance = args.tolerance;
    Result<prt::Estimator> estimator = prt::ParseEstimator(args.estimator);
    if (!estimator.ok()) return prt::WithFlag("--estimator", estimator.status());
    r.estimator = estimator.value();
    r.uniform = args.uniform;
    r.min_edge = args.min_edge;
    r.max_depth = args.max_depth;
    Result<prt::Priority> priority = prt::ParsePriority(args.priority);
    if (!priority.ok()) return prt::WithFlag("--priority", priority.status());
    r.priority = priority.value();
    o.refine = r;
  } else if (args.uniform) {
    return prt::InvalidInput("--uniform needs --budget");
  }
  Result<prt::VertexValues> values = prt::ParseVertexValues(args.vertex_values);
  if (!values.ok()) return prt::WithFlag("--vertex-values", values.status());
  o.vertex_values = values.value();
  o.least_squares.density = args.lsq_density;
  o.least_squares.ray_share = args.lsq_rays;
  if (Status s = prt::CheckLeastSquaresOptions(o.least_squares); !s.ok())
    return prt::WithFlag("--lsq-density", s);
  o.measure_samples = args.measure;
  o.measure_rays = args.measure_rays;
  if (args.measure_rays && !args.measure) return prt::InvalidInput("--measure-rays needs --measure");
  o.bounces = args.bounces;
  o.refine_on_total = args.refine_on == "total";
  o.compress.sh_bits = args.sh_bits;
  o.compress.texel_bits = args.texel_bits;
  if (args.texel_bits != kCompress.texel_bits && !args.texels) return prt::InvalidInput("--texel-bits needs --texels");
  o.compress.position_bits = args.position_bits;
  o.compress.cluster_vertices = args.cluster_vertices;
  o.compress.measure_sh_bytes = args.measure_sh_bytes;
  o.final_rays = !args.render.empty();
  o.max_memory_bytes =
      args.max_memory_mib > 0 ? args.max_memory_mib * 1048576 : 0.9 * prt::PhysicalMemoryBytes();
  const bool material = args.brdf == "material";
  Result<prt::Brdf> brdf = material ? prt::Brdf{} : prt::ParseBrdf(args.brdf);
  if (!brdf.ok()) {
    std::string message = brdf.status().message();
    if (const size_t at = message.find("expected lambert, "); at != std::string::npos)
      message.insert(at + 18, "material, ");
    return prt::InvalidInput(message);
  }
  if (material && args.specular != Args{}.specular)
    return prt::InvalidInput("--specular and --brdf material: the materials give the specular");
  if (material || brdf->model != prt::BrdfModel::kLambert) {
    prt::GlossyOptions g;
    g.brdf = brdf.value();
    g.from_material = material;
    float f0[3];
    PRT_RETURN_IF_ERROR(ParseAlbedo("--specular", args.specular, f0));
    std::copy_n(f0, 3, g.f0.begin());
    g.cpca_error = args.cpca_error;
    g.refine_on_specular = args.glossy_score == "exit";
    o.glossy = g;
  } else if (args.specular != Args{}.specular || args.cpca_error != Args{}.cpca_error ||
             args.glossy_score != Args{}.glossy_score) {
    return prt::InvalidInput(
        "--specular, --cpca-error and --glossy-score need a glossy --brdf (phong:N or ggx:R)");
  }
  if (args.texels) {
    o.texels =
        prt::TexelOptions{.size = args.texels,
                          .input_coordinates = args.texel_uv == "auto",
                          .sampling = {.tolerance = args.texel_tolerance, .budget = args.texel_budget}};
    if (!args.target_error.empty())
      return prt::InvalidInput(
          "--target-error refines the mesh; a texel bake (--texels) keeps its triangles");
  } else if (args.texel_uv != Args{}.texel_uv || args.texel_tolerance || args.texel_budget) {
    return prt::InvalidInput("--texel-uv, --texel-tolerance and --texel-budget need --texels");
  }
  o.source.input = args.input;
  o.source.env = args.env;
  if (args.env != "sky" && !args.env.starts_with("constant:")) o.source.env_centre = args.env_centre;
  o.source.output = args.output.empty() ? DefaultOutput(args.input) : args.output;
  return o;
}

std::string NoLightWarning(const std::string& env) {
  return "--env " + env +
         ": no pixel of the map holds light (all zero, negative or not a number): the bake is black";
}

// `light`, when given, is the environment already projected (a batch's, once for all inputs).
Result<prt::Scene> Load(const Args& args, prt::BakeOptions& options,
                        const std::optional<prt::ShLight>& light) {
  prt::LoadReport report;
  prt::LoadOptions load;
  load.keep_textures = args.keep_textures;
  load.material_specular = options.glossy && options.glossy->from_material;
  load.lightmap_uv = options.texels && options.texels->input_coordinates;
  PRT_ASSIGN_OR_RETURN(prt::Scene scene, prt::LoadScene(args.input, load, &report));
  options.source.degenerate_dropped = report.degenerate_dropped;
  options.source.warnings = report.warnings;
  if (options.glossy && !options.glossy->from_material) {
    // docs/METHOD.md section 10: a lobe sharper than these loses several percent to the band limit.
    const prt::Brdf& b = options.glossy->brdf;
    const int lmax = options.transfer.lmax;
    const bool five = lmax >= 5;
    if ((b.model == prt::BrdfModel::kGgx && b.roughness < (five ? 0.45f : 0.55f)) ||
        (b.model == prt::BrdfModel::kPhong && b.exponent > (five ? 16.0f : 8.0f)))
      options.source.warnings.push_back(
          "--brdf " + args.brdf + " at lmax " + std::to_string(lmax) +
          ": the lobe is sharper than the SH bands hold; expect highlights several percent off and "
          "ringing (docs/METHOD.md section 10: at lmax 5, GGX 0.6 and Phong 8 are within about 1 %)");
  }
  if (args.keep_textures && !args.albedo.empty())
    return prt::InvalidInput("--albedo and --keep-textures: the kept materials are the albedo");
  if (args.ground && args.ground_occluder)
    return prt::InvalidInput("--ground and --ground-occluder: one ground or the other");
  if (!args.ground_albedo.empty() && !args.ground && !args.ground_occluder)
    return prt::InvalidInput("--ground-albedo needs --ground or --ground-occluder");
  if (args.ground || args.ground_occluder) {
    prt::GroundPlane g;
    g.occluder = args.ground_occluder;
    if (!args.ground_albedo.empty()) {
      float rgb[3];
      PRT_RETURN_IF_ERROR(ParseAlbedo("--ground-albedo", args.ground_albedo, rgb));
      std::copy_n(rgb, 3, g.albedo.begin());
    }
    // The asset's own albedo first (--albedo), so that the ground keeps its own.
    if (!args.albedo.empty()) PRT_RETURN_IF_ERROR(PaintAlbedo(args.albedo, scene));
    prt::AddGroundPlane(scene, g);
    options.source.ground = prt::BakeSource::Ground{g.occluder, g.scale, g.cells, g.albedo};
  } else if (!args.albedo.empty()) {
    PRT_RETURN_IF_ERROR(PaintAlbedo(args.albedo, scene));
  }
  if (light) {
    options.projected_light = *light;
    return scene;
  }
  PRT_ASSIGN_OR_RETURN(options.environment, prt::LoadEnvironmentFlags(args.env, args.env_centre));
  if (prt::HasNoLight(*options.environment)) options.source.warnings.push_back(NoLightWarning(args.env));
  return scene;
}

// The picture and PLY asked for besides the .prts file, each written atomically.
Status WriteOutputs(const Args& args, const prt::BakeOptions& options, const prt::BakeResult& bake,
                    std::map<std::string, double>& seconds) {
  const std::vector<float> radiance = prt::VertexRadiance(bake.transfer, bake.light);
  if (!args.render.empty()) {
    const prt::Stopwatch clock;
    prt::RenderOptions ro;
    ro.wireframe = args.wireframe;
    PRT_ASSIGN_OR_RETURN(ro.camera, prt::ParseCamera(args.camera));
    // A glossy bake shows what its file holds: the matrices rebuilt from their CPCA, each vertex's
    // specular, the highlight seen from the camera.
    const prt::Image image = [&] {
      if (bake.lightmap)
        return prt::RenderSurface(bake.scene, *bake.rays,
                                  prt::LightmapShader(bake.scene, *bake.lightmap, bake.light),
                                  &*options.environment, ro);
      if (!bake.glossy)
        return prt::RenderRadiance(bake.scene, *bake.rays, radiance, &*options.environment, ro);
      const prt::GlossyFileData& g = *bake.glossy;
      const prt::CpcaMatrices cpca{.form = bake.matrix_form,
                                   .basis = int(g.table.basis),
                                   .means = g.table.means,
                                   .bases = g.table.bases,
                                   .weights = g.weights,
                                   .cluster = g.cluster};
      const size_t floats = bake.matrix_form.floats();
      std::vector<float> matrices(floats * bake.scene.vertex_count());
      for (size_t v = 0; v < bake.scene.vertex_count(); ++v) prt::CpcaMatrix(cpca, v, &matrices[floats * v]);
      const prt::ViewLight light = prt::MakeViewLight(*options.environment, bake.light, 0, 0);
      return prt::RenderGlossyInterpolated(bake.scene, bake.transfer, matrices, bake.matrix_form, *bake.rays,
                                           light, prt::FileGlossySurface(g.table, g.specular), ro);
    }();
    const float exposure = prt::SurfaceExposure(bake.scene, radiance);
    PRT_RETURN_IF_ERROR(
        std::filesystem::path(args.render).extension() == ".exr"
            ? prt::WriteExr(args.render, image.width, image.height, image.rgb)
            : prt::WritePng(args.render, image.width, image.height, prt::ToneMap(image, exposure)));
    seconds["render"] = clock.Seconds();
  }
  if (!args.export_ply.empty())
    PRT_RETURN_IF_ERROR(prt::WriteBakedPly(args.export_ply, bake.scene, bake.transfer,
                                           prt::SrgbBytes(prt::ExposedColours(radiance, 1.0f))));
  return Status::Ok();
}

// What each stage of the bake of `scene` under `options` is expected to trace, in points, by the
// label it reports progress under: the whole bake's share and time left on the progress bar. A
// model, not a promise: refinement's new triangles each bring about half a vertex and one and a
// half midpoint samples, the fit samples every edge the refinement did not and about one point per
// triangle (at least 16384), a bounce pass gathers at every vertex.
prt::ProgressPlan BakePlan(const prt::Scene& scene, const prt::BakeOptions& o) {
  const double v0 = double(scene.vertex_count()), t0 = double(scene.triangle_count());
  const double t1 = o.refine && o.refine->budget ? std::max(t0, double(o.refine->budget)) : t0;
  const double v1 = v0 + (t1 - t0) / 2;
  const bool sampled = o.refine && !o.refine->uniform && o.refine->estimator == prt::Estimator::kSampled;
  prt::ProgressPlan plan = {{"transfer", v0}};
  if (o.refine) {
    if (sampled) plan["midpoint samples"] = 1.5 * t0;
    plan["refine"] = (sampled ? 2.0 : 0.5) * (t1 - t0);
  }
  if (o.vertex_values == prt::VertexValues::kLeastSquares)
    plan["least squares"] = (sampled ? 0.3 : 1.5) * t1 + std::max(t1 * o.least_squares.density, 16384.0);
  for (int k = 1; k <= o.bounces; ++k) plan["bounce " + std::to_string(k)] = v1;
  if (o.glossy && !(o.refine && o.glossy->refine_on_specular)) plan["matrices"] = v1;
  if (o.glossy && o.bounces) plan["bounced light"] = v1;
  // About half of a map's texels are covered (the atlas's utilisation).
  if (o.texels) plan["texels"] = 0.5 * double(o.texels->size) * double(o.texels->size);
  if (o.measure_samples) plan["measure"] = double(o.measure_samples);
  plan["compress"] = v1 / 50;
  return plan;
}

// Bakes `args.input` into its outputs; the first failure, said as prtbake says it. Distributed,
// every process runs this: the first one alone speaks and writes, the others trace their share.
Status BakeOne(const Args& args, const std::optional<prt::ShLight>& light, prt::Processes& processes) {
  const prt::Stopwatch total;
  const bool leader = processes.leader(), quiet = args.quiet || !leader;
  const auto say = [&](const std::string& line) {
    if (!quiet) std::fprintf(stderr, "%s\n", line.c_str());
  };
  const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();

  // parse
  Result<prt::BakeOptions> parsed = MakeOptions(args);
  if (!parsed.ok()) return parsed.status();
  prt::BakeOptions& options = parsed.value();
  const double target = ParseTargetError(args.target_error).value();  // checked by MakeOptions
  if (Result<std::optional<prt::Camera>> camera = prt::ParseCamera(args.camera); !camera.ok())
    return camera.status();

  // Nothing is written over an input, and no two outputs are one file.
  if (Status s = prt::CheckOutputsAreNotInputs({{"mesh", args.input}, {"--env", args.env}},
                                               {{"-o", options.source.output},
                                                {"--render", args.render},
                                                {"--export-ply", args.export_ply},
                                                {"--stats", args.stats == "-" ? "" : args.stats}});
      !s.ok())
    return s;

  // An estimate over the limit says how to get under it.
  const auto with_hint = [](const Status& s) {
    return s.code() == prt::StatusCode::kOutOfMemory
               ? Status(s.code(),
                        s.message() + " (--max-memory); lower --budget or --lmax, or split the scene")
               : s;
  };

  // load; every process checks what it loaded, and they agree before the first exchange, so a
  // file one process cannot read ends them all with one message
  const prt::Stopwatch loading;
  Result<prt::Scene> scene = Load(args, options, light);
  // A bake to a target picks its own budget within the memory limit: checked unrefined here.
  prt::BakeOptions checked = options;
  if (target > 0) checked.refine.reset();
  Status ready = scene.ok() ? prt::CheckBake(scene.value(), checked) : scene.status();
  std::optional<prt::AtomicFile> file;
  if (ready.ok() && leader) {
    file.emplace(options.source.output);
    ready = file->Open();
    options.output = file->file();
  }
  if (Status agreed = processes.Agree(ready); !agreed.ok()) return with_hint(agreed);
  options.distribution = processes.distribution();
  std::map<std::string, double> seconds = {{"load", loading.Seconds()}};
  for (const std::string& w : options.source.warnings)
    if (!quiet) std::fprintf(stderr, "prtbake: warning: %s\n", w.c_str());
  if (options.source.degenerate_dropped)
    say("dropped " + std::to_string(options.source.degenerate_dropped) + " degenerate triangles");
  say("loaded " + args.input + ": " + std::to_string(scene->vertex_count()) + " vertices, " +
      std::to_string(scene->triangle_count()) + " triangles");
  if (options.refine && options.refine->budget && options.refine->budget <= scene->triangle_count())
    say("prtbake: warning: --budget " + std::to_string(options.refine->budget) +
        " is at or below the input's " + std::to_string(scene->triangle_count()) +
        " triangles: nothing is refined");

  // bake, into the .prts file (the first process's)
  const prt::ProgressFn progress = prt::MakeProgressBar(!quiet, BakePlan(scene.value(), options));
  prt::TargetReport report;
  Result<prt::BakeResult> baked = target > 0
                                      ? prt::BakeToTarget(scene.value(), options, target, report, progress)
                                      : prt::RunBake(std::move(scene).value(), options, progress);
  prt::FinishProgress();
  if (!baked.ok()) {
    const Status said = with_hint(baked.status());
    // The checks above passed everywhere, so this is this process's alone, met while the others
    // may be waiting for its share: it ends the job (the file is never committed).
    if (processes.size() > 1) {
      std::fprintf(stderr, "prtbake: error: process %d of %d: %s\n", processes.rank(), processes.size(),
                   said.message().c_str());
      processes.Abort(said.exit_code());
    }
    return said;
  }
  if (!leader) return Status::Ok();
  if (Status s = file->Commit(); !s.ok()) return s;
  const prt::BakeResult& bake = baked.value();
  const double tracing = bake.TracingSeconds();
  say("transfer: " + std::to_string(bake.rays_cast) + " rays in " + std::to_string(tracing) + " s (" +
      std::to_string(tracing > 0 ? double(bake.rays_cast) / tracing / 1e6 : 0.0) + " Mrays/s, " +
      std::to_string(threads) + " threads)");
  if (options.refine)
    say("refined " + std::to_string(bake.initial_triangles) + " -> " +
        std::to_string(bake.scene.triangle_count()) + " triangles in " + std::to_string(bake.refine.rounds) +
        " rounds (" + (args.uniform ? std::string("uniform") : args.estimator) + ")");
  for (size_t k = 0; k < bake.bounce.rays.size(); ++k)
    say("bounce " + std::to_string(k + 1) + ": " + std::to_string(bake.bounce.rays[k]) + " rays in " +
        std::to_string(bake.bounce.seconds[k]) + " s (" +
        std::to_string(double(bake.bounce.rays[k]) / bake.bounce.seconds[k] / 1e6) + " Mrays/s)");
  if (target > 0) {
    options.measure_samples = bake.error.samples;
    options.transfer.rays = report.rays;
    options.measure_rays = report.truth_rays;
    options.refine->budget = report.budget;
    options.refine->target_rms = report.target_rms;
  }
  for (const std::string& w : bake.warnings)
    if (!quiet) std::fprintf(stderr, "prtbake: warning: %s\n", w.c_str());
  if (bake.lightmap) {
    const prt::TexelStats& x = bake.texels;
    say(prt::Format(
        "texels: %u x %u, %u charts (%s), %.1f%% covered, stretch %.3f (largest %.3f), %zu of %zu covered "
        "texels traced with %zu rays (%zu inside geometry), seams %.3g%% apart",
        bake.lightmap->size, bake.lightmap->size, x.charts, x.from_input ? "the input's" : "atlas",
        100 * x.utilisation, x.stretch_mean, x.stretch_max, x.traced, x.samples, x.rays, x.inside,
        100 * x.seams.relative_rms));
  }
  if (options.measure_samples)
    say("error over " + std::to_string(bake.error.samples) + " samples: transfer rms " +
        std::to_string(bake.error.transfer_rms) + " max " + std::to_string(bake.error.transfer_max) +
        ", radiance rms " + std::to_string(bake.error.radiance_rms) + ", ray noise " +
        std::to_string(bake.error.noise_rms));
  if (target > 0) {
    const std::string line = prt::Format(
        "target error %.3g%%: %s %.3g%% against an independent truth (planned: interpolation %.3g%%, ray "
        "noise "
        "%.3g%%) at %d rays per vertex and %zu triangles, in %d pass%s",
        100 * target, report.met ? "reached" : "not reached,", 100 * report.reached,
        100 * report.interpolation, 100 * report.noise, report.rays, bake.scene.triangle_count(),
        report.passes, report.passes > 1 ? "es" : "");
    if (report.met)
      say(line);
    else if (!quiet)
      std::fprintf(stderr, "prtbake: warning: %s%s\n", line.c_str(),
                   report.limit.empty() ? "" : ("; stopped short by " + report.limit).c_str());
  }
  if (bake.glossy) {
    const prt::GlossyTable& t = bake.glossy->table;
    std::string rays =
        bake.matrix_rays ? prt::Format("%zu rays", bake.matrix_rays) : std::string("on the transfer's rays");
    if (bake.matrix_form.per_channel)
      rays +=
          prt::Format(", per channel with the light bounced onto them, %zu rays", bake.bounced_light_rays);
    const std::string line = prt::Format(
        "glossy: %zu transfer matrices (%s) as %u CPCA clusters of %u basis matrices, %.3g%% of their RMS",
        bake.scene.vertex_count(), rays.c_str(), t.clusters, t.basis, 100 * bake.cpca_error);
    if (bake.cpca_error <= options.glossy->cpca_error)
      say(line);
    else if (!quiet)  // the largest candidate (256 clusters of 16) was not enough
      std::fprintf(stderr, "prtbake: warning: %s, short of --cpca-error %.3g%% (the most accurate tried)\n",
                   line.c_str(), 100 * options.glossy->cpca_error);
  }
  say("wrote " + options.source.output + ": " + std::to_string(bake.written.file_bytes) + " bytes, " +
      std::to_string(bake.written.clusters) + " clusters, " +
      std::to_string(double(bake.written.file_bytes) / double(std::max<uint64_t>(bake.written.vertices, 1))) +
      " bytes/vertex");

  // outputs
  if (Status s = WriteOutputs(args, options, bake, seconds); !s.ok()) return s;
  if (!args.render.empty()) say("wrote " + args.render);
  if (!args.export_ply.empty()) say("wrote " + args.export_ply);
  seconds["total"] = total.Seconds();
  nlohmann::ordered_json run = prt::DescribeRun(options, bake, threads, seconds);
  if (target > 0)
    run["target_error"] = {
        {"target", report.target},
        {"met", report.met},
        {"reached", report.reached},
        {"planned_interpolation", report.interpolation},
        {"planned_ray_noise", report.noise},
        {"pilot_ray_noise", report.pilot_noise},
        {"pilot_rays", prt::kPilotRays},
        {"rays_per_vertex", report.rays},
        {"refinement_target_rms", report.target_rms},
        {"estimated_rms", bake.refine.estimated_rms},
        {"passes", report.passes},
        {"limit", report.limit.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(report.limit)}};
  run["processes"] = processes.size();
  if (const prt::Distribution* d = processes.distribution()) {
    const prt::Distribution::Traffic t = d->traffic();
    run["exchanges"] = {{"count", t.exchanges}, {"bytes_received", t.bytes_received}, {"seconds", t.seconds}};
  }
  if (args.stats == "-") {
    std::printf("%s\n", prt::DumpJson(run, 2).c_str());
  } else if (!args.stats.empty()) {
    if (Status s = prt::WriteFileAtomically(args.stats, prt::DumpJson(run, 2) + "\n"); !s.ok()) return s;
  }
  return Status::Ok();
}

// The inputs of a batch: the positional ones, then the list file's lines (blank lines and lines
// starting with # skipped).
Result<std::vector<std::string>> BatchInputs(const Args& args) {
  std::vector<std::string> inputs = args.inputs;
  if (args.inputs_from.empty()) return inputs;
  PRT_ASSIGN_OR_RETURN(const std::string text, prt::ReadFile(args.inputs_from, 1 << 24));
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(at, end - at);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.pop_back();
    if (!line.empty() && line[0] != '#') inputs.push_back(line);
    at = end + 1;
  }
  return inputs;
}

// Where a batch writes each input's .prts (its stats beside it, .stats.json for .prts): DIR/STEM.prts,
// STEM the file's name without its extension (a built-in's name). Inputs whose stems collide keep
// their folders below the deepest folder all of them share (a/Box.gltf and b/Box.gltf: DIR/a/Box.prts
// and DIR/b/Box.prts), and those still colliding, in one folder, keep their extension too
// (box.obj, box.glb: DIR/box.obj.prts, DIR/box.glb.prts). The same input twice still collides.
std::vector<std::string> BatchOutputs(const std::vector<std::string>& inputs, const std::string& dir) {
  namespace fs = std::filesystem;
  const auto stem = [](const std::string& input) { return fs::path(DefaultOutput(input)).stem().string(); };
  const auto folder = [](const std::string& input) {
    if (input.starts_with("builtin:")) return fs::path("builtin");
    std::error_code ec;
    const fs::path absolute = fs::absolute(input, ec);
    return (ec ? fs::path(input) : absolute).lexically_normal().parent_path();
  };
  std::map<std::string, std::vector<size_t>> by_stem;
  for (size_t i = 0; i < inputs.size(); ++i) by_stem[stem(inputs[i])].push_back(i);
  std::vector<std::string> out(inputs.size());
  for (const auto& [name, group] : by_stem) {
    if (group.size() == 1) {
      out[group[0]] = (fs::path(dir) / (name + ".prts")).string();
      continue;
    }
    // The deepest folder every input of the group is in.
    fs::path common = folder(inputs[group[0]]);
    for (size_t i : group) {
      const fs::path f = folder(inputs[i]);
      fs::path shared;
      for (auto a = common.begin(), b = f.begin(); a != common.end() && b != f.end() && *a == *b; ++a, ++b)
        shared /= *a;
      common = shared;
    }
    std::map<std::string, int> in_folder;
    for (size_t i : group) ++in_folder[folder(inputs[i]).string()];
    for (size_t i : group) {
      const fs::path f = folder(inputs[i]);
      const std::string file = in_folder[f.string()] > 1 ? fs::path(inputs[i]).filename().string() : name;
      out[i] = (fs::path(dir) / f.lexically_relative(common) / (file + ".prts")).lexically_normal().string();
    }
  }
  return out;
}

constexpr const char* kOutOfMemoryHint =
    ": lower --budget or --lmax (--max-memory refuses bakes estimated not to fit)";

// A batch: every input baked into --out-dir as STEM.prts with STEM.stats.json, under one
// environment projected once; a failure is reported and the rest still baked. Writes
// DIR/summary.json; exit 0 only when every input baked.
int RunBatch(const Args& args, prt::Processes& processes) {
  const auto fail = [](const Status& s) { return prt::ReportError("prtbake", s); };
  if (processes.size() > 1)
    return processes.leader() ? fail(prt::Unsupported("--out-dir: a batch runs in one process; a distributed "
                                                      "bake takes one input (run one job per input)"))
                              : 2;
  for (const auto& [flag, value] :
       {std::pair{"-o", args.output}, std::pair{"--render", args.render},
        std::pair{"--export-ply", args.export_ply}, std::pair{"--stats", args.stats}})
    if (!value.empty())
      return fail(prt::InvalidInput(std::string(flag) +
                                    ": a batch writes each input's .prts and stats into --out-dir; render or "
                                    "export them with prts"));
  Result<std::vector<std::string>> listed = BatchInputs(args);
  if (!listed.ok()) return fail(prt::WithFlag("--inputs-from", listed.status()));
  const std::vector<std::string>& inputs = listed.value();
  if (inputs.empty()) return fail(prt::InvalidInput("the batch has no inputs"));
  std::error_code ec;
  std::filesystem::create_directories(args.out_dir, ec);
  if (ec || !std::filesystem::is_directory(args.out_dir))
    return fail(prt::InvalidInput("--out-dir " + args.out_dir + ": cannot create the directory"));
  const std::vector<std::string> outputs = BatchOutputs(inputs, args.out_dir);  // inputs[i]'s .prts
  std::map<std::string, std::string> by_output;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (auto [it, fresh] = by_output.emplace(outputs[i], inputs[i]); !fresh)
      return fail(prt::InvalidInput(it->second + " and " + inputs[i] + " would both write " + outputs[i]));
    std::filesystem::create_directories(std::filesystem::path(outputs[i]).parent_path(), ec);
  }
  // The environment, loaded and projected once for every input.
  Result<prt::Environment> env = prt::LoadEnvironmentFlags(args.env, args.env_centre);
  if (!env.ok()) return fail(env.status());
  if (prt::HasNoLight(env.value()) && !args.quiet)
    std::fprintf(stderr, "prtbake: warning: %s\n", NoLightWarning(args.env).c_str());
  const std::optional<prt::ShLight> light = prt::ProjectEnvironment(env.value(), args.lmax);
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  size_t failed = 0;
  int worst = 0;
  const prt::Stopwatch total;
  for (size_t i = 0; i < inputs.size(); ++i) {
    Args job = args;
    job.input = inputs[i];
    job.output = outputs[i];
    job.stats = std::filesystem::path(job.output).replace_extension(".stats.json").string();
    if (!args.quiet) std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, inputs.size(), job.input.c_str());
    const prt::Stopwatch clock;
    const Status s =
        prt::StatusOfExceptions([&] { return BakeOne(job, light, processes); }, kOutOfMemoryHint);
    nlohmann::ordered_json r = {{"input", job.input}, {"ok", s.ok()}, {"seconds", clock.Seconds()}};
    if (s.ok()) {
      r["output"] = job.output;
      r["stats"] = job.stats;
    } else {
      ++failed;
      worst = std::max(worst, prt::ReportError("prtbake", s));
      r["error"] = s.message();
    }
    results.push_back(r);
  }
  const nlohmann::ordered_json summary = {{"inputs", inputs.size()},    {"baked", inputs.size() - failed},
                                          {"failed", failed},           {"env", args.env},
                                          {"seconds", total.Seconds()}, {"results", results}};
  const std::string path = (std::filesystem::path(args.out_dir) / "summary.json").string();
  if (Status s = prt::WriteFileAtomically(path, prt::DumpJson(summary, 2) + "\n"); !s.ok()) return fail(s);
  if (!args.quiet)
    std::fprintf(stderr, "baked %zu of %zu inputs into %s (%s)\n", inputs.size() - failed, inputs.size(),
                 args.out_dir.c_str(), path.c_str());
  return worst;
}

int Run(const Args& args, prt::Processes& processes) {
  const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  // Every process of a distributed bake meets the same failures in what follows; the first says it.
  const auto fail = [&](const Status& s) {
    return processes.leader() ? prt::ReportError("prtbake", s) : s.exit_code();
  };
  if (!args.out_dir.empty()) return RunBatch(args, processes);
  if (args.inputs.size() > 1 || !args.inputs_from.empty())
    return fail(prt::InvalidInput("several inputs need --out-dir (a batch)"));
  Args one = args;
  one.input = args.inputs.empty() ? kDefaultInput : args.inputs[0];
  const Status s = BakeOne(one, std::nullopt, processes);
  return s.ok() ? 0 : fail(s);
}

// CLI11 checks for what its own let through: NaN (every comparison with it is false) and
// integers that do not fit (they wrap or saturate).
const CLI::Validator kFinite = prt::FiniteNumber();
const CLI::Validator kWholeUint64(
    [](std::string& text) {
      uint64_t value = 0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      return error == std::errc() && end == text.data() + text.size()
                 ? std::string()
                 : "expected a whole number from 0 to 18446744073709551615, got " + text;
    },
    "UINT64");

// The names of `values`, as `name` gives them.
template <class T, size_t N>
std::vector<std::string> Names(const T (&values)[N], const char* (*name)(T)) {
  std::vector<std::string> out;
  for (T v : values) out.push_back(name(v));
  return out;
}

std::string EstimatorChoices() {
  std::string s;
  for (prt::Estimator e : prt::kEstimators)
    s += (s.empty() ? "" : " | ") + std::string(prt::EstimatorName(e));
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  Result<std::unique_ptr<prt::Processes>> processes = prt::Processes::Start(&argc, &argv);
  if (!processes.ok()) return prt::ReportError("prtbake", processes.status());
  CLI::App app{"prtbake: bake precomputed radiance transfer (per-vertex SH exit transfer) onto a mesh"};
  Args args;
  // A bare prtbake says how to use it rather than bake the demo scene into the current folder.
  if (argc == 1) {
    if (processes.value()->leader())
      std::fprintf(stderr,
                   "prtbake: no input: name a mesh file or builtin:NAME, e.g. prtbake %s -o box.prts "
                   "(prtbake --help lists every option)\n",
                   kDefaultInput);
    return 2;
  }
  app.add_option("input", args.inputs,
                 "mesh files (.obj .ply .off .stl .gltf .glb) or " +
                     prt::BuiltinSceneNames(" | ", "builtin:") +
                     "; several need --out-dir; none: " + kDefaultInput + " (with at least one option)");
  app.add_option(
      "--out-dir", args.out_dir,
      "bake a batch: each input to DIR/STEM.prts and DIR/STEM.stats.json (inputs of one stem in "
      "different folders: those folders mirrored under DIR; in one folder: DIR/STEM.EXT.prts), the "
      "environment projected once, a failure reported and the rest still baked; DIR/summary.json "
      "lists them all");
  app.add_option("--inputs-from", args.inputs_from,
                 "with --out-dir: also bake the inputs listed in FILE, one per line");
  app.add_option("--lmax", args.lmax, "highest SH band l (coefficients: (lmax+1)^2)")
      ->check(CLI::Range(0, prt::kMaxLmax))
      ->capture_default_str();
  app.add_option("--rays", args.rays,
                 "rays per vertex above its horizon (the shared direction set holds twice as many)")
      ->check(CLI::Range(prt::kMinRays, prt::kMaxRays))
      ->capture_default_str();
  app.add_option("--transfer", args.transfer, "transfer mode: unshadowed | shadowed")
      ->check(prt::OneOf({"unshadowed", "shadowed"}))
      ->capture_default_str();
  app.add_option("--bounces", args.bounces,
                 "interreflection passes added to the shadowed transfer of the final mesh (colour bleeds "
                 "with coloured albedo)")
      ->check(CLI::Range(0, prt::kMaxBounces))
      ->capture_default_str();
  app.add_option("--refine-on", args.refine_on,
                 "with --bounces: refine where the direct transfer changes (then bounce the final mesh) or "
                 "where the total does (twice the refinement's rays; docs/METHOD.md section 8)")
      ->check(prt::OneOf({"direct", "total"}))
      ->capture_default_str();
  app.add_option("--albedo", args.albedo, "R,G,B in [0,1]: replaces the albedo of every vertex");
  app.add_option("--env", args.env, "lighting: sky | constant:V | FILE.exr (2:1 lat-long, +y up)")
      ->capture_default_str();
  app.add_option("--env-centre", args.env_centre, prt::kEnvCentreHelp)
      ->check(prt::OneOf({"+x", "-z"}))
      ->capture_default_str();
  app.add_flag("--ground", args.ground,
               "add a ground plane under the input mesh, baked, refined and written with it");
  app.add_flag("--ground-occluder", args.ground_occluder,
               "add a ground plane that only shadows and reflects: not refined, not in --budget, not written "
               "(the file holds the asset alone; its provenance records the ground for reference renders)");
  app.add_option("--ground-albedo", args.ground_albedo, "R,G,B of the ground plane (default 0.8,0.8,0.8)");
  app.add_flag(
      "--keep-textures", args.keep_textures,
      "keep the input's materials as they are: the transfer leaves the surface's own albedo out, and the "
      ".prts carries texture coordinates, materials and images (format 1.3), which prts render, the viewer "
      "and the exported glb multiply back in, texel by texel");
  app.add_option(
         "--texels", args.texels,
         "also bake an N x N lightmap: the transfer in texels, over the input's own lightmap coordinates "
         "(glTF TEXCOORD_1, else TEXCOORD_0, OBJ vt) when they fit, else an atlas of its own; the mesh keeps "
         "its triangles (format 1.6)")
      ->check(CLI::Range(prt::kMinLightmapSize, prt::kMaxLightmapSize));
  app.add_option(
         "--texel-uv", args.texel_uv,
         "with --texels: auto (the input's lightmap coordinates when they lie in [0,1] without overlap) or "
         "atlas (always make one)")
      ->check(prt::OneOf({"auto", "atlas"}))
      ->capture_default_str();
  app.add_option(
         "--texel-tolerance", args.texel_tolerance,
         "with --texels: sample adaptively, tracing 8 x 8 blocks at their corners and splitting a block "
         "while "
         "its corners' interpolation misses the transfer traced at its midpoints by more than this (relative "
         "to the largest |t|); the other texels are interpolated")
      ->check(CLI::Range(0.0, 0.999));
  app.add_option(
         "--texel-budget", args.texel_budget,
         "with --texels: sample adaptively, tracing at most this many texels (each --rays rays), the worst "
         "blocks split first; chart borders are always traced")
      ->transform(prt::Count());
  app.add_option("--render", args.render, "write a picture (.png tone-mapped sRGB, .exr linear)")
      ->check(prt::ImageFile());
  app.add_option("--camera", args.camera, "--render's camera: auto | EYE,TARGET,UP[,FOV] (9 or 10 numbers)")
      ->capture_default_str();
  app.add_option("--export-ply", args.export_ply,
                 "write the baked mesh as binary PLY with colours and t coefficients");
  app.add_option("--stats", args.stats, "write statistics as JSON (schema: docs/STATS.md); - for stdout");
  app.add_option("--threads", args.threads, "worker threads (0: all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "seed of the direction set's rotation")
      ->check(kWholeUint64)
      ->capture_default_str();
  app.add_flag("--quiet", args.quiet, "no progress or messages on stderr");
  app.add_option(
         "--budget", args.budget,
         "refine until the mesh has this many triangles (without --budget or --tolerance nothing is refined)")
      ->transform(prt::Count())
      ->check(CLI::Range(size_t(1), size_t(1) << 31));
  app.add_option("--tolerance", args.tolerance,
                 "refine until every triangle's error (relative to the largest |t|) is at most this; with "
                 "'sampled' it bounds the radiance error under any unit-power light")
      ->check(prt::PositiveNumber());
  app.add_option("--target-error", args.target_error,
                 "choose the rays per vertex and the refinement to reach this error (a fraction, or a "
                 "percentage: 1%): the relative RMS exit radiance error under any unit-power light; measured "
                 "after the bake (stats: target_error), and said when a limit stops it short");
  app.add_option("--estimator", args.estimator, "edge error estimate: " + EstimatorChoices())
      ->check(prt::OneOf(Names(prt::kEstimators, prt::EstimatorName)))
      ->capture_default_str();
  app.add_flag("--uniform", args.uniform, "refine by triangle area only (the uniform baseline)");
  app.add_option("--min-edge", args.min_edge,
                 "do not split triangles whose longest edge is shorter (default " +
                     std::to_string(prt::kDefaultMinEdgeFraction).substr(0, 5) + " x scene diagonal)")
      ->check(prt::NonNegativeNumber());
  app.add_option("--max-depth", args.max_depth, "do not split a triangle bisected this often")
      ->check(CLI::Range(1, prt::kMaxDepth))
      ->capture_default_str();
  app.add_option("--measure", args.measure,
                 "measure interpolation error at N area-distributed points (stats: error)")
      ->transform(prt::Count())
      ->check(CLI::Range(size_t(1), prt::kMaxMeasureSamples));
  app.add_option(
         "--measure-rays", args.measure_rays,
         "trace --measure's truth with this many rays over an independent direction set, so that it "
         "measures the error against the converged transfer, ray noise included (stats: error.error_rms)")
      ->check(CLI::Range(prt::kMinRays, prt::kMaxRays));
  app.add_option(
         "--priority", args.priority,
         "queue order: error-area (error x sqrt(area), lowers RMS error fastest) or error (the paper's)")
      ->check(prt::OneOf({std::begin(prt::kPriorityNames), std::end(prt::kPriorityNames)}))
      ->capture_default_str();
  app.add_flag("--wireframe", args.wireframe, "draw the mesh's edges over --render");
  app.add_option("--vertex-values", args.vertex_values,
                 "point (the traced value at each vertex) | least-squares (the values whose interpolation "
                 "fits samples over the whole surface best, docs/METHOD.md)")
      ->check(prt::OneOf({std::begin(prt::kVertexValuesNames), std::end(prt::kVertexValuesNames)}))
      ->capture_default_str();
  app.add_option("--lsq-density", args.lsq_density,
                 "least-squares interior samples per triangle of mean area (at least one per triangle)")
      ->check(kFinite)
      ->capture_default_str();
  app.add_option("--lsq-rays", args.lsq_rays,
                 "the fit casts at most this share of the bake's other rays, tracing its samples where "
                 "interpolating the point values fails most (0: trace every sample)")
      ->check(CLI::NonNegativeNumber & kFinite)
      ->capture_default_str();
  app.add_option("--max-memory", args.max_memory_mib,
                 "refuse bakes whose estimated peak memory exceeds this many MiB (default: 90% of RAM)")
      ->check(prt::PositiveNumber());
  app.add_option(
         "--brdf", args.brdf,
         "the surfaces' reflectance: lambert (diffuse) | phong:N (normalised Phong, exponent N) | "
         "ggx:R (glTF's metallic-roughness specular, roughness R) on top of the diffuse albedo; a glossy "
         "BRDF also stores a transfer matrix per vertex (format 1.4)")
      ->capture_default_str();
  app.add_option(
         "--specular", args.specular,
         "R,G,B in [0,1]: a glossy BRDF's specular colour (GGX: Fresnel's F0; 0.04 is glTF's dielectric)")
      ->capture_default_str();
  app.add_option(
         "--cpca-error", args.cpca_error,
         "the transfer matrices' clustered PCA: the cheapest whose RMS error is at most this share of "
         "the matrices' RMS")
      ->capture_default_str();
  app.add_option("--glossy-score", args.glossy_score,
                 "what refinement scores in a glossy bake: exit (the exit radiance, diffuse and specular, "
                 "over every view) | diffuse (the diffuse transfer alone, as a diffuse bake)")
      ->check(CLI::IsMember({"exit", "diffuse"}))
      ->capture_default_str();
  app.add_option("-o,--output", args.output, "the .prts file to write (default: the input's stem + .prts)");
  app.add_option("--texel-bits", args.texel_bits,
                 "with --texels: bits per quantized lightmap coefficient (range fitted per coefficient)")
      ->check(CLI::Range(prt::kMinTexelBits, prt::kMaxTexelBits))
      ->capture_default_str();
  app.add_option("--sh-bits", args.sh_bits,
                 "bits per quantized SH coefficient (range fitted per coefficient)")
      ->check(CLI::Range(prt::kMinShBits, prt::kMaxShBits))
      ->capture_default_str();
  app.add_option("--position-bits", args.position_bits, "bits per position axis on the scene's bounding cube")
      ->check(CLI::Range(prt::kMinPositionBits, prt::kMaxPositionBits))
      ->capture_default_str();
  app.add_option("--cluster-vertices", args.cluster_vertices, "most vertices per cluster")
      ->check(CLI::Range(prt::kMinClusterVertices, prt::kMaxClusterVertices))
      ->capture_default_str();
  app.add_flag(
      "--measure-sh-bytes", args.measure_sh_bytes,
      "record each cluster's SH bytes in the file (prts info's split of geometry and SH): encodes every "
      "cluster twice");
  // Only the first process of a distributed run speaks.
  if (const std::optional<int> ended = prt::ParseOrExit(app, argc, argv, processes.value()->leader()))
    return *ended;
  args.rays_given = app.count("--rays") > 0;
  args.estimator_given = app.count("--estimator") > 0;
  return prt::RunReportingExceptions(
      "prtbake", [&] { return Run(args, *processes.value()); }, kOutOfMemoryHint);
}

#include "pipeline/bake.h"

#include <tbb/flow_graph.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "pipeline/core/stopwatch.h"
#include "pipeline/describe.h"
#include "pipeline/light.h"
#include "pipeline/transfer/matrix.h"

namespace prt {
namespace {

using Node = tbb::flow::continue_node<tbb::flow::continue_msg>;

// What the nodes share besides the result: the first failure and the timings. A failed node
// still signals its successors (a continue_node fires when all its predecessors have), and they
// skip their work.
class GraphState {
 public:
  // Runs `work` as node `stage` unless an earlier node failed; records its span and status.
  void Run(const char* stage, const std::function<Status()>& work) {
    if (failed_) return;
    const double begin = clock_.Seconds();
    Status s = work();
    const double end = clock_.Seconds();
    std::lock_guard lock(mutex_);
    timeline_.push_back({stage, begin, end});
    seconds_[stage] += end - begin;
    if (!s.ok() && !failed_.exchange(true)) failure_ = std::move(s);
  }
  void AddSeconds(const std::string& stage, double s) {
    std::lock_guard lock(mutex_);
    seconds_[stage] += s;
  }
  double Seconds() const { return clock_.Seconds(); }

  // After the graph is done.
  Status failure() const { return failed_ ? failure_ : Status(); }
  std::vector<StageSpan> timeline() && {
    std::sort(timeline_.begin(), timeline_.end(),
              [](const StageSpan& a, const StageSpan& b) { return a.start < b.start; });
    return std::move(timeline_);
  }
  std::map<std::string, double> seconds() && { return std::move(seconds_); }

 private:
  const Stopwatch clock_;
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  Status failure_;
  std::vector<StageSpan> timeline_;
  std::map<std::string, double> seconds_;
};

}  // namespace

double BakeResult::TracingSeconds() const {
  double s = 0;
  for (const char* stage : {"transfer", "refine_transfer"})
    if (const auto it = seconds.find(stage); it != seconds.end()) s += it->second;
  return s;
}

BakeOptions DefaultBakeOptions(int rays, size_t budget) {
  BakeOptions o;
  o.transfer.rays = rays;
  if (budget) {
    RefineOptions r;
    r.budget = budget;
    o.refine = r;
  }
  return o;
}

Status CheckBakeOptions(const BakeOptions& options) {
  const TransferOptions& t = options.transfer;
  if (t.lmax < 0 || t.lmax > kMaxLmax)
    return InvalidInput("lmax " + std::to_string(t.lmax) + ": must be 0 to " + std::to_string(kMaxLmax));
  if (t.rays < kMinRays || t.rays > kMaxRays)
    return InvalidInput("rays per vertex " + std::to_string(t.rays) + ": must be " +
                        std::to_string(kMinRays) + " to " + std::to_string(kMaxRays));
  if (options.refine) PRT_RETURN_IF_ERROR(CheckRefineOptions(*options.refine));
  if (options.bounces < 0 || options.bounces > kMaxBounces)
    return InvalidInput("bounces " + std::to_string(options.bounces) + ": must be 0 to " +
                        std::to_string(kMaxBounces));
  if (options.bounces && t.mode != TransferMode::kShadowed)
    return InvalidInput(
        "bounces need shadowed transfer: unshadowed transfer has no blocked directions to gather from");
  if (options.refine_on_total && !(options.bounces && options.refine))
    return InvalidInput(
        "refining on the total transfer needs bounces and refinement (a budget or tolerance)");
  PRT_RETURN_IF_ERROR(CheckLeastSquaresOptions(options.least_squares));
  if (options.projected_light && options.projected_light->lmax != t.lmax)
    return InvalidInput("the projected light has lmax " + std::to_string(options.projected_light->lmax) +
                        ", the transfer " + std::to_string(t.lmax));
  if (options.measure_samples && !options.has_light())
    return InvalidInput("the error measurement needs an environment to light the radiance error");
  if (options.measure_rays && (options.measure_rays < kMinRays || options.measure_rays > kMaxRays))
    return InvalidInput("measurement rays " + std::to_string(options.measure_rays) + ": must be " +
                        std::to_string(kMinRays) + " to " + std::to_string(kMaxRays));
  if (options.measure_samples > kMaxMeasureSamples)
    return InvalidInput("measurement samples " + std::to_string(options.measure_samples) + ": at most " +
                        std::to_string(kMaxMeasureSamples));
  if (const std::optional<GlossyOptions>& g = options.glossy) {
    if (g->brdf.model == BrdfModel::kLambert && !g->from_material)
      return InvalidInput(
          "a glossy bake needs a glossy BRDF (phong:N or ggx:R); lambert is the diffuse bake");
    for (float f : g->f0)
      if (!(f >= 0 && f <= 1)) return InvalidInput("specular colour: each channel must be in [0, 1]");
    if (!(g->cpca_error > 0 && g->cpca_error < 1))
      return InvalidInput("CPCA error: must be a fraction in (0, 1)");
    // The exit score traces the matrices on the transfer's rays, which gather no bounced light.
    if (options.refine_on_total && g->refine_on_specular)
      return InvalidInput(
          "refining a glossy bake on the total transfer needs the diffuse score (--glossy-score "
          "diffuse): the exit score's matrices hold no bounced light");
  }
  if (const std::optional<TexelOptions>& x = options.texels) {
    PRT_RETURN_IF_ERROR(CheckLightmapSize(x->size));
    if (options.refine)
      return InvalidInput(
          "texels keep the input's triangles: a texel bake takes no refinement (--budget, --tolerance)");
    if (options.glossy)
      return InvalidInput("texels hold diffuse transfer: a texel bake cannot be glossy (--brdf)");
    const TexelSampling& s = x->sampling;
    if (!(s.tolerance >= 0 && s.tolerance < 1))
      return InvalidInput("texel tolerance " + std::to_string(s.tolerance) +
                          ": must be a fraction in [0, 1)");
    if (s.coarse < 2 || s.coarse > 64 || (s.coarse & (s.coarse - 1)))
      return InvalidInput("texel lattice " + std::to_string(s.coarse) +
                          ": must be a power of two from 2 to 64");
  }
  if (!(options.max_memory_bytes >= 0) || !std::isfinite(options.max_memory_bytes))
    return InvalidInput("memory limit: must be a finite number of bytes >= 0");
  return CheckCompressOptions(options.compress);
}

// The triangles a refinement can reach: its budget, or with a tolerance alone, what --min-edge and
// --max-depth allow (a triangle whose longest edge is e has an area of at least about 0.2 e^2 when
// bisection keeps its angles bounded).
size_t ReachableTriangles(const Scene& scene, const RefineOptions& r) {
  if (r.budget) return r.budget;
  const double min_edge = MinEdgeFor(r, scene);
  double area = 0;
  for (size_t t = 0; t < scene.triangle_count(); ++t) area += TriangleArea(scene, t);
  const double by_depth = double(scene.triangle_count()) * std::ldexp(1.0, std::min(r.max_depth, 40));
  const double by_edge = min_edge > 0 ? area / (0.2 * min_edge * min_edge) : by_depth;
  return size_t(std::min({by_depth, by_edge, 1e15}));
}

namespace {
std::string Number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}
}  // namespace

Status CheckScene(const Scene& scene) {
  if (scene.triangle_count() == 0) return InvalidInput("the scene has no triangles");
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < scene.positions.size(); ++i) {
    const double x = scene.positions[i];
    if (!(std::abs(x) <= kMaxCoordinate))
      return InvalidInput("vertex " + std::to_string(i / 3) + ": coordinate " + Number(x) +
                          " is beyond +-1e15; scale the mesh down");
    lo[i % 3] = std::min(lo[i % 3], x), hi[i % 3] = std::max(hi[i % 3], x);
  }
  if (!scene.specular.empty() && (scene.specular.size() != 4 * scene.vertex_count() || !scene.specular_brdf))
    return InvalidInput("the scene's specular does not cover its vertices");
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  if (!(extent >= kMinExtent))
    return InvalidInput("the scene is " + Number(extent) +
                        " across, too small for the file's position grid (at least 1e-5); scale the mesh up");
  return Status::Ok();
}

double EstimatedPeakBytes(const Scene& scene, const BakeOptions& options) {
  const bool refine = options.refine.has_value();
  const size_t budget = refine ? ReachableTriangles(scene, *options.refine) : 0;
  const double added = double(budget > scene.triangle_count() ? budget - scene.triangle_count() : 0) / 2;
  const double stride = double(ChannelCount(scene)) * ShCoeffCount(options.transfer.lmax);
  // The fit holds the edge list, the matrix and 8 bytes per vertex and column, while the
  // refinement's state (its midpoint samples, which the fit reuses) is still alive.
  const double triangles_out = double(std::max(scene.triangle_count(), budget));
  const double fit = options.vertex_values == VertexValues::kLeastSquares
                         ? 200.0 * triangles_out + 8.0 * stride * (double(scene.vertex_count()) + added)
                         : 0.0;
  // Bounces keep two more transfer arrays and the vertices' sectors (~100 bytes a vertex), and
  // a BVH over the refined mesh (counted in the 100 bytes per output vertex).
  const double bounce =
      options.bounces ? (8.0 * stride + 100.0) * (double(scene.vertex_count()) + added) : 0.0;
  // The matrices are traced last, but counted on top: they outlive everything else in the result.
  // Twice: their clustered PCA holds a candidate's weights and its refits' scratch beside them.
  // With bounces they are full and per channel (matrix.h's R). Streamed (pipeline/glossy.h), a
  // sample's twice and a chunk's are held, and every vertex's cluster and weights (68 bytes).
  const double floats = options.bounces
                            ? double(ChannelCount(scene)) * std::pow(ShCoeffCount(options.transfer.lmax), 2)
                            : double(PackedMatrixSize(options.transfer.lmax));
  const double vertices_out = double(scene.vertex_count()) + added;
  double matrices = 0;
  if (const std::optional<GlossyOptions>& g = options.glossy) {
    const bool large = vertices_out > double(g->stream_above), scored = refine && g->refine_on_specular;
    const double packed = double(PackedMatrixSize(options.transfer.lmax));
    const double streamed = 4.0 * floats * double(2 * kStreamSample + kStreamChunk) + 68.0 * vertices_out;
    if (!large)
      matrices = 8.0 * floats * vertices_out;
    else if (!scored)
      matrices = streamed;
    else  // refinement's matrices, held; with bounces dropped for the stream
      matrices =
          options.bounces ? std::max(4.0 * packed * vertices_out, streamed) : 8.0 * packed * vertices_out;
  }
  // A lightmap holds every texel's transfer and state, and its covered texels' samples (their
  // points and traced values: as much again at most) and the coverage's 24 bytes per texel.
  double texels = 0;
  if (options.texels) texels = double(options.texels->size) * options.texels->size * (8.0 * stride + 60.0);
  return 64.0 * (1 << 20) + (refine ? 420.0 : 200.0) * double(scene.triangle_count()) +
         (100.0 + 4.0 * stride) * (double(scene.vertex_count()) + added) + 600.0 * added + fit + bounce +
         matrices + texels;
}

double PhysicalMemoryBytes() { return double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE)); }

Status CheckBake(const Scene& scene, const BakeOptions& options) {
  PRT_RETURN_IF_ERROR(CheckBakeOptions(options));
  if (Status s = CheckScene(scene); !s.ok())
    return Status(s.code(), (options.source.input.empty() ? "" : options.source.input + ": ") + s.message());
  if (options.glossy && options.glossy->from_material && scene.specular.empty())
    return InvalidInput(
        (options.source.input.empty() ? "" : options.source.input + ": ") +
        "no materials with a specular to take the BRDF from (glTF's metallic-roughness, OBJ's Ks "
        "and Ns)");
  if (options.max_memory_bytes > 0) {
    const double need = EstimatedPeakBytes(scene, options);
    if (need > options.max_memory_bytes)
      return Status(StatusCode::kOutOfMemory,
                    options.source.input + ": the bake needs an estimated " +
                        std::to_string(int64_t(need / 1048576)) + " MiB, more than the " +
                        std::to_string(int64_t(options.max_memory_bytes / 1048576)) + " MiB allowed");
  }
  return Status::Ok();
}

Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress) {
  PRT_RETURN_IF_ERROR(CheckBake(scene, options));
  GraphState state;
  BakeResult result;
  result.scene = std::move(scene);
  result.initial_vertices = result.scene.vertex_count();
  result.initial_triangles = result.scene.triangle_count();
  Scene& mesh = result.scene;
  std::unique_ptr<Refinement> refinement;

  tbb::flow::graph graph;
  tbb::flow::broadcast_node<tbb::flow::continue_msg> start(graph);
  const auto node = [&](const char* stage, std::function<Status()> work) {
    return std::make_unique<Node>(
        graph, [&state, stage, work = std::move(work)](tbb::flow::continue_msg) { state.Run(stage, work); });
  };
  const auto light = node("light", [&]() -> Status {
    result.light = options.projected_light ? *options.projected_light
                                           : ProjectEnvironment(*options.environment, options.transfer.lmax);
    return {};
  });
  const auto bvh = node("bvh", [&]() -> Status {
    PRT_ASSIGN_OR_RETURN(result.surface_rays, RayScene::Build(mesh.positions, mesh.triangles));
    return {};
  });
  // The ray stages' calls: this bake's processes, its progress bar.
  const StageCall call{.distribution = options.distribution, .progress = progress};
  // Refining on the specular: refinement scores the matrices with the transfer and extends them.
  const bool refine_glossy = options.refine && options.glossy && options.glossy->refine_on_specular;
  const auto transfer = node("transfer", [&]() -> Status {
    result.context = MakeTransferContext(options.transfer, mesh, result.surface_rays.get(), options.bounces);
    // Refining on the specular, the matrices share the transfer's rays.
    result.rays_cast = refine_glossy ? ComputeTransferAndMatrices(result.context, mesh, 0, result.transfer,
                                                                  result.matrices, call)
                                     : ComputeTransfer(result.context, mesh, 0, result.transfer, call);
    return {};
  });
  // refine_on_total: the input mesh's own bounces, refinement's gather source (over a copy of the
  // input mesh, which refinement changes, and its BVH).
  Scene input_mesh;
  Transfer input_through;
  const auto input_bounce = node("input_bounce", [&]() -> Status {
    input_mesh = mesh;
    PRT_ASSIGN_OR_RETURN(BounceStats s, AddBounces(result.context, *result.surface_rays, input_mesh,
                                                   options.bounces, result.transfer, call, &input_through));
    for (size_t r : s.rays) result.rays_cast += r;
    return {};
  });
  // After refinement on the total: the final mesh's direct transfer, for the bounce node.
  const auto direct = node("direct", [&]() -> Status {
    result.transfer = Transfer{};
    result.rays_cast += ComputeTransfer(result.context, mesh, 0, result.transfer, call);
    input_mesh = Scene{};
    input_through = Transfer{};
    return {};
  });
  const auto connectivity = node("connectivity", [&]() -> Status {
    refinement = std::make_unique<Refinement>(*options.refine, mesh);
    return {};
  });
  const auto refine = node("refine", [&]() -> Status {
    const GatherSource input_source{&input_mesh, result.surface_rays.get(), &input_through};
    std::optional<GlossyRefinement> glossy;
    if (refine_glossy) {
      const Brdf& brdf = options.glossy->brdf;
      glossy =
          GlossyRefinement{.model = options.glossy->from_material ? ModelOf(*mesh.specular_brdf) : brdf.model,
                           .f0 = options.glossy->f0,
                           .parameter = brdf.model == BrdfModel::kPhong ? brdf.exponent : brdf.roughness,
                           .matrices = &result.matrices};
    }
    result.refine =
        refinement->Run(result.context, result.transfer, call,
                        options.refine_on_total ? &input_source : nullptr, glossy ? &*glossy : nullptr);
    result.rays_cast += result.refine.rays_cast;
    state.AddSeconds("scoring", result.refine.seconds_scoring);
    state.AddSeconds("splitting", result.refine.seconds_splitting);
    state.AddSeconds("queue", result.refine.seconds_queue);
    state.AddSeconds("refine_transfer", result.refine.seconds_transfer);
    return {};
  });
  // Freeing the refinement's state (edge table, midpoint samples, queue: hundreds of MiB on large
  // scenes) is serial work of its own, done beside compression.
  const auto release = node("release", [&]() -> Status {
    refinement.reset();
    return {};
  });
  const auto final_bvh = node("final_bvh", [&]() -> Status {
    PRT_ASSIGN_OR_RETURN(result.final_rays_, RayScene::Build(mesh.positions, mesh.triangles));
    return {};
  });
  const auto fit = node("fit", [&]() -> Status {
    MidpointSamples reuse;
    // Refinement's midpoint samples hold the total transfer when it refined on it.
    if (refinement && !options.refine_on_total)
      reuse = [&](uint32_t a, uint32_t b) { return refinement->MidpointSample(a, b); };
    // Refinement's state goes as soon as the fit has copied the midpoints it reuses, before the
    // fit's system takes its memory (the release node then has nothing left to free).
    result.least_squares = FitVertexValues(result.context, mesh, result.transfer, options.least_squares,
                                           reuse, call, result.rays_cast, [&] { refinement.reset(); });
    state.AddSeconds("fit_tracing", result.least_squares.seconds_tracing);
    state.AddSeconds("fit_solving", result.least_squares.seconds_solving);
    return {};
  });
  // Without bounces, traces against the input surface's BVH (refinement does not move the
  // surface), so it does not wait for final_bvh. With bounces it measures the total: each point
  // gathers its last reflection from `final_through` (bounce.h) over the final mesh.
  Transfer final_through;
  const auto measure = node("measure", [&]() -> Status {
    const GatherSource source{&mesh, options.refine ? result.final_rays_.get() : result.surface_rays.get(),
                              &final_through};
    // A texel bake shows its lightmap, which is measured instead of the vertices.
    const Lightmap* lightmap = result.lightmap ? &*result.lightmap : nullptr;
    if (options.measure_rays) {
      // Another rotation of the lattice: its errors are independent of the vertices'.
      TransferOptions truth = options.transfer;
      truth.rays = options.measure_rays;
      truth.seed = options.transfer.seed ^ 0x5eed5eed5eed5eedull;
      const TransferContext independent =
          MakeTransferContext(truth, mesh, result.surface_rays.get(), options.bounces);
      result.error = MeasureError(independent, mesh, result.transfer, result.light, options.measure_samples,
                                  call, options.bounces ? &source : nullptr, lightmap);
      result.error.error_rms = std::sqrt(std::max(0.0, result.error.transfer_rms * result.error.transfer_rms -
                                                           result.error.noise_rms * result.error.noise_rms));
    } else {
      result.error =
          MeasureError(result.context, mesh, result.transfer, result.light, options.measure_samples, call,
                       options.bounces ? &source : nullptr, lightmap);
    }
    if (!options.glossy) final_through = Transfer{};  // else the glossy measurement's too
    return {};
  });
  const auto bounce = node("bounce", [&]() -> Status {
    const RayScene& rays = options.refine ? *result.final_rays_ : *result.surface_rays;
    PRT_ASSIGN_OR_RETURN(result.bounce,
                         AddBounces(result.context, rays, mesh, options.bounces, result.transfer, call,
                                    options.measure_samples || options.texels ? &final_through : nullptr));
    return {};
  });
  // The lightmap, traced with the vertices' context (with bounces, each texel gathering its last
  // reflection from final_through as a vertex does); then the mesh is split along the atlas's chart
  // seams, and with it the transfer and final_through, for the measurement and the file.
  const auto texels = node("texels", [&]() -> Status {
    const TexelOptions& x = *options.texels;
    const std::vector<float> input = x.input_coordinates ? CornerCoordinates(mesh) : std::vector<float>{};
    Result<LightmapAtlas> atlas = Internal("no atlas");
    if (!input.empty()) {
      atlas = CheckInputLightmap(mesh, input, x.size);
      if (!atlas.ok())
        result.warnings.push_back("the input's lightmap coordinates are not used (" +
                                  atlas.status().message() + "); the bake makes its own atlas");
    }
    if (!atlas.ok()) {
      const Stopwatch clock;
      atlas = MakeAtlas(mesh, x.size);
      state.AddSeconds("atlas", clock.Seconds());
    }
    if (!atlas.ok()) return atlas.status();
    const GatherSource source{&mesh, result.surface_rays.get(), &final_through};
    result.lightmap = BakeTexels(result.context, mesh, atlas.value(), call,
                                 options.bounces ? &source : nullptr, result.texels, x.sampling);
    std::vector<uint32_t> split_from;
    mesh = SplitAlongCharts(mesh, atlas.value(), split_from);
    result.transfer = PickRows(result.transfer, split_from);
    if (options.measure_samples && options.bounces)
      final_through = PickRows(final_through, split_from);
    else
      final_through = Transfer{};
    return {};
  });
  // The file's STAT records the measurement, so compression follows it.
  // Occluders are traced against to the end (bounces, the measurement) and then left out of what
  // the bake gives: the file, its description and BakeResult hold the rest alone.
  bool stripped = false;
  std::optional<StreamedMatrices> streamed;  // a large glossy bake's matrices, as their CPCA
  const auto strip = [&] {
    if (stripped || !mesh.has_occluders()) return;
    Transfer visible;
    std::vector<uint32_t> kept;
    mesh = WithoutOccluders(mesh, result.transfer, visible, &kept);
    result.transfer = std::move(visible);
    // What was traced before the strip: the kept vertices' rows.
    if (!result.matrices.empty())
      result.matrices = PickRows(result.matrices, result.matrix_form.floats(), kept);
    if (streamed) {
      streamed->cpca.cluster = PickRows(streamed->cpca.cluster, 1, kept);
      streamed->cpca.weights = PickRows(streamed->cpca.weights, size_t(streamed->cpca.basis), kept);
    }
    stripped = true;
  };
  // Once the mesh is final and stripped: its matrices, traced against the surface that holds them
  // (context.rays), and their compression, which the file stores.
  // With bounces, the light bounced onto each vertex is gathered from the whole final mesh and its
  // total transfer before the occluders go (they reflect light too), and measured there.
  const auto glossy = node("glossy", [&]() -> Status {
    const GlossyOptions& g = *options.glossy;
    result.matrix_form = {options.transfer.lmax, false, result.context.channels};
    const auto trace_matrices = [&] {
      const Stopwatch clock;
      const StageCall matrix_call{
          .distribution = options.distribution, .progress = progress, .label = "matrices"};
      result.matrix_rays = ComputeMatrices(result.context, mesh, 0, result.matrices, matrix_call);
      state.AddSeconds("matrices", clock.Seconds());
    };
    FileBrdf file_brdf = g.brdf.model == BrdfModel::kPhong ? FileBrdf::kPhong : FileBrdf::kGgx;
    float parameter_scale = g.brdf.model == BrdfModel::kPhong ? g.brdf.exponent : g.brdf.roughness;
    if (g.from_material) {
      // The input's own: GGX's roughness at most 1, Phong's exponents scaled by the largest.
      file_brdf = *mesh.specular_brdf;
      parameter_scale = 1;
      if (file_brdf == FileBrdf::kPhong)
        for (size_t v = 0; v < mesh.vertex_count(); ++v)
          parameter_scale = std::max(parameter_scale, mesh.specular[4 * v + 3]);
    }
    const auto specular_of = [&] {
      if (g.from_material) return mesh.specular;
      std::vector<float> specular(4 * mesh.vertex_count());
      for (size_t v = 0; v < mesh.vertex_count(); ++v) {
        std::copy(g.f0.begin(), g.f0.end(), &specular[4 * v]);
        specular[4 * v + 3] = parameter_scale;
      }
      return specular;
    };
    // Large: the matrices streamed into their CPCA, which the measurement then reads them from. Not
    // when refinement scored the specular and holds them already, unless bounces would make them
    // per channel (5.6 times the floats in RGB): then they are traced again as they stream.
    const bool stream = mesh.vertex_count() > g.stream_above && (!refine_glossy || options.bounces);
    const auto stream_matrices = [&](const GatherSource* bounced) {
      result.matrices = {};
      const Stopwatch clock;
      streamed =
          StreamMatrices(result.context, mesh, bounced, g.cpca_error,
                         {.distribution = options.distribution, .progress = progress, .label = "matrices"});
      result.matrix_rays = streamed->rays;
      result.bounced_light_rays = streamed->bounced_rays;
      if (bounced) result.matrix_form = BouncedForm(result.context);
      state.AddSeconds("matrices", clock.Seconds());
    };
    const auto matrix_of = [&](uint32_t v, float* out) {
      if (streamed) return streamed->cpca.Reconstruct(v, out);
      const size_t floats = result.matrix_form.floats();
      std::copy_n(&result.matrices[v * floats], floats, out);
    };
    const auto measure_glossy = [&](const BouncedTruth* bounced) {
      if (!options.measure_samples) return;
      const Stopwatch clock;
      result.glossy_error =
          MeasureGlossyError(result.context, mesh, result.transfer, result.matrix_form, matrix_of,
                             specular_of(), ModelOf(file_brdf), result.light, options.measure_samples,
                             {.distribution = options.distribution, .progress = progress}, bounced);
      state.AddSeconds("measure_glossy", clock.Seconds());
    };
    if (options.bounces) {
      const RayScene& surface = options.refine ? *result.final_rays_ : *result.surface_rays;
      const GatherSource total{&mesh, &surface, &result.transfer};
      if (stream) {
        stream_matrices(&total);
      } else {
        if (!refine_glossy) trace_matrices();
        const Stopwatch clock;
        const StageCall bounced_call{
            .distribution = options.distribution, .progress = progress, .label = "bounced light"};
        result.bounced_light_rays = AddBouncedLight(result.context, total, result.matrices, bounced_call);
        result.matrix_form = BouncedForm(result.context);
        state.AddSeconds("bounced_light", clock.Seconds());
      }
      const BouncedTruth truth{{&mesh, &surface, &final_through}, total};
      measure_glossy(&truth);
      final_through = Transfer{};
      strip();
    } else {
      strip();
      if (stream)
        stream_matrices(nullptr);
      else if (!refine_glossy)
        trace_matrices();
      measure_glossy(nullptr);
    }
    const Stopwatch cpca_clock;
    Cpca cpca;
    if (streamed) {
      cpca = std::move(streamed->cpca);
      result.cpca_error = streamed->relative_error;
      streamed.reset();
    } else {
      cpca = ChooseCpca(result.matrices, result.matrix_form.floats(), g.cpca_error);
      result.cpca_error = MeasureCpca(cpca, result.matrices).relative();
    }
    result.glossy = GlossyFileDataFor(cpca, file_brdf, parameter_scale, specular_of());
    result.glossy->table.per_channel = result.matrix_form.per_channel;
    state.AddSeconds("cpca", cpca_clock.Seconds());
    return {};
  });
  const auto compress = node("compress", [&]() -> Status {
    strip();
    PRT_ASSIGN_OR_RETURN(result.written, WriteBake(options, result, options.compress, options.output,
                                                   progress, options.distribution));
    return {};
  });

  tbb::flow::make_edge(start, *bvh);
  tbb::flow::make_edge(*bvh, *transfer);
  Node* last = transfer.get();  // the node after which the mesh and transfer are final
  if (options.refine) {
    tbb::flow::make_edge(start, *connectivity);
    if (options.refine_on_total) {
      tbb::flow::make_edge(*transfer, *input_bounce);
      tbb::flow::make_edge(*input_bounce, *refine);
    } else {
      tbb::flow::make_edge(*transfer, *refine);
    }
    tbb::flow::make_edge(*connectivity, *refine);
    last = refine.get();
    if (options.final_rays || options.bounces) tbb::flow::make_edge(*refine, *final_bvh);
    if (options.refine_on_total) {
      tbb::flow::make_edge(*refine, *direct);
      last = direct.get();
    }
  }
  if (options.vertex_values == VertexValues::kLeastSquares) {
    tbb::flow::make_edge(*last, *fit);
    last = fit.get();
  }
  if (options.refine) tbb::flow::make_edge(*last, *release);
  if (options.has_light()) tbb::flow::make_edge(start, *light);
  if (options.bounces) {
    tbb::flow::make_edge(*last, *bounce);
    if (options.refine) tbb::flow::make_edge(*final_bvh, *bounce);
    last = bounce.get();
  }
  if (options.texels) {
    tbb::flow::make_edge(*last, *texels);
    last = texels.get();
  }
  if (options.measure_samples) {
    tbb::flow::make_edge(*last, *measure);
    tbb::flow::make_edge(*light, *measure);
    last = measure.get();
  }
  // Strips the occluders (the glossy node, else compress), so nothing may still be reading the mesh.
  const auto after_last = [&](Node& stripping) {
    tbb::flow::make_edge(*last, stripping);
    if (options.refine && (options.final_rays || options.bounces) && mesh.has_occluders())
      tbb::flow::make_edge(*final_bvh, stripping);
    if (options.refine && mesh.has_occluders()) tbb::flow::make_edge(*release, stripping);
  };
  if (options.glossy) {
    after_last(*glossy);
    last = glossy.get();
  }
  // Distributed, every process encodes its share of the clusters; the one with the file writes.
  if (options.output || (options.distribution && options.distribution->size() > 1)) {
    if (options.glossy)
      tbb::flow::make_edge(*glossy, *compress);
    else
      after_last(*compress);
    if (options.has_light()) tbb::flow::make_edge(*light, *compress);  // LGHT holds its projection
  }
  start.try_put(tbb::flow::continue_msg());
  graph.wait_for_all();

  result.wall_seconds = state.Seconds();
  PRT_RETURN_IF_ERROR(state.failure());
  const bool had_occluders = stripped || mesh.has_occluders();
  strip();  // unless the compress node did
  if (options.final_rays && had_occluders) {
    // Renders see what the file holds: a BVH over the mesh without its occluders.
    PRT_ASSIGN_OR_RETURN(result.final_rays_, RayScene::Build(mesh.positions, mesh.triangles));
    result.rays = result.final_rays_.get();
  } else if (options.final_rays) {
    result.rays = options.refine ? result.final_rays_.get() : result.surface_rays.get();
  }
  result.timeline = std::move(state).timeline();
  result.seconds = std::move(state).seconds();
  return result;
}

}  // namespace prt

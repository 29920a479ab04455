// The bake's options and result: what a caller asks of RunBake (bake.h) and what it gets back,
// and what describe.h turns into META, STAT and the stats JSON.
#pragma once

#include <array>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/compress/compress.h"
#include "pipeline/core/distribution.h"
#include "pipeline/core/environment.h"
#include "pipeline/core/progress.h"
#include "pipeline/fit/least_squares.h"
#include "pipeline/glossy.h"
#include "pipeline/measure.h"
#include "pipeline/refine/refine.h"
#include "pipeline/texel/texels.h"
#include "pipeline/transfer/bounce.h"
#include "pipeline/transfer/raycast.h"
#include "pipeline/transfer/transfer.h"
#include "prts/glossy.h"

namespace prt {

// The specular part of a glossy bake: one BRDF and specular colour for every surface.
struct GlossyOptions {
  Brdf brdf{BrdfModel::kGgx, 1, 0.5f};              // Phong or GGX
  std::array<float, 3> f0 = {0.04f, 0.04f, 0.04f};  // Schlick's F0 for GGX; Phong's specular colour
  // Take the BRDF and every vertex's specular from the scene (Scene::specular, the input's materials)
  // instead of `brdf` and `f0`.
  bool from_material = false;
  // The CPCA is the cheapest whose RMS matrix error is at most this share of the matrices' RMS.
  double cpca_error = 0.02;
  // Refinement scores the exit radiance, diffuse and specular (refine.h's GlossyRefinement); false:
  // the diffuse transfer alone, as a diffuse bake refines, and the matrices are traced afterwards.
  bool refine_on_specular = true;
  // Above this many final vertices the matrices are streamed into their CPCA (pipeline/glossy.h)
  // rather than held whole; not when refinement scored the specular, which holds them anyway,
  // unless bounces make them per channel.
  size_t stream_above = kStreamMatricesAbove;
};

// A texel bake's lightmap: the transfer in an N x N map's texels (texel/texels.h) beside the
// vertices' own.
struct TexelOptions {
  uint32_t size = 1024;  // N, kMinLightmapSize to kMaxLightmapSize
  // Take the scene's own lightmap_uv when CheckInputLightmap accepts them; else (or when they are
  // refused, which BakeResult::warnings says) make an atlas.
  bool input_coordinates = true;
  TexelSampling sampling;  // every covered texel traced, or adaptively
};

// Where a bake comes from and goes to, as the user named them: recorded in META's provenance and
// in the stats.
struct BakeSource {
  std::string input;              // the mesh
  std::string env;                // the environment
  std::string env_centre;         // where a map's image centre looks (+x, -z); empty for built-ins
  std::string output;             // the .prts file
  size_t degenerate_dropped = 0;  // triangles the loader dropped
  // A ground plane the tool put under the input (prtbake --ground, --ground-occluder), as io's
  // GroundPlane describes it: recorded in the provenance, so that a reference render can put an
  // occluding one back under the file's mesh.
  struct Ground {
    bool occluder = false;
    float scale = 3;
    int cells = 10;
    std::array<float, 3> albedo = {0.8f, 0.8f, 0.8f};
  };
  std::optional<Ground> ground;
  std::vector<std::string> warnings;  // what the loader ignored in the input
};

struct BakeOptions {
  TransferOptions transfer;
  std::optional<RefineOptions> refine;  // empty: keep the input mesh
  // How the final mesh's vertex values are chosen; least squares adds the fit node.
  VertexValues vertex_values = VertexValues::kLeastSquares;
  // The fit's rays at most a tenth of the rest of the bake's: on the frontier of error against CPU
  // (docs/BENCHMARKS.md, "The fit's ray share"); tracing every sample costs 0.9x to 3x the bake.
  LeastSquaresOptions least_squares = {.ray_share = 0.1};
  // Interreflection passes added to the shadowed transfer of the final mesh (bounce.h); 0: none.
  // Measurement follows the bounce node and measures the total.
  int bounces = 0;
  // With bounces and refinement: refine on the total transfer rather than the direct one. The
  // input mesh's bounces are traced first and every new vertex and midpoint sample adds a gather
  // from them (twice the rays); the final mesh's direct transfer is then traced again and bounced
  // as without it. Off (the default), refinement sees the direct transfer (docs/METHOD.md section 8).
  bool refine_on_total = false;
  // The light, projected onto SH up to transfer.lmax by the light node (BakeResult::light).
  // Empty: no light node, unless `projected_light` is given.
  std::optional<Environment> environment;
  // The environment's projection when the caller already has it (a batch projects its one
  // environment once): the light node takes it as is. Its lmax must be transfer.lmax.
  std::optional<ShLight> projected_light;
  bool has_light() const { return environment || projected_light; }
  // Interpolation error against ray-traced truth at this many points after refinement
  // (BakeResult::error); 0: no measure node. Its radiance error needs `environment`.
  size_t measure_samples = 0;
  // The truth's rays per point. 0: the bake's own direction set, so the measurement sees the
  // interpolation error alone. Else an independent set of this many rays (another rotation), so it
  // sees the error against the converged transfer as well (ErrorStats::error_rms).
  int measure_rays = 0;
  // A glossy bake: trace every final vertex's transfer matrix (transfer/matrix.h) into
  // BakeResult::matrices once the mesh and its transfer are final (grey, packed, over the same
  // directions and origins), compress them by clustered PCA and write them with the BRDF (GLOS).
  std::optional<GlossyOptions> glossy;
  // A texel bake: once the vertices' transfer (and bounces) are final, the lightmap's texels are
  // traced with the same rays, and the mesh's vertices split along the atlas's chart seams. Not
  // with refinement (a lightmap keeps the input's triangles) or a glossy bake.
  std::optional<TexelOptions> texels;
  CompressOptions compress;
  // The compress node writes the .prts file here (seekable, e.g. an AtomicFile's); null: no
  // compress node (distributed: this process encodes its share and another one writes).
  std::FILE* output = nullptr;
  // Build `BakeResult::rays` over the final mesh (renders need its triangles). Off saves a BVH
  // build after refinement; the input surface's structure (`context.rays`) is always kept.
  bool final_rays = true;
  // Refuse, before any work, a bake whose EstimatedPeakBytes exceeds this; 0: no limit.
  double max_memory_bytes = 0;
  // Set: the ray stages are spread over the processes of a distributed bake, each of which runs
  // this same bake (core/distribution.h); the result is the same on every process and the same
  // as without. Null: this process traces everything.
  Distribution* distribution = nullptr;
  BakeSource source;
};

// Options with `rays` rays per vertex and, when `budget` is not 0, refinement to `budget`
// triangles at the default limits; everything else at its default.
BakeOptions DefaultBakeOptions(int rays, size_t budget = 0);

// One node's run, in seconds since the bake began.
struct StageSpan {
  std::string stage;
  double start = 0, end = 0;
};

struct BakeResult {
  Scene scene;  // the final mesh, without its occluders (Scene::object_occluder)
  Transfer transfer;
  ShLight light;  // with BakeOptions::environment
  // Over the input mesh. Refinement does not move the surface (new vertices lie on their
  // parents), so this answers every transfer query on the final mesh too.
  std::unique_ptr<RayScene> surface_rays;
  // Over the final mesh when `final_rays` (the same object as surface_rays when nothing was
  // refined), else null.
  const RayScene* rays = nullptr;
  TransferContext context;  // what traced the transfer (direction set, offset; surface_rays)
  size_t rays_cast = 0;     // initial transfer plus refinement (new vertices, midpoint samples)
  size_t initial_vertices = 0, initial_triangles = 0;
  // With BakeOptions::glossy: matrix_form.floats() per vertex of `scene` (packed symmetric, or per
  // channel with bounces; empty when they were streamed, GlossyOptions::stream_above), and their rays
  // (the bounced light's apart); what the file holds of them (the CPCA and every vertex's specular),
  // and the CPCA's relative error.
  std::vector<float> matrices;
  MatrixForm matrix_form;
  size_t matrix_rays = 0, bounced_light_rays = 0;
  std::optional<GlossyFileData> glossy;
  double cpca_error = 0;
  // With BakeOptions::texels: the lightmap, what made it, and why the input's coordinates were not
  // taken when they were not.
  std::optional<Lightmap> lightmap;
  TexelStats texels;
  std::vector<std::string> warnings;
  RefineStats refine;
  LeastSquaresStats least_squares;        // with VertexValues::kLeastSquares
  BounceStats bounce;                     // with BakeOptions::bounces
  ErrorStats error;                       // with BakeOptions::measure_samples
  GlossyErrorStats glossy_error;          // with measure_samples and glossy
  CompressStats written;                  // with BakeOptions::output
  std::map<std::string, double> seconds;  // per node (inside refine and compress: their parts)
  std::vector<StageSpan> timeline;        // every node of the graph, by start time
  double wall_seconds = 0;                // the whole graph

  // Seconds spent tracing rays_cast: the initial transfer and refinement's share.
  double TracingSeconds() const;

 private:
  friend Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress);
  std::unique_ptr<RayScene> final_rays_;
};

}  // namespace prt

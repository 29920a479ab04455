// A glossy scene beside its reference (docs/figures/glossy_*.png, docs/METHOD.md "Glossy transfer"):
// bakes a scene's diffuse transfer (refined as asked) and its transfer matrices, then renders what a
// runtime shows (transferred radiance interpolated, the BRDF per pixel), the matrix traced per pixel,
// and the truth (the lobe integrated per pixel with its own rays, no SH band limit on visibility or
// BRDF) from two views, and prints their errors as JSON.
//
//   build/bin/glossy_scene builtin:box-on-plane --brdf ggx:0.3 --budget 3000 -o docs/figures/glossy_box.png
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "io/image_io.h"
#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/compress/cpca.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/transfer/matrix.h"
#include "tools/view/glossy.h"

namespace {

using namespace prt;

// The automatic camera turned about the target by `yaw` degrees.
Camera Orbit(const Camera& camera, double yaw) {
  const Mat3 turn = RotationYawPitch(yaw, 0);
  Camera out = camera;
  std::array<double, 3> offset;
  for (int a = 0; a < 3; ++a) offset[size_t(a)] = camera.eye[size_t(a)] - camera.target[size_t(a)];
  const std::array<double, 3> turned = prt::Apply(turn, offset);
  for (int a = 0; a < 3; ++a) out.eye[size_t(a)] = camera.target[size_t(a)] + float(turned[size_t(a)]);
  return out;
}

Canvas ToCanvas(const Image& image, float exposure) {
  Canvas c(image.width, image.height);
  c.rgb = ToneMap(image, exposure);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("A glossy bake from two views beside its per-pixel reference; prints the error as JSON");
  std::string input = "builtin:box-on-plane", brdf_spec = "ggx:0.3", env_spec = "sky", output;
  int rays = 512, width = 320, height = 240, lobe_samples = 2048, lmax = 3;
  size_t budget = 0;
  bool uniform = false;
  float f0 = 0.5f, yaw = 60;
  app.add_option("input", input, "mesh or builtin:NAME");
  app.add_option("--brdf", brdf_spec, "lambert | phong:N | ggx:ROUGHNESS");
  app.add_option("--f0", f0, "the specular colour (grey): GGX's Fresnel at normal incidence, Phong's scale");
  app.add_option("--env", env_spec, "sky, constant:V or an .exr map");
  app.add_option("--lmax", lmax, "SH bands of the light and the matrices")->check(CLI::Range(0, kMaxLmax));
  app.add_option("--rays", rays, "rays per vertex above the horizon");
  app.add_option("--budget", budget, "refine the diffuse transfer to this many triangles (0: the input)");
  app.add_flag("--uniform", uniform,
               "refine uniformly (by area) to the budget instead of where the transfer changes");
  app.add_option("--size", width, "picture width (height 3/4 of it)");
  app.add_option("--yaw", yaw, "the second view's turn about the target, degrees");
  app.add_option("--lobe-samples", lobe_samples, "the truth's directions per pixel, drawn from the lobe");
  std::vector<int> cpca_basis, cpca_clusters;
  app.add_option("--cpca-basis", cpca_basis, "with --cpca-clusters: compress the matrices with each K ...")
      ->delimiter(',');
  app.add_option("--cpca-clusters", cpca_clusters, "... and each cluster count, and report each one's error")
      ->delimiter(',');
  app.add_option("-o,--output", output, "figure PNG")->required();
  CLI11_PARSE(app, argc, argv);
  height = width * 3 / 4;
  Result<Brdf> brdf = ParseBrdf(brdf_spec);
  Result<Scene> scene = LoadScene(input);
  Result<Environment> env = LoadEnvironment(env_spec);
  for (const Status& s : {brdf.status(), scene.status(), env.status()})
    if (!s.ok()) {
      std::fprintf(stderr, "glossy_scene: %s\n", s.message().c_str());
      return 2;
    }
  BakeOptions options = DefaultBakeOptions(rays, budget);
  options.environment = env.value();
  options.transfer.lmax = lmax;
  if (options.refine) options.refine->uniform = uniform;
  Result<BakeResult> bake = RunBake(std::move(scene).value(), options);
  if (!bake.ok()) {
    std::fprintf(stderr, "glossy_scene: %s\n", bake.status().message().c_str());
    return 1;
  }
  Stopwatch clock;
  std::vector<float> matrices;
  const size_t matrix_rays = ComputeMatrices(bake->context, bake->scene, 0, matrices);
  const MatrixForm form{.lmax = lmax};
  const double matrix_seconds = clock.Seconds();
  const GlossySurface surface{brdf.value(), {f0, f0, f0}, {}};
  const ViewLight light = MakeViewLight(env.value(), options.transfer.lmax, 0, 0);
  const float exposure = SurfaceExposure(bake->scene, VertexRadiance(bake->transfer, light.light));
  nlohmann::json report = {{"input", input},
                           {"brdf", brdf_spec},
                           {"f0", f0},
                           {"rays", rays},
                           {"lmax", lmax},
                           {"uniform", uniform},
                           {"triangles", bake->scene.triangle_count()},
                           {"vertices", bake->scene.vertex_count()},
                           {"matrix_rays", matrix_rays},
                           {"matrix_seconds", matrix_seconds},
                           {"bake_seconds", bake->wall_seconds}};
  std::vector<Canvas> rows;
  const Camera base = AutoCamera(bake->scene, 40, float(width) / float(height));
  for (const double turn : {0.0, double(yaw)}) {
    RenderOptions r;
    r.width = width;
    r.height = height;
    r.camera = Orbit(base, turn);
    const Image shown =
        RenderGlossyInterpolated(bake->scene, bake->transfer, matrices, form, *bake->rays, light, surface, r);
    const Image reference = RenderGlossyReference(bake->scene, bake->context, *bake->rays, light, surface, r);
    const Image truth =
        RenderGlossyTruth(bake->scene, bake->context, *bake->rays, light, surface, lobe_samples, r);
    const ErrorSummary against_reference = CompareToReference(shown, reference),
                       against_truth = CompareToReference(shown, truth),
                       representation = CompareToReference(reference, truth);
    report["views"].push_back({{"yaw", turn},
                               {"interpolated_vs_reference_rmse", against_reference.rmse},
                               {"interpolated_vs_truth_rmse", against_truth.rmse},
                               {"reference_vs_truth_rmse", representation.rmse}});
    rows.push_back(
        SideBySide({WithCaption(ToCanvas(shown, exposure),
                                {"RUNTIME (INTERPOLATED)", "VS TRUTH " + Percent(against_truth.rmse)}),
                    WithCaption(ToCanvas(reference, exposure),
                                {"MATRIX PER PIXEL", "VS TRUTH " + Percent(representation.rmse)}),
                    WithCaption(ToCanvas(truth, exposure), {"TRUTH", brdf_spec})}));
  }
  // Clustered PCA of the matrices: each setting's matrix error, the first view's picture against the
  // truth, and what a vertex costs stored with 16-bit weights and cluster ids (and the clusters'
  // float means and bases shared out), against 16-bit raw matrices.
  if (!cpca_basis.empty() && !cpca_clusters.empty()) {
    RenderOptions r;
    r.width = width;
    r.height = height;
    r.camera = base;
    const Image truth =
        RenderGlossyTruth(bake->scene, bake->context, *bake->rays, light, surface, lobe_samples, r);
    const size_t d = MatrixStride(bake->context), n = bake->scene.vertex_count();
    report["raw_bytes_per_vertex"] = 2 * d;
    for (const int clusters : cpca_clusters)
      for (const int k : cpca_basis) {
        Stopwatch timer;
        const Cpca cpca = CompressCpca(matrices, d, {.clusters = clusters, .basis = k});
        const double seconds = timer.Seconds();
        std::vector<float> decoded(matrices.size());
        for (size_t v = 0; v < n; ++v) cpca.Reconstruct(v, &decoded[v * d]);
        const Image shown = RenderGlossyInterpolated(bake->scene, bake->transfer, decoded, form, *bake->rays,
                                                     light, surface, r);
        report["cpca"].push_back({{"clusters", cpca.clusters},
                                  {"basis", cpca.basis},
                                  {"matrix_relative_rms", MeasureCpca(cpca, matrices).relative()},
                                  {"picture_vs_truth_rmse", CompareToReference(shown, truth).rmse},
                                  {"bytes_per_vertex", CpcaBytesPerVertex(cpca)},
                                  {"seconds", seconds}});
      }
  }
  const Canvas figure = Stacked(rows);
  if (const Status s = WritePng(output, figure.width, figure.height, figure.rgb); !s.ok()) {
    std::fprintf(stderr, "glossy_scene: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("%s\n", report.dump(2).c_str());
  return 0;
}

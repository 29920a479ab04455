// Views of a bake read back from a .prts file: furnace, light rotation, reference against
// interpolation, error ordering, scalar views.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <utility>

#include "io/image_io.h"
#include "io/mesh_io.h"
#include "io/prts_scene.h"
#include "pipeline/transfer/bounce.h"
#include "pipeline/transfer/matrix.h"
#include "tests/fixtures.h"
#include "tests/prts_repair.h"
#include "tools/view/glossy.h"
#include "tools/view/views.h"

namespace prt {
namespace {

struct FileBake {
  PrtsBake bake;
  std::unique_ptr<RayScene> rays;
};

// Bakes `scene`, writes it as .prts, reads it back as one mesh with its ray-casting structure.
Result<FileBake> ThroughFile(Scene scene, const BakeOptions& options) {
  PRT_ASSIGN_OR_RETURN(BakeResult bake, RunBake(std::move(scene), options));
  PRT_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, WriteBakeToMemory(options, bake, CompressOptions{}));
  PRT_ASSIGN_OR_RETURN(PrtsFile file, PrtsFile::FromMemory(std::move(bytes)));
  FileBake out;
  PRT_ASSIGN_OR_RETURN(out.bake, AssembleBake(file));
  PRT_ASSIGN_OR_RETURN(out.rays, RayScene::Build(out.bake.scene.positions, out.bake.scene.triangles));
  return out;
}

Result<FileBake> BuiltinThroughFile(const std::string& name, size_t budget, int rays, TransferMode mode,
                                    bool uniform = false) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(name));
  BakeOptions o = DefaultBakeOptions(rays, budget);
  o.transfer.mode = mode;
  if (budget) o.refine->uniform = uniform;
  return ThroughFile(std::move(scene), o);
}

// Binds `name` to the FileBake `expr` made, or fails the test with its error.
#define ASSERT_THROUGH_FILE(name, expr)                                \
  Result<FileBake> name##_result = (expr);                             \
  ASSERT_TRUE(name##_result.ok()) << name##_result.status().message(); \
  const FileBake& name = name##_result.value()

RenderOptions Small() {
  RenderOptions o;
  o.width = 96;
  o.height = 72;
  o.samples_per_axis = 1;
  return o;
}

TEST(View, FurnaceThroughTheFile) {
  // Convex, albedo 1, radiance 1 everywhere: every hit pixel shows exactly 1 (the SH light is the
  // constant term only, and t_00 of an unoccluded point with albedo 1 is 1 / l_00).
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok());
  for (float& a : sphere->albedo) a = 1.0f;
  BakeOptions o;
  o.transfer.rays = 1024;
  ASSERT_THROUGH_FILE(b, ThroughFile(std::move(sphere).value(), o));
  const ViewLight light = MakeViewLight(ConstantEnvironment(1.0f), 3, 0, 0);
  const Image image = RenderInterpolated(b.bake.scene, b.bake.transfer, *b.rays, light, Small());
  size_t hits = 0;
  for (size_t i = 0; i < image.hit.size(); ++i) {
    if (!image.hit[i]) continue;
    ++hits;
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(image.rgb[3 * i + c], 1.0f, 6e-3f);
  }
  EXPECT_GT(hits, image.hit.size() / 5);
  const Image reference = RenderReference(b.bake.scene, b.bake.info, *b.rays, light, Small());
  for (size_t i = 0; i < reference.hit.size(); ++i)
    if (reference.hit[i]) {
      ASSERT_NEAR(reference.rgb[3 * i], 1.0f, 6e-3f);
    }
}

// Every tool that reads a whole bake (render, export, compare, view) refuses what `prts verify`
// refuses: here a cluster table whose bounds the decoded positions do not reach, which only the
// cross-check of the decoded clusters against the table can see (every chunk, CRC and payload is
// sound).
TEST(View, AWholeBakeIsReadThroughTheVerifiersChecks) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  const BakeOptions o = DefaultBakeOptions(16, 400);
  Result<BakeResult> bake = RunBake(std::move(scene).value(), o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  CompressOptions c;
  c.cluster_vertices = 64;
  Result<std::vector<uint8_t>> bytes = WriteBakeToMemory(o, bake.value(), c);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  std::vector<uint8_t> b = std::move(bytes).value();
  const size_t table_entry = kHeaderSize + kChunkHeaderSize + 2 * kDirectoryEntrySize;  // CTAB
  const size_t first_low = testing::Load64(b, table_entry + 16) + kChunkHeaderSize + 4 + 12;
  float low;
  std::memcpy(&low, &b[first_low], 4);
  low -= 0.25f;
  std::memcpy(&b[first_low], &low, 4);
  testing::RepairCrcs(b);
  Result<PrtsFile> file = PrtsFile::FromMemory(b);
  ASSERT_TRUE(file.ok()) << file.status().message();
  ASSERT_TRUE(file->DecodeAll(1).ok()) << "the edit should pass every per-chunk check";
  Result<std::vector<DecodedCluster>> verified = file->DecodeVerified(1);
  ASSERT_FALSE(verified.ok());
  EXPECT_NE(verified.status().message().find("decoded bounds differ from the cluster table"),
            std::string::npos)
      << verified.status().message();
  Result<PrtsBake> assembled = AssembleBake(file.value(), 1);
  ASSERT_FALSE(assembled.ok());
  EXPECT_EQ(assembled.status().message(), verified.status().message());
}

double MaxDifference(const Image& a, const Image& b) {
  double d = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) d = std::max(d, double(std::abs(a.rgb[i] - b.rgb[i])));
  return d;
}

TEST(View, LightTurnedAFullCircleGivesTheSameImage) {
  ASSERT_THROUGH_FILE(b, BuiltinThroughFile("builtin:box-on-plane", 0, 64, TransferMode::kShadowed));
  const auto render = [&](double yaw, double pitch) {
    return RenderInterpolated(b.bake.scene, b.bake.transfer, *b.rays,
                              MakeViewLight(ProceduralSky(), 3, yaw, pitch), Small());
  };
  const Image base = render(0, 0);
  EXPECT_LT(MaxDifference(base, render(360, 0)), 1e-4);
  EXPECT_LT(MaxDifference(base, render(-360, 360)), 1e-4);
  EXPECT_GT(MaxDifference(base, render(90, 0)), 0.05) << "a quarter turn moves the sun";
}

TEST(View, UnshadowedPlaneReferenceEqualsInterpolation) {
  // A flat plane, unshadowed: the transfer is the same at every point, so interpolation is exact
  // and the traced ground truth must agree up to SH quantization.
  Scene plane;
  plane.positions = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1};
  plane.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
  plane.albedo.assign(12, 0.7f);
  plane.object_id.assign(4, 0);
  plane.triangles = {0, 2, 1, 0, 3, 2};
  plane.object_names = {"plane"};
  BakeOptions o;
  o.transfer.rays = 256;
  o.transfer.mode = TransferMode::kUnshadowed;
  ASSERT_THROUGH_FILE(b, ThroughFile(plane, o));
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 30, 10);
  RenderOptions ro = Small();
  ro.camera = Camera{{0.5f, 2.0f, 2.5f}, {0, 0, 0}, {0, 1, 0}, 50};
  const Image shown = RenderInterpolated(b.bake.scene, b.bake.transfer, *b.rays, light, ro);
  const Image reference = RenderReference(b.bake.scene, b.bake.info, *b.rays, light, ro);
  const ErrorSummary e = CompareToReference(shown, reference);
  EXPECT_GT(e.pixels, shown.hit.size() / 8);
  EXPECT_LT(e.max, 2e-3);
}

// The checker cube of tests/data/textured-boxes.glb (make_textured_boxes.py): on its +z face the
// texture coordinate is (2x + 1, 2 - 2y), the image's 4 x 4 cells repeated twice, its top-left cell
// red and the checks cream and teal. Baked keeping the textures, refined and read back from the
// file: the refined vertices keep that mapping (each new one halfway along its edge), the picture
// shows the red cell at the face's top left with a teal one right of it, and the interpolated
// picture agrees with the traced reference.
TEST(View, ATexturedBakeThroughTheFileKeepsItsImageWhereTheInputPutIt) {
  LoadOptions load;
  load.keep_textures = true;
  Result<Scene> scene = LoadScene(std::string(PRT_TEST_DATA) + "/textured-boxes.glb", load);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  ASSERT_EQ(scene->materials.size(), 2u);
  EXPECT_EQ(scene->materials[0].name, "checker");
  EXPECT_EQ(scene->materials[1].name, "orange");
  ASSERT_EQ(scene->images.size(), 1u);
  BakeOptions o = DefaultBakeOptions(64, 3000);
  ASSERT_THROUGH_FILE(b, ThroughFile(std::move(scene).value(), o));
  const Scene& s = b.bake.scene;
  ASSERT_TRUE(s.textured());
  ASSERT_EQ(s.materials.size(), 2u);
  const double slack = b.bake.info.materials.uv_step() + 4 * b.bake.info.quant.position_step();
  size_t on_face = 0;
  for (size_t v = 0; v < s.vertex_count(); ++v) {
    if (s.material[v] != 0 || s.normals[3 * v + 2] < 0.99f) continue;
    ++on_face;
    const float x = s.positions[3 * v], y = s.positions[3 * v + 1];
    ASSERT_NEAR(s.uv[2 * v], 2 * x + 1, slack) << "vertex " << v;
    ASSERT_NEAR(s.uv[2 * v + 1], 2 - 2 * y, slack) << "vertex " << v;
  }
  EXPECT_GT(on_face, 40u) << "the face was refined";

  const ViewLight light = MakeViewLight(ConstantEnvironment(1.0f), 3, 0, 0);
  RenderOptions ro = Small();
  ro.width = ro.height = 128;
  // Square on to the +z face (x, y in [-0.5, 0.5] x [0, 1], at z = 0.5) from 3 units away: it
  // fills 95 % of the picture both ways.
  ro.camera = Camera{{0, 0.5f, 3.5f}, {0, 0.5f, 0}, {0, 1, 0}, 20};
  const Image shown = RenderInterpolated(s, b.bake.transfer, *b.rays, light, ro);
  // The pixel at the centre of the face's cell (i, j) from its top left (cells an eighth wide).
  const auto cell = [&](int i, int j) {
    const double x = -0.5 + (i + 0.5) / 8, y = 1 - (j + 0.5) / 8;
    const double half = 3 * std::tan(10 * std::numbers::pi / 180);  // the face is at z = 0.5
    const int px = int((0.5 + x / (2 * half)) * ro.width),
              py = int((0.5 - (y - 0.5) / (2 * half)) * ro.height);
    const float* p = &shown.rgb[3 * (size_t(py) * size_t(ro.width) + size_t(px))];
    return std::array<float, 3>{p[0], p[1], p[2]};
  };
  const auto red = cell(0, 0), teal = cell(1, 0), cream = cell(1, 1), repeat = cell(4, 4);
  EXPECT_GT(red[0], 3 * red[1]) << "the top-left cell is red";
  EXPECT_GT(teal[2], 3 * teal[0]) << "teal right of it (no mirrored or flipped lookup)";
  EXPECT_GT(cream[0], 3 * teal[0]) << "cream below that";
  EXPECT_GT(repeat[0], 3 * repeat[1]) << "the image repeats halfway across the face";

  const Image reference = RenderReference(s, b.bake.info, *b.rays, light, ro);
  const ErrorSummary e = CompareToReference(shown, reference);
  EXPECT_GT(e.pixels, shown.hit.size() / 4);
  EXPECT_LT(e.rmse, 0.03);
}

// Looking down into the integrating sphere (builtin:integrating-sphere: f = 0.1, the opening at
// the top) under a constant environment of radiance 1: the reference of a file baked with N
// bounces shows L_N = rho f sum_{j=0..N} (rho (1 - f))^j at every wall pixel, and told the file
// has none, the direct term rho f alone, both within 1 % (measured: 0.18 % and 0.37 % low; the
// direction set's noise at 256 rays, each pixel seeing the opening through a few dozen of them).
TEST(View, TheReferenceIncludesTheFilesBounces) {
  constexpr double rho = 0.5, f = 0.1;
  Result<Scene> sphere = LoadScene("builtin:integrating-sphere");
  ASSERT_TRUE(sphere.ok()) << sphere.status().message();
  std::fill(sphere->albedo.begin(), sphere->albedo.end(), float(rho));
  BakeOptions o = DefaultBakeOptions(256);
  o.transfer.lmax = 1;
  o.bounces = 2;
  ASSERT_THROUGH_FILE(b, ThroughFile(std::move(sphere).value(), o));
  ASSERT_EQ(b.bake.info.bounces, 2u);
  const ViewLight light = MakeViewLight(ConstantEnvironment(1.0f), 1, 0, 0);
  RenderOptions ro = Small();
  ro.camera = Camera{{0, 0.3f, 0}, {0, -1, 0}, {0, 0, 1}, 50};
  const auto mean = [&](const PrtsInfo& info) {
    const Image image = RenderReference(b.bake.scene, info, *b.rays, light, ro);
    double sum = 0;
    size_t hits = 0;
    for (size_t i = 0; i < image.hit.size(); ++i)
      if (image.hit[i]) sum += image.rgb[3 * i], ++hits;
    EXPECT_EQ(hits, image.hit.size()) << "every pixel sees the wall";
    return sum / double(std::max<size_t>(hits, 1));
  };
  const double q = rho * (1 - f);
  EXPECT_NEAR(mean(b.bake.info) / (rho * f * (1 + q + q * q)), 1.0, 0.01);
  PrtsInfo direct_only = b.bake.info;
  direct_only.bounces = 0;
  EXPECT_NEAR(mean(direct_only) / (rho * f), 1.0, 0.01);
}

TEST(View, CoarseBakeHasMoreErrorThanRefinedOnes) {
  ASSERT_THROUGH_FILE(coarse, BuiltinThroughFile("builtin:box-on-plane", 0, 128, TransferMode::kShadowed));
  ASSERT_THROUGH_FILE(uniform,
                      BuiltinThroughFile("builtin:box-on-plane", 3000, 128, TransferMode::kShadowed, true));
  ASSERT_THROUGH_FILE(adaptive,
                      BuiltinThroughFile("builtin:box-on-plane", 3000, 128, TransferMode::kShadowed));
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 0, 0);
  RenderOptions ro = Small();
  ro.width = 160;
  ro.height = 120;
  ro.camera = AutoCamera(coarse.bake.scene, 40, 4.0f / 3.0f);
  // One reference (the coarse file's geometry is the same surface) for all three.
  const Image reference = RenderReference(coarse.bake.scene, coarse.bake.info, *coarse.rays, light, ro);
  const auto rmse = [&](const FileBake& b) {
    return CompareToReference(RenderInterpolated(b.bake.scene, b.bake.transfer, *b.rays, light, ro),
                              reference)
        .rmse;
  };
  const double e_coarse = rmse(coarse), e_uniform = rmse(uniform), e_adaptive = rmse(adaptive);
  EXPECT_GT(e_coarse, e_uniform);
  EXPECT_GT(e_uniform, e_adaptive);
  EXPECT_GT(e_adaptive, 0.0);
}

TEST(View, HeatmapAndDensityMapsHaveTheImageSizePlusAColourBar) {
  ASSERT_THROUGH_FILE(b, BuiltinThroughFile("builtin:box-on-plane", 1000, 32, TransferMode::kShadowed));
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 0, 0);
  const RenderOptions ro = Small();
  const Image shown = RenderInterpolated(b.bake.scene, b.bake.transfer, *b.rays, light, ro);
  const Image reference = RenderReference(b.bake.scene, b.bake.info, *b.rays, light, ro);
  const Canvas heat = ErrorHeatmap(CompareToReference(shown, reference), reference, 0.1);
  EXPECT_EQ(heat.height, ro.height);
  EXPECT_GT(heat.width, ro.width);
  const std::vector<float> density = VertexDensity(b.bake.scene);
  for (size_t v = 0; v < b.bake.scene.vertex_count(); ++v) ASSERT_GT(density[3 * v], 0.0f);
  const Image d =
      RenderSurface(b.bake.scene, *b.rays, InterpolatingShader(b.bake.scene, density), nullptr, ro);
  EXPECT_EQ(DensityMap(d).height, ro.height);
}

TEST(View, DensityIsVerticesPerArea) {
  // A unit square split into two triangles: each corner's triangles cover 1/2 or 1 of area.
  Scene s;
  s.positions = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1};
  s.triangles = {0, 2, 1, 0, 3, 2};
  const std::vector<float> d = VertexDensity(s);
  EXPECT_FLOAT_EQ(d[0], 3.0f);  // vertex 0 touches both triangles: area 1
  EXPECT_FLOAT_EQ(d[3], 6.0f);  // vertex 1 touches one: area 1/2
}

// A lone convex sphere has nothing to block: its matrices are the identity, so the matrix traced per
// pixel shows exactly the BRDF applied to the light, and the truth, which integrates the lobe with its
// own samples and occlusion rays and no band limit, agrees within the GGX table's and its own
// sampling's accuracy; interpolating the (identical) matrices changes only the normals. A sphere
// under a slab would not pass: this checks the three pictures' plumbing, views and frames.
TEST(View, GlossyPicturesOfAnOpenSphereAgreeWithTheTruth) {
  BakeOptions o = DefaultBakeOptions(256);
  o.glossy = GlossyOptions{};
  auto bake = testing::LoadAndBake("builtin:sphere", o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 40, 20);
  RenderOptions ro = Small();
  for (const Brdf& brdf : {Brdf{BrdfModel::kGgx, 1, 0.5f}, Brdf{BrdfModel::kPhong, 12, 1}}) {
    const GlossySurface surface{brdf, {0.6f, 0.6f, 0.6f}, {}};
    const Image shown = RenderGlossyInterpolated(bake->scene, bake->transfer, bake->matrices,
                                                 bake->matrix_form, *bake->rays, light, surface, ro);
    const Image reference =
        RenderGlossyReference(bake->scene, bake->context, *bake->rays, light, surface, ro);
    const Image truth = RenderGlossyTruth(bake->scene, bake->context, *bake->rays, light, surface, 2048, ro);
    const ErrorSummary representation = CompareToReference(reference, truth),
                       interpolation = CompareToReference(shown, reference);
    EXPECT_GT(representation.pixels, truth.hit.size() / 8);
    EXPECT_LT(representation.rmse, brdf.model == BrdfModel::kGgx ? 0.005 : 0.012) << int(brdf.model);
    EXPECT_LT(interpolation.rmse, 0.005) << int(brdf.model);
    // The highlight is really there: the specular picture is brighter than the diffuse one.
    const Image diffuse = RenderInterpolated(bake->scene, bake->transfer, *bake->rays, light, ro);
    double specular = 0;
    for (size_t i = 0; i < truth.rgb.size(); ++i) specular += truth.rgb[i] - diffuse.rgb[i];
    EXPECT_GT(specular / double(truth.rgb.size()), 0.01) << int(brdf.model);
  }
}

// A glossy file drawn as prts render draws it (its matrices rebuilt from the CPCA, each vertex's own
// specular) agrees with the bake's uncompressed matrices within the compression's error, and with the
// truth, the lobe integrated per pixel with its own occlusion rays against the file's surface, within
// lmax 3's band limit for a rough lobe: the whole file path against an independent slow one.
TEST(View, AGlossyFileShowsWhatItsBakeShowsAndTheTruth) {
  BakeOptions o = DefaultBakeOptions(128, 1500);
  o.environment = ProceduralSky();
  o.source.env = "sky";
  GlossyOptions g;
  g.brdf = {BrdfModel::kGgx, 1, 0.7f};
  g.f0 = {0.5f, 0.5f, 0.5f};
  o.glossy = g;
  auto bake = testing::LoadAndBake("builtin:box-on-plane", o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  Result<std::vector<uint8_t>> bytes = WriteBakeToMemory(o, bake.value(), o.compress);
  ASSERT_TRUE(bytes.ok());
  Result<PrtsFile> file = PrtsFile::FromMemory(bytes.value());
  ASSERT_TRUE(file.ok());
  Result<PrtsBake> back = AssembleBake(file.value(), 2);
  ASSERT_TRUE(back.ok()) << back.status().message();
  Result<std::unique_ptr<RayScene>> built = RayScene::Build(back->scene.positions, back->scene.triangles);
  ASSERT_TRUE(built.ok());
  const RayScene& rays = *built.value();
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 30, 10);
  const RenderOptions ro = Small();
  const GlossySurface from_file = FileGlossySurface(back->info.glossy, back->specular);
  const Image shown = RenderGlossyInterpolated(back->scene, back->transfer, back->matrices, back->matrix_form,
                                               rays, light, from_file, ro);
  const Image baked = RenderGlossyInterpolated(bake->scene, bake->transfer, bake->matrices, bake->matrix_form,
                                               *bake->rays, light, GlossySurface{g.brdf, g.f0, {}}, ro);
  const std::unique_ptr<FileTracing> tracing = TracingOf(back->scene, back->info, rays);
  const Image truth = RenderGlossyTruth(back->scene, tracing->ctx, rays, light, from_file, 1024, ro);
  const ErrorSummary compressed = CompareToReference(shown, baked),
                     against_truth = CompareToReference(shown, truth);
  EXPECT_GT(compressed.pixels, shown.hit.size() / 8);
  EXPECT_LT(compressed.rmse, 0.01);
  EXPECT_LT(against_truth.rmse, 0.03);
  // Not trivially: the specular part is a visible share of the truth.
  const Image diffuse = RenderInterpolated(back->scene, back->transfer, rays, light, ro);
  EXPECT_GT(CompareToReference(diffuse, truth).rmse, 2 * against_truth.rmse);
}

// A glossy floor under a box, and the room, every surface glossy: at equal triangles, adaptive
// refinement's picture is nearer the matrix traced per pixel (the interpolation's error alone) than
// uniform subdivision's, at two views and under two maps.
TEST(View, GlossyAdaptiveBeatsUniformAgainstTheMatrixPerPixel) {
  const GlossySurface surface{{BrdfModel::kGgx, 1, 0.4f}, {0.5f, 0.5f, 0.5f}, {}};
  Result<Environment> studio = LoadEnvironment(std::string(PRT_TEST_DATA) + "/studio.exr");
  ASSERT_TRUE(studio.ok()) << studio.status().message();
  for (const char* scene : {"builtin:box-on-plane", "builtin:room"}) {
    double error[2][4];  // [uniform][map x view]
    for (int uniform = 0; uniform < 2; ++uniform) {
      BakeOptions o = DefaultBakeOptions(128, 3000);
      o.refine->uniform = uniform;
      o.glossy = GlossyOptions{.brdf = surface.brdf, .f0 = surface.f0};
      auto bake = testing::LoadAndBake(scene, o);
      ASSERT_TRUE(bake.ok()) << bake.status().message();
      RenderOptions ro = Small();
      const Camera first = bake->scene.camera ? *bake->scene.camera : AutoCamera(bake->scene);
      Camera second = first;  // the eye turned 35 degrees about the vertical through the target
      const float c = std::cos(0.61f), sn = std::sin(0.61f);
      const float dx = first.eye[0] - first.target[0], dz = first.eye[2] - first.target[2];
      second.eye[0] = first.target[0] + c * dx + sn * dz;
      second.eye[2] = first.target[2] - sn * dx + c * dz;
      int at = 0;
      for (const Environment* env :
           {static_cast<const Environment*>(nullptr), &std::as_const(studio.value())})
        for (const Camera& camera : {first, second}) {
          ro.camera = camera;
          const ViewLight light = MakeViewLight(env ? *env : ProceduralSky(), 3, 30, 10);
          const Image shown = RenderGlossyInterpolated(bake->scene, bake->transfer, bake->matrices,
                                                       bake->matrix_form, *bake->rays, light, surface, ro);
          const Image per_pixel =
              RenderGlossyReference(bake->scene, bake->context, *bake->rays, light, surface, ro);
          const ErrorSummary e = CompareToReference(shown, per_pixel);
          EXPECT_GT(e.pixels, shown.hit.size() / 8) << scene;
          error[uniform][at++] = e.rmse;
        }
    }
    // Everywhere better, and on average by a margin: the box's shadow is most of its picture, the room's
    // walls are mostly open (0.69 and 0.91 when written).
    double ratio = 0;
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT(error[0][i], error[1][i]) << scene << " map " << i / 2 << " view " << i % 2 << ": adaptive "
                                          << error[0][i] << ", uniform " << error[1][i];
      ratio += error[0][i] / error[1][i] / 4;
    }
    EXPECT_LT(ratio, std::string(scene) == "builtin:room" ? 0.95 : 0.8) << scene;
  }
}

// With bounces, a glossy surface mirrors its neighbours' diffuse light as well as the sky's: the
// room's floor and boxes reflect its coloured walls. Against the truth, which integrates the lobe
// per pixel and takes each blocked sample's light from the wall it meets (no SH projection of it),
// the file's matrices with the light bounced onto them (M + R_c) are nearer than the same bake's
// matrices without it (M), from two views; and so is the per-pixel matrix (the representation).
TEST(View, GlossyBouncedLightBringsThePictureToTheTruth) {
  const GlossySurface surface{{BrdfModel::kGgx, 1, 0.6f}, {0.9f, 0.9f, 0.9f}, {}};
  BakeOptions o = DefaultBakeOptions(128, 3000);
  o.bounces = 1;
  o.glossy = GlossyOptions{.brdf = surface.brdf, .f0 = surface.f0};
  auto bake = testing::LoadAndBake("builtin:room", o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  ASSERT_TRUE(bake->matrix_form.per_channel);
  // The truth's own interreflected transfer, traced again: through no bounce and through one.
  Transfer through, total;
  ComputeTransfer(bake->context, bake->scene, 0, total);
  ASSERT_TRUE(AddBounces(bake->context, *bake->rays, bake->scene, 1, total, {}, &through).ok());
  const BouncedTruth bounced{{&bake->scene, bake->rays, &through}, {&bake->scene, bake->rays, &total}};
  std::vector<float> direct;
  ComputeMatrices(bake->context, bake->scene, 0, direct);
  const MatrixForm symmetric{.lmax = 3, .per_channel = false, .channels = 3};
  RenderOptions ro = Small();
  const Camera first = *bake->scene.camera;
  Camera second = first;
  second.eye[0] += 0.3f * (first.target[2] - first.eye[2]);
  const ViewLight light = MakeViewLight(ProceduralSky(), 3, 30, 10);
  for (const Camera& camera : {first, second}) {
    ro.camera = camera;
    const Image with = RenderGlossyInterpolated(bake->scene, bake->transfer, bake->matrices,
                                                bake->matrix_form, *bake->rays, light, surface, ro);
    const Image without = RenderGlossyInterpolated(bake->scene, bake->transfer, direct, symmetric,
                                                   *bake->rays, light, surface, ro);
    const Image per_pixel =
        RenderGlossyReference(bake->scene, bake->context, *bake->rays, light, surface, ro, {}, &bounced);
    const Image truth =
        RenderGlossyTruth(bake->scene, bake->context, *bake->rays, light, surface, 1024, ro, {}, &bounced);
    const double e_with = CompareToReference(with, truth).rmse,
                 e_without = CompareToReference(without, truth).rmse,
                 e_per_pixel = CompareToReference(per_pixel, truth).rmse;
    // 0.027 against 0.050 and 0.058 when written.
    EXPECT_LT(e_with, 0.7 * e_without) << "with the bounced light " << e_with << ", without " << e_without;
    EXPECT_LT(e_per_pixel, e_without) << "the matrix per pixel " << e_per_pixel;
  }
}

}  // namespace
}  // namespace prt

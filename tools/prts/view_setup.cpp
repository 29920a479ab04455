#include "tools/prts/view_setup.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "io/image_io.h"
#include "tools/cli_common.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

Result<LoadedBake> LoadBake(const std::string& path, unsigned threads) {
  PRT_ASSIGN_OR_RETURN(prt::PrtsFile file, prt::PrtsFile::Open(path));
  LoadedBake out;
  PRT_ASSIGN_OR_RETURN(out.bake, prt::AssembleBake(file, threads));
  if (out.bake.scene.triangle_count() == 0) return prt::InvalidInput(path + ": the bake has no triangles");
  PRT_ASSIGN_OR_RETURN(out.rays, prt::RayScene::Build(out.bake.scene.positions, out.bake.scene.triangles));
  return out;
}

namespace {

// What to draw behind a mesh lit by the file's light: the map it names when that loads (the
// built-ins always do), else its SH evaluated on a lat-long grid (a blurred stand-in).
prt::Environment BackgroundOf(const prt::BakedLight& light) {
  const prt::LatLongCentre centre =
      light.centre == prt::LightCentre::kMinusZ ? prt::LatLongCentre::kMinusZ : prt::LatLongCentre::kPlusX;
  if (Result<prt::Environment> env = prt::LoadEnvironment(light.source, centre); env.ok())
    return std::move(env).value();
  prt::Environment env;
  env.width = 128;
  env.height = 64;
  env.rgb.resize(size_t(env.width) * size_t(env.height) * 3);
  const int count = prt::ShCoeffCount(int(light.lmax));
  std::vector<double> y(static_cast<size_t>(count));
  for (int j = 0; j < env.height; ++j) {
    const double theta = std::numbers::pi * (j + 0.5) / env.height;
    for (int i = 0; i < env.width; ++i) {
      const std::array<double, 3> d =
          prt::LatLongDirection(env.centre, (i + 0.5) / env.width, std::cos(theta), std::sin(theta));
      prt::EvalSh(int(light.lmax), d[0], d[1], d[2], y.data());
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (int k = 0; k < count; ++k) sum += light.coeffs[size_t(c * count + k)] * y[size_t(k)];
        env.rgb[(size_t(j) * size_t(env.width) + size_t(i)) * 3 + size_t(c)] = float(std::max(0.0, sum));
      }
    }
  }
  return env;
}

}  // namespace

Result<prt::ViewLight> FlagLight(const std::string& env, const std::string& env_centre,
                                 const prt::PrtsInfo& info, int lmax, double yaw, double pitch) {
  if (env == "file" && info.light) {
    const prt::BakedLight& baked = *info.light;
    // Bands the bake did not project are zero; bands it did beyond `lmax` are dropped.
    prt::ShLight sh;
    sh.lmax = lmax;
    const int count = sh.coeff_count(), have = prt::ShCoeffCount(int(baked.lmax));
    sh.coeffs.assign(size_t(3 * count), 0.0f);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < std::min(count, have); ++k)
        sh.coeffs[size_t(c * count + k)] = baked.coeffs[size_t(c * have + k)];
    return prt::MakeViewLight(BackgroundOf(baked), std::move(sh), yaw, pitch);
  }
  if (env == "file")
    std::fprintf(stderr,
                 "note: the file records no light (written before format 1.2); lit by the built-in sky\n");
  const std::string spec = env == "file" ? "sky" : env;
  PRT_ASSIGN_OR_RETURN(prt::Environment loaded, prt::LoadEnvironmentFlags(spec, env_centre));
  return prt::MakeViewLight(std::move(loaded), lmax, yaw, pitch);
}

Result<View> MakeView(const ViewArgs& a, const prt::Scene& scene, const prt::PrtsInfo& info, int lmax) {
  View v;
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
    return prt::InvalidInput("--size " + a.size + ": expected WxH, each 1 to 16384");
  v.render.width = w;
  v.render.height = h;
  v.render.wireframe = a.wireframe;
  PRT_ASSIGN_OR_RETURN(const prt::YawPitch turn, prt::ParseYawPitch("--light-rotate", a.light_rotate));
  PRT_ASSIGN_OR_RETURN(v.render.camera, prt::ParseCamera(a.camera));
  if (!v.render.camera) v.render.camera = prt::AutoCamera(scene, 40, float(w) / float(h));
  if (a.exposure != "auto") {
    std::vector<double> n;
    PRT_RETURN_IF_ERROR(prt::ParseNumbers("--exposure", a.exposure, n, 1, 1));
    if (!(n[0] > 0)) return prt::InvalidInput("--exposure must be positive");
    v.exposure = float(n[0]);
  }
  PRT_ASSIGN_OR_RETURN(v.light, FlagLight(a.env, a.env_centre, info, lmax, turn.yaw, turn.pitch));
  return v;
}

prt::Canvas Tonemapped(const prt::Image& image, float exposure) {
  prt::Canvas c(image.width, image.height);
  c.rgb = prt::ToneMap(image, exposure);
  return c;
}

bool IsExr(const std::string& path) { return std::filesystem::path(path).extension() == ".exr"; }

Status WriteCanvas(const std::string& path, const prt::Canvas& c) {
  return prt::WritePng(path, c.width, c.height, c.rgb);
}

// A scalar per pixel as a grey linear EXR.
Status WriteScalarExr(const std::string& path, int w, int h, const std::vector<float>& values) {
  std::vector<float> rgb(values.size() * 3);
  for (size_t i = 0; i < values.size(); ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = values[i];
  return prt::WriteExr(path, w, h, rgb);
}

ordered_json ErrorJson(const prt::ErrorSummary& e) {
  return {{"rmse", e.rmse}, {"max", e.max}, {"pixels", e.pixels}};
}

void AddViewOptions(CLI::App& cmd, ViewArgs& view, Shared& shared) {
  cmd.add_option("-o,--output", view.output, "the picture to write: .png (tone-mapped sRGB) or .exr (linear)")
      ->check(prt::ImageFile())
      ->required();
  cmd.add_option(
         "--env", view.env,
         "lighting: file (the light the bake was lit by) | sky | constant:V | FILE.exr (2:1 lat-long, "
         "+y up)")
      ->capture_default_str();
  cmd.add_option("--env-centre", view.env_centre, prt::kEnvCentreHelp)
      ->check(prt::OneOf({"+x", "-z"}))
      ->capture_default_str();
  cmd.add_option("--light-rotate", view.light_rotate,
                 "YAW[,PITCH] in degrees: rotates the lighting, not the mesh")
      ->capture_default_str();
  cmd.add_option("--size", view.size, "WxH in pixels")->capture_default_str();
  cmd.add_option("--camera", view.camera, "auto | EYE,TARGET,UP[,FOV] (9 or 10 numbers)")
      ->capture_default_str();
  cmd.add_option("--exposure", view.exposure,
                 "E | auto (the surface's 95th percentile of luminance to 0.7, as the web viewer)")
      ->capture_default_str();
  cmd.add_option("--samples", view.samples,
                 "samples per pixel axis (default 2; 1 where a reference is traced)");
  cmd.add_option("--error-scale", view.error_scale, "relative error at the top of the heat map's colour bar")
      ->check(prt::PositiveNumber())
      ->capture_default_str();
  cmd.add_option("--threads", shared.threads, "threads (0: all cores)");
  cmd.add_flag("--json", view.json, "print a JSON report on stdout");
  cmd.add_flag("--quiet", view.quiet, "no progress on stderr");
}

}  // namespace prt::cli

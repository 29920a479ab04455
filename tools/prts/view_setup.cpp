#include "tools/prts/view_setup.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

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

Result<View> MakeView(const ViewArgs& a, const prt::Scene& scene, int lmax) {
  View v;
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
    return prt::InvalidInput("--size " + a.size + ": expected WxH, each 1 to 16384");
  v.render.width = w;
  v.render.height = h;
  v.render.wireframe = a.wireframe;
  std::vector<double> n;
  PRT_RETURN_IF_ERROR(prt::ParseNumbers("--light-rotate", a.light_rotate, n, 1, 2));
  const double yaw = n[0], pitch = n.size() > 1 ? n[1] : 0.0;
  PRT_ASSIGN_OR_RETURN(v.render.camera, prt::ParseCamera(a.camera));
  if (!v.render.camera) v.render.camera = prt::AutoCamera(scene, 40, float(w) / float(h));
  if (a.exposure != "auto") {
    PRT_RETURN_IF_ERROR(prt::ParseNumbers("--exposure", a.exposure, n, 1, 1));
    if (!(n[0] > 0)) return prt::InvalidInput("--exposure must be positive");
    v.exposure = float(n[0]);
  }
  PRT_ASSIGN_OR_RETURN(const prt::LatLongCentre centre, prt::ParseLatLongCentre(a.env_centre));
  Result<prt::Environment> env = prt::LoadEnvironment(a.env, centre);
  if (!env.ok()) return prt::WithFlag("--env", env.status());
  v.light = prt::MakeViewLight(std::move(env).value(), lmax, yaw, pitch);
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

}  // namespace prt::cli

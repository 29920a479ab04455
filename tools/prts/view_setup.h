// What render and compare share: a .prts file back as a mesh with its BVH, the view (camera,
// size, light) from the flags, and writing pictures.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/prts_scene.h"
#include "pipeline/transfer/raycast.h"
#include "tools/prts/commands.h"  // Shared
#include "tools/view/render.h"
#include "tools/view/views.h"

namespace prt::cli {

// What render and compare share: the files, the picture, the view, the light.
struct ViewArgs {
  std::string path, path_b, output;
  std::string env = "file", env_centre = "+x", light_rotate = "0", size = "960x720", camera = "auto",
              exposure = "auto";
  std::string view = "radiance";
  bool wireframe = false, reference = false, heatmaps = false, json = false, quiet = false;
  int samples = 0;  // per axis; 0: 2 for interpolated radiance, 1 where a reference is traced
  double error_scale = 0.1;
};

// The flags of ViewArgs that render and compare both take, on `cmd`.
void AddViewOptions(CLI::App& cmd, ViewArgs& view, Shared& shared);

struct LoadedBake {
  PrtsBake bake;
  std::unique_ptr<RayScene> rays;
};

// The file's clusters welded into one mesh, and a BVH over it.
Result<LoadedBake> LoadBake(const std::string& path, unsigned threads);

// Render options and light shared by render and compare.
struct View {
  RenderOptions render;
  ViewLight light;
  std::optional<float> exposure;
};

// The light of --env `env`: "file" is the light `info` records (its LGHT chunk, as baked; files
// without one are lit by the built-in sky, said on stderr), anything else LoadEnvironment's
// spec read with `env_centre`. SH up to band `lmax`, rotated by yaw and pitch.
Result<ViewLight> FlagLight(const std::string& env, const std::string& env_centre, const PrtsInfo& info,
                            int lmax, double yaw, double pitch);

// The view the flags in `a` describe for `scene` (baked as `info` says), lit up to band `lmax`;
// fails naming the flag.
Result<View> MakeView(const ViewArgs& a, const Scene& scene, const PrtsInfo& info, int lmax);

Canvas Tonemapped(const Image& image, float exposure);
bool IsExr(const std::string& path);
Status WriteCanvas(const std::string& path, const Canvas& c);
// A scalar per pixel as a grey linear EXR.
Status WriteScalarExr(const std::string& path, int w, int h, const std::vector<float>& values);
nlohmann::ordered_json ErrorJson(const ErrorSummary& e);

}  // namespace prt::cli

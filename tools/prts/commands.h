// The prts subcommands, each in its own file; main.cpp parses the command line and calls one.
// Each returns the process's exit code (0, or the failing Status's: 2 for bad input, 1 for a bug).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace prt::cli {

// What render and compare share: the view, the light and the picture's settings.
struct ViewArgs {
  std::string env = "file", env_centre = "+x", light_rotate = "0", size = "960x720", camera = "auto",
              exposure = "auto";
  std::string view = "radiance";
  bool wireframe = false, reference = false, heatmaps = false;
  int samples = 0;  // per axis; 0: 2 for interpolated radiance, 1 where a reference is traced
  double error_scale = 0.1;
};

struct LightArgs {
  std::string env = "sky", env_centre = "+x", rotate = "0", convention = "prtbake", unity_mirror = "x";
  std::string image;  // also write the map, +x-centred and unrotated, as this linear EXR
  int image_width = 512;
  int lmax = -1;  // -1: 3 in the format's convention, 2 in an engine's
  bool json = false;
};

int Info(const std::string& path, bool json);
int Light(const LightArgs& args);
// Verifies each file; with several, --json prints an array of the per-file objects. Exit code: 0
// when every file is valid, else the first failure's.
int Verify(const std::vector<std::string>& paths, bool json, unsigned threads);
int Extract(const std::string& path, uint32_t cluster, const std::string& output);
struct ExportArgs {
  std::string env = "file", env_centre = "+x", light_rotate = "0";
  double exposure = 1;
  bool quantize = false;  // .glb: KHR_mesh_quantization
};
int Export(const std::string& path, const std::string& output, const ExportArgs& args, unsigned threads);
// prts view: the web viewer's server (tools/viewer/server/serve.js, run by Node.js) on FILE.
struct ServeArgs {
  int port = 8750;
  std::string host = "127.0.0.1";
  double throttle = 0;            // bytes per second for the .prts, 0: unthrottled
  std::vector<std::string> envs;  // NAME=SPEC, more lights to choose from
};
int Serve(const std::string& path, const ServeArgs& args);
int Render(const std::string& path, const std::string& output, const ViewArgs& a, bool json, bool quiet,
           unsigned threads);
int Compare(const std::string& path_a, const std::string& path_b, const std::string& output,
            const ViewArgs& a, bool json, bool quiet, unsigned threads);

}  // namespace prt::cli

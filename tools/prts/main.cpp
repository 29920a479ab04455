// prts: inspects, validates, converts and renders .prts files; one file per subcommand beside
// this one (info, verify, extract, export, render, compare, light, view).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <string>

#include "tools/cli_common.h"
#include "tools/prts/commands.h"

using namespace prt::cli;

int main(int argc, char** argv) {
  CLI::App app{"prts: inspect, verify and convert .prts baked-transfer files"};
  app.require_subcommand(1);
  std::string path, output;
  bool json = false;
  uint32_t cluster = 0;
  unsigned threads = 0;

  CLI::App* info = app.add_subcommand("info", "header, metadata, chunks, clusters, sizes and error bounds");
  info->add_option("file", path, ".prts file")->required();
  info->add_flag("--json", json, "print one JSON object");

  CLI::App* verify =
      app.add_subcommand("verify", "check CRCs, decode every cluster, check seams; exit 0 if valid");
  std::vector<std::string> verify_paths;
  verify->add_option("files", verify_paths, ".prts files")->required();
  verify->add_flag("--json", json, "print one JSON object (an array of them for several files)");
  verify->add_option("--threads", threads, "decoding threads (0: all cores)");

  CLI::App* extract = app.add_subcommand("extract", "write one cluster's raw Draco mesh (.drc)");
  extract->add_option("file", path, ".prts file")->required();
  extract->add_option("--cluster", cluster, "cluster index")->required();
  extract->add_option("-o,--output", output, "the .drc file to write")->required();

  CLI::App* exporter = app.add_subcommand(
      "export", "write the whole bake as binary glTF (.glb) or PLY (as prtbake --export-ply)");
  exporter->add_option("file", path, ".prts file")->required();
  exporter->add_option("-o,--output", output, "the .glb or .ply file to write")->required();
  prt::cli::ExportArgs export_args;
  exporter
      ->add_option(
          "--env", export_args.env,
          "lighting for the vertex colours: file (the light the bake was lit by) | sky | constant:V | "
          "FILE.exr")
      ->capture_default_str();
  exporter
      ->add_option("--exposure", export_args.exposure,
                   "colour = exposure x linear exit radiance, clamped to 1")
      ->check(prt::PositiveNumber())
      ->capture_default_str();
  exporter->add_flag("--quantize", export_args.quantize,
                     ".glb: 16-bit positions and colours, 8-bit normals (KHR_mesh_quantization, required)");
  exporter->add_option("--light-rotate", export_args.light_rotate, "YAW[,PITCH] in degrees, as prts render")
      ->capture_default_str();
  exporter->add_option("--env-centre", export_args.env_centre, prt::kEnvCentreHelp)
      ->check(CLI::IsMember({"+x", "-z"}))
      ->capture_default_str();
  exporter->add_option("--threads", threads, "decoding threads (0: all cores)");
  ViewArgs view;
  bool quiet = false;
  std::string path_b;
  const auto add_view_options = [&](CLI::App* cmd) {
    cmd->add_option("-o,--output", output, "the picture to write: .png (tone-mapped sRGB) or .exr (linear)")
        ->check(prt::ImageFile())
        ->required();
    cmd->add_option(
           "--env", view.env,
           "lighting: file (the light the bake was lit by) | sky | constant:V | FILE.exr (2:1 lat-long, "
           "+y up)")
        ->capture_default_str();
    cmd->add_option("--env-centre", view.env_centre, prt::kEnvCentreHelp)
        ->check(CLI::IsMember({"+x", "-z"}))
        ->capture_default_str();
    cmd->add_option("--light-rotate", view.light_rotate,
                    "YAW[,PITCH] in degrees: rotates the lighting, not the mesh")
        ->capture_default_str();
    cmd->add_option("--size", view.size, "WxH in pixels")->capture_default_str();
    cmd->add_option("--camera", view.camera, "auto | EYE,TARGET,UP[,FOV] (9 or 10 numbers)")
        ->capture_default_str();
    cmd->add_option("--exposure", view.exposure, "E | auto (the 95th percentile to 0.7)")
        ->capture_default_str();
    cmd->add_option("--samples", view.samples,
                    "samples per pixel axis (default 2; 1 where a reference is traced)");
    cmd->add_option("--error-scale", view.error_scale,
                    "relative error at the top of the heat map's colour bar")
        ->check(prt::PositiveNumber())
        ->capture_default_str();
    cmd->add_option("--threads", threads, "threads (0: all cores)");
    cmd->add_flag("--json", json, "print a JSON report on stdout");
    cmd->add_flag("--quiet", quiet, "no progress on stderr");
  };
  CLI::App* render =
      app.add_subcommand("render", "render a bake: radiance, ground-truth reference, error or density");
  render->add_option("file", path, ".prts file")->required();
  add_view_options(render);
  render
      ->add_option("--view", view.view,
                   "radiance | error (against the reference) | density (vertices per area)")
      ->capture_default_str();
  render->add_flag("--wireframe", view.wireframe, "draw the mesh's edges");
  render->add_flag("--reference", view.reference,
                   "ray trace the exact transfer per pixel (the bake's directions)");

  CLI::App* compare = app.add_subcommand("compare", "A | B | reference side by side, with each one's error");
  compare->add_option("a", path, "first .prts file (its geometry and direction set make the reference)")
      ->required();
  compare->add_option("b", path_b, "second .prts file")->required();
  add_view_options(compare);
  compare->add_flag("--heatmaps", view.heatmaps, "add a row with A's and B's error heat maps");
  prt::cli::LightArgs light_args;
  CLI::App* light = app.add_subcommand(
      "light", "an environment's SH coefficients as a runtime multiplies them with the transfer (--json)");
  light->add_option("env", light_args.env, "sky | constant:V | FILE.exr (2:1 lat-long, +y up)")->required();
  light->add_option("--env-centre", light_args.env_centre, prt::kEnvCentreHelp)
      ->check(CLI::IsMember({"+x", "-z"}))
      ->capture_default_str();
  light->add_option("--lmax", light_args.lmax, "highest band (default 3; 2 in an engine's convention)")
      ->check(CLI::Range(0, 7));
  light->add_option("--rotate", light_args.rotate, "YAW[,PITCH] in degrees, as prts render --light-rotate")
      ->capture_default_str();
  light
      ->add_option(
          "--convention", light_args.convention,
          "prtbake (FORMAT.md) | three (SphericalHarmonics3, LightProbe) | unity (SphericalHarmonicsL2) | "
          "filament (IndirectLight irradiance)")
      ->check(CLI::IsMember({"prtbake", "three", "unity", "filament"}))
      ->capture_default_str();
  light
      ->add_option("--unity-mirror", light_args.unity_mirror,
                   "the axis Unity's importer negated: x (FBX, glTFast) or z")
      ->check(CLI::IsMember({"x", "z"}))
      ->capture_default_str();
  light->add_flag("--json", light_args.json, "print JSON on stdout");
  light
      ->add_option(
          "--image", light_args.image,
          "also write the map as a linear .exr: +x-centred lat-long (three.js's equirect), unrotated")
      ->check(prt::ImageFile());
  light->add_option("--image-width", light_args.image_width, "the --image map's width (height: half)")
      ->check(CLI::Range(8, 8192))
      ->capture_default_str();
  prt::cli::ServeArgs serve_args;
  CLI::App* view_cmd = app.add_subcommand(
      "view", "serve the web viewer and FILE on http://127.0.0.1:PORT/ (relight it in a browser)");
  view_cmd->add_option("file", path, ".prts file")->required();
  view_cmd->add_option("--port", serve_args.port, "port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  view_cmd->add_option("--host", serve_args.host, "address to bind (the default serves this machine only)")
      ->capture_default_str();
  view_cmd->add_option("--env", serve_args.envs,
                       "NAME=SPEC: one more light to choose from (sky | constant:V | MAP.exr)");
  view_cmd
      ->add_option("--throttle", serve_args.throttle,
                   "send the file at this many bytes/s, chunked (0: at once)")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            threads ? size_t(threads) : size_t(tbb::info::default_concurrency()));
  return prt::RunReportingExceptions("prts", [&] {
    if (*render) return Render(path, output, view, json, quiet, threads);
    if (*compare) return Compare(path, path_b, output, view, json, quiet, threads);
    if (*info) return Info(path, json);
    if (*light) return Light(light_args);
    if (*verify) return Verify(verify_paths, json, threads);
    if (*extract) return Extract(path, cluster, output);
    if (*view_cmd) return Serve(path, serve_args);
    return Export(path, output, export_args, threads);
  });
}

// prts light: an environment's SH coefficients exactly as a runtime multiplies them with a file's
// transfer (the bake's own projection and rotation), or in an engine's convention.
#include "pipeline/light.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>

#include "io/image_io.h"
#include "pipeline/core/json_text.h"
#include "prts/sh_convention.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

// What each convention's numbers are, for the report.
const char* Meaning(const std::string& convention) {
  if (convention == "prtbake")
    return "radiance SH, FORMAT.md's SH convention 1: exit radiance L = sum_k l_k t_k per channel";
  if (convention == "three")
    return "a probe for three.js's own objects: SphericalHarmonics3 or LightProbe.sh (no Condon-Shortley "
           "phase); "
           "not the light to dot with a bake's transfer";
  if (convention == "unity")
    return "a probe for Unity's own objects: SphericalHarmonicsL2 (irradiance / pi, premultiplied by the "
           "basis "
           "constants, mirrored frame); not the light to dot with a bake's transfer";
  return "a probe for Filament's own objects: IndirectLight irradiance (irradiance / pi, premultiplied; "
         "cmgen "
         "--sh-shader); not the light to dot with a bake's transfer";
}

// The environment resampled onto a +x-centred lat-long grid of width x width/2 (three.js's
// equirectUv, the page's background), unrotated: a runtime turns it with the light.
prt::Environment PlusXMap(const prt::Environment& env, int width) {
  prt::Environment out;
  out.width = width;
  out.height = width / 2;
  out.rgb.resize(size_t(out.width) * size_t(out.height) * 3);
  for (int j = 0; j < out.height; ++j) {
    const double theta = std::numbers::pi * (j + 0.5) / out.height;
    for (int i = 0; i < out.width; ++i) {
      const std::array<float, 3> v =
          prt::Lookup(env, prt::LatLongDirection(prt::LatLongCentre::kPlusX, (i + 0.5) / out.width,
                                                 std::cos(theta), std::sin(theta)));
      std::copy(v.begin(), v.end(), &out.rgb[(size_t(j) * size_t(out.width) + size_t(i)) * 3]);
    }
  }
  return out;
}

struct LightArgs {
  std::string env = "sky", env_centre = "+x", rotate = "0", convention = "prtbake", unity_mirror = "x";
  std::string image;  // also write the map, +x-centred and unrotated, as this linear EXR
  int image_width = 512;
  int lmax = -1;  // -1: 3 in the format's convention, 2 in an engine's
  bool json = false;
};

int Light(const LightArgs& a) {
  const char* prog = "prts light";
  const bool engine = a.convention != "prtbake";
  const int lmax = a.lmax >= 0 ? a.lmax : engine ? 2 : 3;
  if (engine && lmax != 2)
    return ReportError(prog, prt::InvalidInput("--lmax " + std::to_string(lmax) + ": the " + a.convention +
                                               " convention has 9 coefficients (lmax 2)"));
  Result<prt::LatLongCentre> centre = prt::ParseLatLongCentre(a.env_centre);
  if (!centre.ok()) return ReportError(prog, prt::WithFlag("--env-centre", centre.status()));
  Result<prt::Environment> env = prt::LoadEnvironment(a.env, centre.value());
  if (!env.ok()) return ReportError(prog, env.status());
  const Result<prt::YawPitch> turn = prt::ParseYawPitch("--rotate", a.rotate);
  if (!turn.ok()) return ReportError(prog, turn.status());
  if (!a.image.empty()) {
    const prt::Environment map = PlusXMap(env.value(), a.image_width);
    if (Status s = prt::WriteExr(a.image, map.width, map.height, map.rgb); !s.ok())
      return ReportError(prog, s);
  }
  const prt::ShLight light = prt::RotateLight(prt::ProjectEnvironment(env.value(), lmax),
                                              prt::RotationYawPitch(turn->yaw, turn->pitch));
  const int count = light.coeff_count();
  std::vector<float> channels[3];
  for (int c = 0; c < 3; ++c) {
    const float* ours = &light.coeffs[size_t(c) * size_t(count)];
    channels[c].resize(size_t(count));
    if (a.convention == "three") {
      prt::LightToThreeJs(ours, channels[c].data());
    } else if (a.convention == "unity") {
      prt::LightToUnity(ours, a.unity_mirror == "z" ? prt::MirrorAxis::kZ : prt::MirrorAxis::kX,
                        channels[c].data());
    } else if (a.convention == "filament") {
      prt::LightToFilament(ours, channels[c].data());
    } else {
      channels[c].assign(ours, ours + count);
    }
  }
  // The engines' conventions are probes; the mistake they invite is dotting one with the transfer.
  if (engine)
    std::fprintf(stderr,
                 "prts light: note: the %s convention is a probe for that engine's own objects; a bake's "
                 "transfer (.prts, the glb's _T*) is lit by the default convention (docs/ENGINES.md)\n",
                 a.convention.c_str());
  if (a.json) {
    ordered_json report = {{"env", a.env},
                           {"env_centre", a.env_centre},
                           {"rotate", {turn->yaw, turn->pitch}},
                           {"convention", a.convention},
                           {"meaning", Meaning(a.convention)},
                           {"lmax", lmax},
                           {"r", channels[0]},
                           {"g", channels[1]},
                           {"b", channels[2]}};
    if (a.convention == "unity") report["unity_mirror"] = a.unity_mirror;
    std::printf("%s\n", prt::DumpJson(report, 2).c_str());
    return 0;
  }
  std::printf("%s, lmax %d, %s convention: %s\n", a.env.c_str(), lmax, a.convention.c_str(),
              Meaning(a.convention));
  std::printf("%3s %2s %3s %12s %12s %12s\n", "k", "l", "m", "r", "g", "b");
  for (int k = 0, l = 0; k < count; ++k) {
    if (k == (l + 1) * (l + 1)) ++l;
    std::printf("%3d %2d %3d %12.6g %12.6g %12.6g\n", k, l, k - l * (l + 1), channels[0][size_t(k)],
                channels[1][size_t(k)], channels[2][size_t(k)]);
  }
  return 0;
}

}  // namespace

Command AddLight(CLI::App& prts, Shared&) {
  auto a = std::make_shared<LightArgs>();
  CLI::App* cmd = prts.add_subcommand(
      "light", "an environment's SH coefficients as a runtime multiplies them with the transfer (--json)");
  cmd->add_option("env", a->env, "sky | constant:V | FILE.exr (2:1 lat-long, +y up)")->required();
  cmd->add_option("--env-centre", a->env_centre, prt::kEnvCentreHelp)
      ->check(prt::OneOf({"+x", "-z"}))
      ->capture_default_str();
  cmd->add_option("--lmax", a->lmax, "highest band (default 3; 2 in an engine's convention)")
      ->check(CLI::Range(0, 7));
  cmd->add_option("--rotate", a->rotate, "YAW[,PITCH] in degrees, as prts render --light-rotate")
      ->capture_default_str();
  cmd->add_option(
         "--convention", a->convention,
         "prtbake (FORMAT.md) | three (SphericalHarmonics3, LightProbe) | unity (SphericalHarmonicsL2) | "
         "filament (IndirectLight irradiance)")
      ->check(prt::OneOf({"prtbake", "three", "unity", "filament"}))
      ->capture_default_str();
  cmd->add_option("--unity-mirror", a->unity_mirror,
                  "the axis Unity's importer negated: x (FBX, glTFast) or z")
      ->check(prt::OneOf({"x", "z"}))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print JSON on stdout");
  cmd->add_option("--image", a->image,
                  "also write the map as a linear .exr: +x-centred lat-long (three.js's equirect), unrotated")
      ->check(prt::ImageFile());
  cmd->add_option("--image-width", a->image_width, "the --image map's width (height: half)")
      ->check(CLI::Range(8, 8192))
      ->capture_default_str();
  return {cmd, [=] { return Light(*a); }};
}

}  // namespace prt::cli

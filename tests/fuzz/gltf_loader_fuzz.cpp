// libFuzzer target for glTF: the first input byte picks .glb or .gltf (bit 0) and whether the
// textures are kept (bit 1: materials, coordinates and images into the scene), the rest is the file, read
// the way the bake reads one (through a file: Draco's reader opens by name). Every input must end
// in a mesh or a Status, within the malloc limit: the validation in io/gltf.cpp stands between
// the file and Draco's reader.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const std::string base = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/gltf_loader_fuzz." + std::to_string(getpid());
  }();
  const std::string path = base + (data[0] & 1 ? ".gltf" : ".glb");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  const bool written = std::fwrite(data + 1, 1, size - 1, f) == size - 1;
  std::fclose(f);
  prt::LoadOptions options;
  options.keep_textures = (data[0] & 2) != 0;
  if (written) (void)prt::ReadGltf(path, options);
  std::remove(path.c_str());
  return 0;
}

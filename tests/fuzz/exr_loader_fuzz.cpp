// libFuzzer target for environment maps: the input is an EXR file, read the way the bake reads
// one (through a file, since OpenEXR's reader opens by name). Every input must end in a map or a
// Status, within the malloc limit: the header may not set an allocation the file cannot back.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "io/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/exr_loader_fuzz." + std::to_string(getpid()) + ".exr";
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  const bool written = std::fwrite(data, 1, size, f) == size;
  std::fclose(f);
  if (written) (void)prt::ReadExrEnvironment(path);
  std::remove(path.c_str());
  return 0;
}

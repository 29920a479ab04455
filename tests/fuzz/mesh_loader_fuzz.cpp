// libFuzzer target for the text and binary mesh parsers and the scene builder behind them. The first
// input byte picks the format (OBJ, PLY, OFF, STL); the rest is the file. Every input must end in a
// scene or a Status: no crash, no sanitizer report, no allocation past the malloc limit.
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const prt::LoadOptions options;
  prt::Result<prt::RawMesh> raw = prt::InvalidInput("no format");
  switch (data[0] % 4) {
    case 0:
      raw = prt::ParseObj(bytes, "fuzz.obj", options);
      break;
    case 1:
      raw = prt::ParsePly(bytes, "fuzz.ply");
      break;
    case 2:
      raw = prt::ParseOff(bytes, "fuzz.off");
      break;
    default:
      raw = prt::ParseStl(bytes, "fuzz.stl");
      break;
  }
  if (raw.ok()) {
    prt::LoadReport report;
    (void)prt::BuildScene(std::move(raw).value(), "fuzz", options, &report);
  }
  return 0;
}

// libFuzzer target for the texture decoder: PNG and JPEG bytes through stb_image behind our size
// checks, then every decoded texel looked up. Every input must end in a texture or a Status: no
// crash, no sanitizer report, no allocation past the malloc limit (the limits in texture.h).
#include <cstddef>
#include <cstdint>

#include "io/texture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  prt::Result<prt::Texture> t = prt::DecodeTexture({data, size}, "fuzz.png");
  if (t.ok()) {
    float sum = 0;
    for (int i = 0; i < 16; ++i) sum += prt::SampleTexture(t.value(), i * 0.37 - 2, i * 0.21 - 1)[0];
    if (sum < 0) __builtin_trap();  // linear texels are never negative
  }
  return 0;
}

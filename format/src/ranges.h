// Quantization on fitted ranges, shared by every codec of the format that stores values as codes
// on per-column ranges: the SH and the glossy weights in GEOM (codec.cpp), the texels in TILE
// (lightmap.cpp). A source file of the library, not part of the loader's API.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace prt::ranges {

// The code q in [0, max_code] whose value min + q * step is nearest `value` (0 when step is 0).
inline uint32_t QuantizeOnRange(float min, float step, uint32_t max_code, float value) {
  if (!(step > 0)) return 0;
  const double q = std::round((double(value) - double(min)) / double(step));
  return uint32_t(std::clamp(q, 0.0, double(max_code)));
}

// Per column of `stride`-wide rows of `values`: the smallest value and the step that spans the
// column's range in max_code steps (both 0 without rows). One pass in memory order.
inline void FitRanges(std::span<const float> values, size_t stride, uint32_t max_code,
                      std::vector<float>& min, std::vector<float>& step) {
  const size_t rows = stride ? values.size() / stride : 0;
  std::vector<float> lo(stride, rows ? INFINITY : 0.f), hi(stride, rows ? -INFINITY : 0.f);
  for (size_t r = 0; r < rows; ++r)
    for (size_t i = 0; i < stride; ++i) {
      lo[i] = std::min(lo[i], values[r * stride + i]);
      hi[i] = std::max(hi[i], values[r * stride + i]);
    }
  min.assign(stride, 0.f);
  step.assign(stride, 0.f);
  for (size_t i = 0; i < stride; ++i) {
    min[i] = lo[i];
    step[i] = float((double(hi[i]) - double(lo[i])) / double(max_code));
  }
}

}  // namespace prt::ranges

// 8-bit pictures for people: a colour map for scalar views, a labelled colour bar, captions in a
// small bitmap font, and panels side by side.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace prt {

struct Canvas {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // sRGB, 3 bytes per pixel, top row first

  Canvas() = default;
  Canvas(int w, int h, uint8_t grey = 0) : width(w), height(h), rgb(size_t(w) * h * 3, grey) {}
  uint8_t* at(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
};

// A perceptually ordered dark-to-bright map (magma-like): t in [0, 1] to sRGB bytes.
std::array<uint8_t, 3> ColourMap(float t);

// Text in a 3x5 pixel font scaled by `scale`; draws digits, A-Z (lower case drawn as upper),
// space and . % : - + = / ( ) |. Unknown characters are skipped as spaces.
void DrawText(Canvas& canvas, int x, int y, const std::string& text, int scale,
              std::array<uint8_t, 3> colour);
int TextWidth(const std::string& text, int scale);

// `canvas` widened on the right by a vertical colour bar, labelled `top` and `bottom`.
Canvas WithColourBar(const Canvas& canvas, const std::string& top, const std::string& bottom);

// `canvas` with a strip of `lines` of caption text below it.
Canvas WithCaption(const Canvas& canvas, const std::vector<std::string>& lines);

// Panels left to right, separated by a few pixels; heights may differ (bottoms padded).
Canvas SideBySide(const std::vector<Canvas>& panels);

// Rows top to bottom, separated by a few pixels; widths may differ (right sides padded).
Canvas Stacked(const std::vector<Canvas>& rows);

// "12.3%" style label of a fraction.
std::string Percent(double fraction);

}  // namespace prt

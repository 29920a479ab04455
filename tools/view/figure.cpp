#include "tools/view/figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace prt {
namespace {

// Samples of matplotlib's "magma" at t = 0, 1/8, ..., 1 (sRGB); linear interpolation between.
constexpr std::array<std::array<uint8_t, 3>, 9> kMagma = {{{0, 0, 4},
                                                           {28, 16, 68},
                                                           {79, 18, 123},
                                                           {129, 37, 129},
                                                           {181, 54, 122},
                                                           {229, 80, 100},
                                                           {251, 135, 97},
                                                           {254, 194, 135},
                                                           {252, 253, 191}}};

// 3x5 glyphs: five rows top to bottom, each an octal digit whose bits 4-2-1 are the columns.
const std::map<char, const char*>& Glyphs() {
  static const std::map<char, const char*> glyphs = {
      {'0', "75557"}, {'1', "26227"}, {'2', "71747"}, {'3', "71717"}, {'4', "55711"}, {'5', "74717"},
      {'6', "74757"}, {'7', "71111"}, {'8', "75757"}, {'9', "75717"}, {'A', "25755"}, {'B', "65656"},
      {'C', "34443"}, {'D', "65556"}, {'E', "74647"}, {'F', "74644"}, {'G', "34553"}, {'H', "55755"},
      {'I', "72227"}, {'J', "11152"}, {'K', "55655"}, {'L', "44447"}, {'M', "57755"}, {'N', "65555"},
      {'O', "25552"}, {'P', "65644"}, {'Q', "25563"}, {'R', "65655"}, {'S', "34216"}, {'T', "72222"},
      {'U', "55557"}, {'V', "55552"}, {'W', "55775"}, {'X', "55255"}, {'Y', "55222"}, {'Z', "71247"},
      {'.', "00002"}, {'%', "51245"}, {':', "02020"}, {'-', "00700"}, {'+', "02720"}, {'=', "07070"},
      {'/', "11244"}, {'(', "24442"}, {')', "21112"}, {'|', "22222"}};
  return glyphs;
}

constexpr int kGlyphAdvance = 4;  // 3 columns and a gap
constexpr int kCaptionScale = 3;

}  // namespace

std::array<uint8_t, 3> ColourMap(float t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0f, 0.0f, 1.0f) * float(kMagma.size() - 1);
  const size_t i = std::min(size_t(t), kMagma.size() - 2);
  const float f = t - float(i);
  std::array<uint8_t, 3> out;
  for (int c = 0; c < 3; ++c)
    out[c] = uint8_t(std::lround((1 - f) * float(kMagma[i][c]) + f * float(kMagma[i + 1][c])));
  return out;
}

int TextWidth(const std::string& text, int scale) { return int(text.size()) * kGlyphAdvance * scale; }

void DrawText(Canvas& canvas, int x, int y, const std::string& text, int scale,
              std::array<uint8_t, 3> colour) {
  for (size_t i = 0; i < text.size(); ++i) {
    const auto it = Glyphs().find(char(std::toupper(static_cast<unsigned char>(text[i]))));
    if (it == Glyphs().end()) continue;
    for (int row = 0; row < 5; ++row)
      for (int col = 0; col < 3; ++col) {
        if (!(((it->second[row] - '0') >> (2 - col)) & 1)) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const int px = x + (int(i) * kGlyphAdvance + col) * scale + dx, py = y + row * scale + dy;
            if (px >= 0 && py >= 0 && px < canvas.width && py < canvas.height)
              std::copy(colour.begin(), colour.end(), canvas.at(px, py));
          }
      }
  }
}

Canvas WithColourBar(const Canvas& canvas, const std::string& top, const std::string& bottom) {
  const int label = std::max(TextWidth(top, 2), TextWidth(bottom, 2));
  const int bar_x = canvas.width + 12, bar_w = 20, margin = 16;
  Canvas out(bar_x + bar_w + 8 + label + 8, canvas.height, 24);
  for (int y = 0; y < canvas.height; ++y)
    std::copy_n(&canvas.rgb[size_t(y) * canvas.width * 3], size_t(canvas.width) * 3, out.at(0, y));
  const int y0 = margin, y1 = canvas.height - margin;
  for (int y = y0; y < y1; ++y) {
    const auto c = ColourMap(float(y1 - 1 - y) / float(std::max(1, y1 - y0 - 1)));
    for (int x = bar_x; x < bar_x + bar_w; ++x) std::copy(c.begin(), c.end(), out.at(x, y));
  }
  DrawText(out, bar_x + bar_w + 8, y0, top, 2, {230, 230, 230});
  DrawText(out, bar_x + bar_w + 8, y1 - 10, bottom, 2, {230, 230, 230});
  return out;
}

Canvas WithCaption(const Canvas& canvas, const std::vector<std::string>& lines) {
  const int line_h = 7 * kCaptionScale;
  Canvas out(canvas.width, canvas.height + int(lines.size()) * line_h + 2 * kCaptionScale, 24);
  std::copy(canvas.rgb.begin(), canvas.rgb.end(), out.rgb.begin());
  for (size_t i = 0; i < lines.size(); ++i)
    DrawText(out, 2 * kCaptionScale, canvas.height + 2 * kCaptionScale + int(i) * line_h, lines[i],
             kCaptionScale, {235, 235, 235});
  return out;
}

Canvas SideBySide(const std::vector<Canvas>& panels) {
  constexpr int kGap = 6;
  int width = 0, height = 0;
  for (const Canvas& p : panels) {
    width += p.width + (width ? kGap : 0);
    height = std::max(height, p.height);
  }
  Canvas out(width, height, 255);
  int x0 = 0;
  for (const Canvas& p : panels) {
    for (int y = 0; y < p.height; ++y)
      std::copy_n(&p.rgb[size_t(y) * p.width * 3], size_t(p.width) * 3, out.at(x0, y));
    x0 += p.width + kGap;
  }
  return out;
}

Canvas Stacked(const std::vector<Canvas>& rows) {
  constexpr int kGap = 6;
  int width = 0, height = 0;
  for (const Canvas& r : rows) {
    width = std::max(width, r.width);
    height += r.height + (height ? kGap : 0);
  }
  Canvas out(width, height, 255);
  int y0 = 0;
  for (const Canvas& r : rows) {
    for (int y = 0; y < r.height; ++y)
      std::copy_n(&r.rgb[size_t(y) * r.width * 3], size_t(r.width) * 3, out.at(0, y0 + y));
    y0 += r.height + kGap;
  }
  return out;
}

std::string Percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, fraction < 0.1 ? "%.2f%%" : "%.1f%%", 100 * fraction);
  return text;
}

}  // namespace prt

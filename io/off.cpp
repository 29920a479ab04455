// OFF (and COFF/NOFF headers): counts, vertices, then polygons "n i0 .. i{n-1} [colour]".
#include <cmath>

#include "io/mesh_io.h"
#include "io/text_lexer.h"

namespace prt {

Result<RawMesh> ParseOff(const std::string& text, const std::string& path) {
  TextLexer lex(text);
  const auto fail = [&](const std::string& what) {
    return InvalidInput(AtLine(path, lex.line_number(), what));
  };
  if (!lex.NextLine()) return InvalidInput(path + ": empty file");
  std::string_view magic = lex.Token();
  if (magic != "OFF" && magic != "COFF" && magic != "NOFF" && magic != "CNOFF")
    return fail("not an OFF file (header '" + std::string(magic) + "')");
  const bool has_normals = magic.find('N') != std::string_view::npos;
  const bool has_colour = magic.front() == 'C';
  if (lex.AtLineEnd() && !lex.NextLine()) return fail("missing counts");
  int64_t counts[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const std::string_view t = lex.Token();
    if (t.empty() && i == 2) break;  // the edge count is optional
    if (!TextLexer::ParseInt(t, counts[i]) || counts[i] < 0) return fail("bad counts");
  }
  // Every vertex and face takes at least a few bytes: refuse counts the file cannot hold.
  if (uint64_t(counts[0]) > text.size() / 4 || uint64_t(counts[1]) > text.size() / 6)
    return fail("counts exceed what the file can hold");
  RawMesh m;
  m.positions.reserve(size_t(counts[0]) * 3);
  const int per_vertex = 3 + (has_normals ? 3 : 0) + (has_colour ? 4 : 0);
  for (int64_t v = 0; v < counts[0]; ++v) {
    if (!lex.NextLine())
      return fail("file ends after " + std::to_string(v) + " of " + std::to_string(counts[0]) + " vertices");
    double value[10];
    int n = 0;
    while (!lex.AtLineEnd() && n < per_vertex)
      if (!TextLexer::ParseDouble(lex.Token(), value[n++])) return fail("malformed number");
    if (n < 3 + (has_normals ? 3 : 0))
      return fail("a vertex needs " + std::to_string(per_vertex) + " numbers");
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(value[i])) return fail("NaN or infinite value");
    for (int i = 0; i < 3; ++i) m.positions.push_back(float(value[i]));
    if (has_normals)
      for (int i = 3; i < 6; ++i) m.normals.push_back(float(value[i]));
  }
  std::vector<uint32_t> poly;
  for (int64_t f = 0; f < counts[1]; ++f) {
    if (!lex.NextLine())
      return fail("file ends after " + std::to_string(f) + " of " + std::to_string(counts[1]) + " faces");
    int64_t n;
    if (!TextLexer::ParseInt(lex.Token(), n) || n < 3)
      return fail("a face needs a vertex count of at least 3");
    poly.clear();
    for (int64_t k = 0; k < n; ++k) {
      int64_t i;
      if (!TextLexer::ParseInt(lex.Token(), i) || i < 0 || i >= counts[0]) return fail("bad vertex index");
      poly.push_back(uint32_t(i));
    }
    for (size_t k = 1; k + 1 < poly.size(); ++k)
      m.corner_position.insert(m.corner_position.end(), {poly[0], poly[k], poly[k + 1]});
  }
  if (has_normals) m.corner_normal = m.corner_position;
  return m;
}

}  // namespace prt

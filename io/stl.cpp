// STL, binary and ASCII. A binary file is 80 header bytes, a u32 triangle count and 50 bytes per
// triangle (a facet normal, three corners, a u16 attribute); ASCII is "solid ... facet normal ..
// outer loop / vertex x y z ... / endloop / endfacet ... endsolid". Files carry no shared
// vertices, so corners are welded where their coordinates are bit-identical, and the facet normals
// (often wrong or zero in practice) are ignored: normals are computed from the faces, smoothed up
// to the crease angle, as for any file without normals.
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "io/mesh_io.h"
#include "io/text_lexer.h"

namespace prt {
namespace {

constexpr size_t kBinaryHeader = 84, kBinaryTriangle = 50;

// Welds corners with bit-identical coordinates into shared positions.
struct Welder {
  RawMesh& mesh;
  std::unordered_map<std::string, uint32_t> index;
  uint32_t Add(const float p[3]) {
    std::string key(reinterpret_cast<const char*>(p), 12);
    const auto [it, fresh] = index.emplace(std::move(key), uint32_t(mesh.positions.size() / 3));
    if (fresh) mesh.positions.insert(mesh.positions.end(), p, p + 3);
    return it->second;
  }
};

Result<RawMesh> ParseBinary(const std::string& bytes, const std::string& path, uint32_t count) {
  RawMesh m;
  Welder weld{m, {}};
  m.corner_position.reserve(size_t(count) * 3);
  for (uint32_t t = 0; t < count; ++t) {
    const char* at = bytes.data() + kBinaryHeader + size_t(t) * kBinaryTriangle + 12;  // past the normal
    for (int k = 0; k < 3; ++k) {
      float p[3];
      std::memcpy(p, at + 12 * k, 12);
      for (const float v : p)
        if (!std::isfinite(v))
          return InvalidInput(path + ": triangle " + std::to_string(t) + " has a NaN or infinite coordinate");
      m.corner_position.push_back(weld.Add(p));
    }
  }
  return m;
}

Result<RawMesh> ParseAscii(const std::string& text, const std::string& path) {
  TextLexer lex(text);
  const auto fail = [&](const std::string& what) {
    return InvalidInput(AtLine(path, lex.line_number(), what));
  };
  RawMesh m;
  Welder weld{m, {}};
  std::vector<uint32_t> loop;
  bool in_loop = false, ended = false;
  while (lex.NextLine('\0')) {
    const std::string_view word = lex.Token();
    if (word == "solid" || word == "facet" || word == "endfacet") {
      lex.Rest();
    } else if (word == "outer") {
      if (lex.Token() != "loop" || in_loop) return fail("expected 'outer loop' outside a loop");
      in_loop = true;
      loop.clear();
    } else if (word == "vertex") {
      if (!in_loop) return fail("a vertex outside 'outer loop'");
      double v[3];
      for (double& x : v)
        if (!TextLexer::ParseDouble(lex.Token(), x)) return fail("a vertex needs three numbers");
      for (const double x : v)
        if (!std::isfinite(x) || std::abs(x) > 3.4e38)
          return fail("NaN, infinite or out-of-range coordinate");
      const float p[3] = {float(v[0]), float(v[1]), float(v[2])};
      loop.push_back(weld.Add(p));
    } else if (word == "endloop") {
      if (!in_loop || loop.size() < 3) return fail("a loop needs at least three vertices");
      for (size_t k = 1; k + 1 < loop.size(); ++k)
        m.corner_position.insert(m.corner_position.end(), {loop[0], loop[k], loop[k + 1]});
      in_loop = false;
    } else if (word == "endsolid") {
      ended = true;
      lex.Rest();
    } else {
      return fail("unexpected '" + std::string(word) + "' in an ASCII STL");
    }
  }
  if (in_loop) return fail("the file ends inside a loop");
  if (!ended) return InvalidInput(path + ": no 'endsolid': the ASCII STL is cut short");
  return m;
}

}  // namespace

Result<RawMesh> ParseStl(const std::string& bytes, const std::string& path) {
  // A binary file's size is fixed by its count; ASCII files start with "solid" (binary files may
  // too, so the size decides first).
  if (bytes.size() >= kBinaryHeader) {
    uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (bytes.size() == kBinaryHeader + uint64_t(count) * kBinaryTriangle)
      return ParseBinary(bytes, path, count);
  }
  if (bytes.rfind("solid", 0) == 0) return ParseAscii(bytes, path);
  if (bytes.size() < kBinaryHeader) return InvalidInput(path + ": too short for a binary STL and not ASCII");
  uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  return InvalidInput(path + ": a binary STL of " + std::to_string(count) + " triangles is " +
                      std::to_string(kBinaryHeader + uint64_t(count) * kBinaryTriangle) +
                      " bytes, this one " + std::to_string(bytes.size()));
}

}  // namespace prt

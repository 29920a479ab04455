// Wavefront OBJ: v (with optional per-vertex colour), vt, vn, f (any polygon, fan-triangulated,
// negative indices), o/g as objects, usemtl + mtllib for the albedo: the diffuse colour Kd, times
// the diffuse texture map_Kd (PNG or JPEG, repeated, v = 0 at the image's bottom) where the face
// has texture coordinates. Lines, points and other display statements are ignored with a warning;
// free-form geometry is refused.
#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include "io/mesh_io.h"
#include "io/text_lexer.h"
#include "io/texture.h"

namespace prt {
namespace {

struct Material {
  std::array<float, 3> kd = {1, 1, 1};
  std::string map_kd;  // the diffuse texture's path, relative to the library's folder resolved
  bool clamp = false;  // map_Kd -clamp on: coordinates outside [0, 1] clamp (the default repeats)
};

// The most textures one OBJ reads.
constexpr size_t kMaxObjTextures = 4096;

// The materials of an MTL file. A missing library is not an error (OBJ exporters often name one
// that was not shipped); malformed lines, a special file or an absurd size are.
Status ReadMtl(const std::string& path, std::map<std::string, Material>& materials) {
  Result<std::string> text = ReadFile(path, kMaxMaterialFileBytes);
  if (!text.ok()) return text.status().code() == StatusCode::kInvalidInput ? text.status() : Status::Ok();
  TextLexer lex(text.value());
  std::string current;
  while (lex.NextLine()) {
    const std::string_view key = lex.Token();
    if (key == "newmtl") {
      current = std::string(lex.Rest());
    } else if (key == "Kd") {
      std::array<float, 3> rgb{};
      for (float& c : rgb) {
        double v;
        if (!TextLexer::ParseDouble(lex.Token(), v) || !std::isfinite(v))
          return InvalidInput(AtLine(path, lex.line_number(), "malformed Kd"));
        c = float(v);
      }
      materials[current].kd = rgb;
    } else if (key == "map_Kd") {
      // Options (-s, -o, -clamp ...) come before the file name, which is the last word.
      const std::string_view rest = lex.Rest();
      const size_t space = rest.find_last_of(" \t");
      const std::string name(space == std::string_view::npos ? rest : rest.substr(space + 1));
      materials[current].map_kd = (std::filesystem::path(path).parent_path() / name).string();
      materials[current].clamp = rest.find("-clamp on") != std::string_view::npos;
    }
  }
  return Status::Ok();
}

// An OBJ index (1-based, or negative counting back from the end) into a 0-based one.
bool ResolveIndex(std::string_view token, size_t count, uint32_t& index) {
  int64_t i;
  if (!TextLexer::ParseInt(token, i) || i == 0) return false;
  const int64_t resolved = i > 0 ? i - 1 : int64_t(count) + i;
  if (resolved < 0 || resolved >= int64_t(count)) return false;
  index = uint32_t(resolved);
  return true;
}

}  // namespace

Result<RawMesh> ParseObj(const std::string& text, const std::string& path, const LoadOptions& options) {
  RawMesh m;
  std::map<std::string, Material> materials;
  std::array<float, 3> albedo = {options.default_albedo[0], options.default_albedo[1],
                                 options.default_albedo[2]};
  bool any_material = false, any_vertex_colour = false;
  std::vector<float> vertex_colour;
  uint32_t object = 0;
  bool object_used = false;
  size_t lines = 0, points = 0, untextured_faces = 0;
  std::vector<float> texcoords;  // 2 per vt
  std::vector<Texture> textures;
  std::map<std::string, int32_t> texture_of;  // by path; -1: missing (warned once)
  int32_t texture = -1;                       // the current material's
  std::vector<float> face_uv;                 // 6 per face: image (s, t) per corner
  std::vector<int32_t> face_texture;
  m.object_names.push_back("default");
  TextLexer lex(text);
  std::vector<uint32_t> poly_p, poly_n, poly_t;
  while (lex.NextLine()) {
    const size_t line = lex.line_number();
    const std::string_view key = lex.Token();
    const auto fail = [&](const std::string& what) { return InvalidInput(AtLine(path, line, what)); };
    if (key == "v" || key == "vn") {
      double value[6];
      int n = 0;
      while (!lex.AtLineEnd() && n < 6)
        if (!TextLexer::ParseDouble(lex.Token(), value[n++]))
          return fail("malformed number in '" + std::string(key) + "'");
      if (!lex.AtLineEnd() || n < 3) return fail("'" + std::string(key) + "' needs 3 numbers");
      for (int i = 0; i < n; ++i)
        if (!std::isfinite(value[i])) return fail("NaN or infinite value");
      std::vector<float>& out = key == "v" ? m.positions : m.normals;
      for (int i = 0; i < 3; ++i) out.push_back(float(value[i]));
      if (key == "v") {
        if (n == 6) any_vertex_colour = true;
        for (int i = 3; i < 6; ++i) vertex_colour.push_back(n == 6 ? float(value[i]) : albedo[i - 3]);
      }
    } else if (key == "vt") {
      double st[3] = {0, 0, 0};
      int n = 0;
      while (!lex.AtLineEnd() && n < 3)
        if (!TextLexer::ParseDouble(lex.Token(), st[n++]) || !std::isfinite(st[n - 1]))
          return fail("malformed number in 'vt'");
      if (n < 1 || !lex.AtLineEnd()) return fail("'vt' needs 1 to 3 numbers");
      texcoords.insert(texcoords.end(), {float(st[0]), float(1 - st[1])});  // v up; images run down
    } else if (key == "f") {
      poly_p.clear();
      poly_n.clear();
      poly_t.clear();
      while (!lex.AtLineEnd()) {
        const std::string_view token = lex.Token();
        const size_t s1 = token.find('/');
        uint32_t p;
        if (!ResolveIndex(token.substr(0, s1), m.positions.size() / 3, p))
          return fail("bad vertex index '" + std::string(token) + "'");
        poly_p.push_back(p);
        if (s1 != std::string_view::npos) {
          const size_t s2 = token.find('/', s1 + 1);
          const std::string_view vt = token.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1);
          if (!vt.empty()) {
            uint32_t t;
            if (!ResolveIndex(vt, texcoords.size() / 2, t))
              return fail("bad texture coordinate index '" + std::string(token) + "'");
            poly_t.push_back(t);
          }
          if (s2 != std::string_view::npos) {
            uint32_t n;
            if (!ResolveIndex(token.substr(s2 + 1), m.normals.size() / 3, n))
              return fail("bad normal index '" + std::string(token) + "'");
            poly_n.push_back(n);
          }
        }
      }
      if (poly_p.size() < 3) return fail("a face needs at least 3 vertices");
      const bool has_normals = poly_n.size() == poly_p.size();
      if (!poly_n.empty() && !has_normals) return fail("some corners of a face have normals, some not");
      if (!m.corner_position.empty() && has_normals != !m.corner_normal.empty()) {
        // Refuse rather than invent normals for half of the faces.
        return fail("faces with and without normals are mixed in one file");
      }
      for (size_t i = 1; i + 1 < poly_p.size(); ++i) {
        m.corner_position.insert(m.corner_position.end(), {poly_p[0], poly_p[i], poly_p[i + 1]});
        if (has_normals) m.corner_normal.insert(m.corner_normal.end(), {poly_n[0], poly_n[i], poly_n[i + 1]});
        m.face_albedo.insert(m.face_albedo.end(), albedo.begin(), albedo.end());
        m.face_object.push_back(object);
        const bool textured = texture >= 0 && poly_t.size() == poly_p.size();
        face_texture.push_back(textured ? texture : -1);
        for (const size_t c : {size_t(0), i, i + 1})
          for (int a = 0; a < 2; ++a)
            face_uv.push_back(textured ? texcoords[2 * poly_t[c] + size_t(a)] : 0.0f);
        untextured_faces += texture >= 0 && !textured;
      }
      object_used = true;
    } else if (key == "o" || key == "g") {
      std::string name(lex.Rest());
      if (name.empty()) name = "unnamed";
      if (object_used) {
        object = uint32_t(m.object_names.size());
        m.object_names.push_back(name);
        object_used = false;
      } else {
        m.object_names[object] = name;
      }
    } else if (key == "mtllib") {
      const std::filesystem::path dir = std::filesystem::path(path).parent_path();
      PRT_RETURN_IF_ERROR(ReadMtl((dir / std::string(lex.Rest())).string(), materials));
    } else if (key == "usemtl") {
      const std::string name(lex.Rest());
      const auto it = materials.find(name);
      texture = -1;
      if (it != materials.end()) {
        albedo = it->second.kd;
        any_material = true;
        const std::string& map = it->second.map_kd;
        if (!map.empty()) {
          auto [known, fresh] = texture_of.emplace(map + (it->second.clamp ? " (clamped)" : ""), -1);
          if (fresh) {
            // Past the limit a texture is not read at all, only warned about.
            Result<Texture> read = textures.size() < kMaxObjTextures
                                       ? ReadTexture(map)
                                       : Result<Texture>(IoError(map + ": one texture too many"));
            if (read.ok()) {
              if (it->second.clamp) read->wrap_s = read->wrap_t = Wrap::kClamp;
              known->second = int32_t(textures.size());
              textures.push_back(std::move(read).value());
            } else if (read.status().code() == StatusCode::kIoError) {
              m.warnings.push_back(
                  path + ": the diffuse texture " + map + " of material " + name +
                  (textures.size() < kMaxObjTextures ? " cannot be read" : " is one too many") +
                  "; its Kd is the albedo");
            } else {
              return read.status();
            }
          }
          texture = known->second;
        }
      }
    } else if (key == "curv" || key == "curv2" || key == "surf" || key == "cstype") {
      return Unsupported(
          AtLine(path, line, "free-form geometry ('" + std::string(key) + "') is not supported"));
    } else if (key == "l" || key == "p") {
      ++(key == "l" ? lines : points);
    } else if (key != "vp" && key != "s" && key != "mg" && key != "usemap" && key != "maplib" &&
               key != "lod" && key != "shadow_obj" && key != "trace_obj" && key != "bevel" &&
               key != "c_interp" && key != "d_interp") {
      return fail("unknown statement '" + std::string(key) + "'");
    }
  }
  if (lines)
    m.warnings.push_back(path + ": " + std::to_string(lines) + " line elements (l) ignored: only faces bake");
  if (points)
    m.warnings.push_back(path + ": " + std::to_string(points) +
                         " point elements (p) ignored: only faces bake");
  if (untextured_faces)
    m.warnings.push_back(path + ": " + std::to_string(untextured_faces) +
                         " faces of textured materials have no texture coordinates; their Kd is the albedo");
  if (!textures.empty()) BakeTextureAlbedo(m, face_uv, face_texture, textures);
  // Per-vertex colours win over the default, materials win over both.
  if (any_vertex_colour && !any_material) {
    m.position_albedo = std::move(vertex_colour);
    m.face_albedo.clear();
  }
  return m;
}

}  // namespace prt

// Wavefront OBJ: v (with optional per-vertex colour), vt, vn, f (any polygon, fan-triangulated,
// negative indices), o/g as objects, usemtl + mtllib for the albedo: the diffuse colour Kd, times
// the diffuse texture map_Kd (PNG or JPEG, repeated, v = 0 at the image's bottom) where the face
// has texture coordinates. Lines, points and other display statements are ignored with a warning;
// free-form geometry is refused.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>

#include "io/mesh_io.h"
#include "io/text_lexer.h"
#include "io/texture.h"

namespace prt {
namespace {

struct Material {
  std::array<float, 3> kd = {1, 1, 1};
  std::array<float, 3> ks = {0, 0, 0};  // the specular colour; with ns, normalised Phong
  float ns = 1;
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
    } else if (key == "Kd" || key == "Ks") {
      std::array<float, 3> rgb{};
      for (float& c : rgb) {
        double v;
        if (!TextLexer::ParseDouble(lex.Token(), v) || !std::isfinite(v))
          return InvalidInput(AtLine(path, lex.line_number(), "malformed " + std::string(key)));
        c = float(v);
      }
      if (key == "Kd") {
        materials[current].kd = rgb;
      } else {
        for (float& c : rgb) c = std::clamp(c, 0.0f, 1.0f);
        materials[current].ks = rgb;
      }
    } else if (key == "Ns") {
      double v;
      if (!TextLexer::ParseDouble(lex.Token(), v) || !std::isfinite(v) || v < 0 || v > 1e6)
        return InvalidInput(AtLine(path, lex.line_number(), "malformed Ns (an exponent in [0, 1e6])"));
      materials[current].ns = float(v);
    } else if (key == "map_Kd") {
      // Options (-s, -o, -clamp ...) come before the file name, which is the last word.
      const std::string_view rest = lex.Rest();
      const size_t space = rest.find_last_of(" \t");
      std::string name(space == std::string_view::npos ? rest : rest.substr(space + 1));
      // Exporters on Windows write `.\tex.jpg` or `maps\tex.png`: a backslash is a separator there.
      std::replace(name.begin(), name.end(), '\\', '/');
      materials[current].map_kd =
          (std::filesystem::path(path).parent_path() / name).lexically_normal().string();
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

// The parser's state across lines: what has been read, the current material and object, and what
// is ignored (counted, to be warned about once).
class ObjParser {
 public:
  ObjParser(const std::string& path, const LoadOptions& options)
      : path_(path),
        cache_(options.max_texture_texels),
        albedo_{options.default_albedo[0], options.default_albedo[1], options.default_albedo[2]},
        keep_textures_(options.keep_textures),
        material_specular_(options.material_specular),
        lightmap_uv_(options.lightmap_uv) {
    m_.object_names.push_back("default");
    if (material_specular_) m_.specular_brdf = FileBrdf::kPhong;
  }

  // One statement, its key already read from `lex`.
  Status Statement(std::string_view key, TextLexer& lex) {
    line_ = lex.line_number();
    if (key == "v" || key == "vn") return Vertex(key, lex);
    if (key == "vt") return TextureCoordinate(lex);
    if (key == "f") return Face(lex);
    if (key == "o" || key == "g") return Object(lex);
    if (key == "mtllib")
      return ReadMtl((std::filesystem::path(path_).parent_path() / std::string(lex.Rest())).string(),
                     materials_);
    if (key == "usemtl") return UseMaterial(std::string(lex.Rest()));
    if (key == "curv" || key == "curv2" || key == "surf" || key == "cstype")
      return Unsupported(
          AtLine(path_, line_, "free-form geometry ('" + std::string(key) + "') is not supported"));
    if (key == "l" || key == "p") {
      ++(key == "l" ? lines_ : points_);
      return Status::Ok();
    }
    for (const char* ignored : {"vp", "s", "mg", "usemap", "maplib", "lod", "shadow_obj", "trace_obj",
                                "bevel", "c_interp", "d_interp"})
      if (key == ignored) return Status::Ok();
    return Fail("unknown statement '" + std::string(key) + "'");
  }

  // The mesh, once every line is read: warnings for what was ignored, the textures' albedo.
  RawMesh Finish() && {
    if (lines_)
      m_.warnings.push_back(path_ + ": " + std::to_string(lines_) +
                            " line elements (l) ignored: only faces bake");
    if (points_)
      m_.warnings.push_back(path_ + ": " + std::to_string(points_) +
                            " point elements (p) ignored: only faces bake");
    if (untextured_faces_)
      m_.warnings.push_back(
          path_ + ": " + std::to_string(untextured_faces_) +
          " faces of textured materials have no texture coordinates; their Kd is the albedo");
    if (!textures_.empty()) BakeTextureAlbedo(m_, face_uv_, face_texture_, textures_);
    if (keep_textures_) {
      m_.corner_uv = std::move(face_uv_);
      m_.face_material = std::move(face_material_);
      m_.materials = std::move(kept_);
    }
    // Per-vertex colours win over the default, materials win over both.
    if (any_vertex_colour_ && !any_material_) {
      m_.position_albedo = std::move(vertex_colour_);
      m_.face_albedo.clear();
    }
    return std::move(m_);
  }

 private:
  Status Fail(const std::string& what) const { return InvalidInput(AtLine(path_, line_, what)); }

  // v x y z [r g b], vn x y z: finite numbers; a vertex without colour takes the current albedo
  // in case another vertex has one.
  Status Vertex(std::string_view key, TextLexer& lex) {
    double value[6];
    int n = 0;
    while (!lex.AtLineEnd() && n < 6)
      if (!TextLexer::ParseDouble(lex.Token(), value[n++]))
        return Fail("malformed number in '" + std::string(key) + "'");
    if (!lex.AtLineEnd() || n < 3) return Fail(std::string(1, '\'').append(key).append("' needs 3 numbers"));
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(value[i])) return Fail("NaN or infinite value");
    std::vector<float>& out = key == "v" ? m_.positions : m_.normals;
    for (int i = 0; i < 3; ++i) out.push_back(float(value[i]));
    if (key == "v") {
      if (n == 6) any_vertex_colour_ = true;
      for (int i = 3; i < 6; ++i) vertex_colour_.push_back(n == 6 ? float(value[i]) : albedo_[i - 3]);
    }
    return Status::Ok();
  }

  // vt u [v [w]]: kept as image coordinates (v up; images run down).
  Status TextureCoordinate(TextLexer& lex) {
    double st[3] = {0, 0, 0};
    int n = 0;
    while (!lex.AtLineEnd() && n < 3)
      if (!TextLexer::ParseDouble(lex.Token(), st[n++]) || !std::isfinite(st[n - 1]))
        return Fail("malformed number in 'vt'");
    if (n < 1 || !lex.AtLineEnd()) return Fail("'vt' needs 1 to 3 numbers");
    texcoords_.insert(texcoords_.end(), {float(st[0]), float(1 - st[1])});
    return Status::Ok();
  }

  // f v[/vt[/vn]] ...: any polygon, fan-triangulated, with the current material and object.
  Status Face(TextLexer& lex) {
    poly_p_.clear();
    poly_n_.clear();
    poly_t_.clear();
    while (!lex.AtLineEnd()) {
      const std::string_view token = lex.Token();
      const size_t s1 = token.find('/');
      uint32_t p;
      if (!ResolveIndex(token.substr(0, s1), m_.positions.size() / 3, p))
        return Fail("bad vertex index '" + std::string(token) + "'");
      poly_p_.push_back(p);
      if (s1 == std::string_view::npos) continue;
      const size_t s2 = token.find('/', s1 + 1);
      const std::string_view vt = token.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1);
      if (!vt.empty()) {
        uint32_t t;
        if (!ResolveIndex(vt, texcoords_.size() / 2, t))
          return Fail("bad texture coordinate index '" + std::string(token) + "'");
        poly_t_.push_back(t);
      }
      if (s2 != std::string_view::npos) {
        uint32_t n;
        if (!ResolveIndex(token.substr(s2 + 1), m_.normals.size() / 3, n))
          return Fail("bad normal index '" + std::string(token) + "'");
        poly_n_.push_back(n);
      }
    }
    if (poly_p_.size() < 3) return Fail("a face needs at least 3 vertices");
    const bool has_normals = poly_n_.size() == poly_p_.size();
    if (!poly_n_.empty() && !has_normals) return Fail("some corners of a face have normals, some not");
    // Refuse rather than invent normals for half of the faces.
    if (!m_.corner_position.empty() && has_normals != !m_.corner_normal.empty())
      return Fail("faces with and without normals are mixed in one file");
    const bool textured = texture_ >= 0 && poly_t_.size() == poly_p_.size();
    for (size_t i = 1; i + 1 < poly_p_.size(); ++i) {
      m_.corner_position.insert(m_.corner_position.end(), {poly_p_[0], poly_p_[i], poly_p_[i + 1]});
      if (has_normals)
        m_.corner_normal.insert(m_.corner_normal.end(), {poly_n_[0], poly_n_[i], poly_n_[i + 1]});
      m_.face_albedo.insert(m_.face_albedo.end(), albedo_.begin(), albedo_.end());
      if (material_specular_)
        m_.face_specular.insert(m_.face_specular.end(), specular_.begin(), specular_.end());
      m_.face_object.push_back(object_);
      face_texture_.push_back(textured ? texture_ : -1);
      if (keep_textures_) face_material_.push_back(KeptMaterial(textured));
      const bool has_coordinates = poly_t_.size() == poly_p_.size();
      for (const size_t c : {size_t(0), i, i + 1})
        for (int a = 0; a < 2; ++a) {
          face_uv_.push_back(textured ? texcoords_[2 * poly_t_[c] + size_t(a)] : 0.0f);
          if (lightmap_uv_)
            m_.corner_lightmap.push_back(has_coordinates ? texcoords_[2 * poly_t_[c] + size_t(a)] : -1.0f);
        }
      untextured_faces_ += texture_ >= 0 && !textured;
    }
    object_used_ = true;
    return Status::Ok();
  }

  // o NAME / g NAME: a new object once the current one has faces, else the current one renamed.
  Status Object(TextLexer& lex) {
    std::string name(lex.Rest());
    if (name.empty()) name = "unnamed";
    if (object_used_) {
      object_ = uint32_t(m_.object_names.size());
      m_.object_names.push_back(name);
      object_used_ = false;
    } else {
      m_.object_names[object_] = name;
    }
    return Status::Ok();
  }

  // The kept material of the faces being read: the current one, with its texture when the face has
  // coordinates for it and without otherwise; made on first use, its image kept once.
  uint32_t KeptMaterial(bool textured) {
    const auto key = std::tuple{material_name_, albedo_, textured ? texture_ : -1};
    if (const auto it = kept_of_.find(key); it != kept_of_.end()) return it->second;
    SurfaceMaterial m;
    m.name = material_name_;
    m.base_colour = albedo_;
    if (textured) {
      const Texture& t = textures_[size_t(texture_)];
      const auto [image, fresh] = image_of_.emplace(t.encoded.get(), int32_t(m_.images.size()));
      if (fresh) m_.images.push_back({texture_path_[size_t(texture_)], *t.encoded});
      m.image = image->second;
      m.wrap_s = uint8_t(t.wrap_s), m.wrap_t = uint8_t(t.wrap_t);
    }
    kept_.push_back(m);
    return kept_of_[key] = uint32_t(kept_.size() - 1);
  }

  // usemtl NAME: its Kd becomes the albedo and its map_Kd (decoded once per path and wrap mode)
  // the texture; an unknown name keeps the current albedo and clears the texture.
  Status UseMaterial(const std::string& name) {
    const auto it = materials_.find(name);
    texture_ = -1;
    material_name_ = name;
    if (it == materials_.end()) return Status::Ok();
    albedo_ = it->second.kd;
    specular_ = {it->second.ks[0], it->second.ks[1], it->second.ks[2], it->second.ns};
    any_material_ = true;
    const std::string& map = it->second.map_kd;
    if (map.empty()) return Status::Ok();
    auto [known, fresh] = texture_of_.emplace(map + (it->second.clamp ? " (clamped)" : ""), -1);
    if (fresh) {
      // Past the limit a texture is not read at all, only warned about.
      Result<Texture> read = textures_.size() < kMaxObjTextures
                                 ? cache_.File(map)
                                 : Result<Texture>(IoError(map + ": one texture too many"));
      if (read.ok()) {
        if (it->second.clamp) read->wrap_s = read->wrap_t = Wrap::kClamp;
        known->second = int32_t(textures_.size());
        textures_.push_back(std::move(read).value());
        texture_path_.push_back(std::filesystem::path(map).filename().string());
      } else if (read.status().code() == StatusCode::kIoError) {
        m_.warnings.push_back(path_ + ": the diffuse texture " + map + " of material " + name +
                              (textures_.size() < kMaxObjTextures ? " cannot be read" : " is one too many") +
                              "; its Kd is the albedo");
      } else {
        return read.status();
      }
    }
    texture_ = known->second;
    return Status::Ok();
  }

  const std::string& path_;
  TextureCache cache_;  // each distinct file decoded once, under the load's texel budget
  RawMesh m_;
  size_t line_ = 0;
  std::map<std::string, Material> materials_;
  std::array<float, 3> albedo_;
  bool any_material_ = false, any_vertex_colour_ = false;
  std::vector<float> vertex_colour_;
  uint32_t object_ = 0;
  bool object_used_ = false;
  size_t lines_ = 0, points_ = 0, untextured_faces_ = 0;
  std::vector<float> texcoords_;  // 2 per vt
  std::vector<Texture> textures_;
  std::map<std::string, int32_t> texture_of_;  // by path; -1: missing (warned once)
  int32_t texture_ = -1;                       // the current material's
  std::vector<float> face_uv_;                 // 6 per face: image (s, t) per corner
  std::vector<int32_t> face_texture_;
  std::vector<uint32_t> poly_p_, poly_n_, poly_t_;  // the face being read
  // With keep_textures: the materials as faces use them, each face's, and the images kept.
  const bool keep_textures_;
  const bool material_specular_;
  const bool lightmap_uv_;
  std::array<float, 4> specular_ = {0, 0, 0, 1};  // the current material's Ks and Ns
  std::string material_name_ = "default";
  std::vector<SurfaceMaterial> kept_;
  std::map<std::tuple<std::string, std::array<float, 3>, int32_t>, uint32_t> kept_of_;
  std::map<const std::vector<uint8_t>*, int32_t> image_of_;
  std::vector<std::string> texture_path_;  // per texture: its file's name
  std::vector<uint32_t> face_material_;
};

}  // namespace

Result<RawMesh> ParseObj(const std::string& text, const std::string& path, const LoadOptions& options) {
  ObjParser parser(path, options);
  TextLexer lex(text);
  while (lex.NextLine()) PRT_RETURN_IF_ERROR(parser.Statement(lex.Token(), lex));
  return std::move(parser).Finish();
}

}  // namespace prt

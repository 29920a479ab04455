// glTF 2.0 (.gltf/.glb): our own reader. It validates the whole document before it indexes
// anything with it (buffers as long as they claim, views inside buffers, accessors inside views,
// indices below their vertex counts, nodes forming a forest, Draco payloads decoded within the
// counts their accessors promise), then flattens the default scene into one mesh: node transforms
// applied (normals by the inverse transpose, winding flipped under a mirroring transform),
// triangles, strips and fans, KHR_mesh_quantization's integer attributes, KHR_draco_mesh_compression.
// The albedo is each material's baseColorFactor times its baseColorTexture (KHR_texture_transform
// applied, the sampler's wrap modes), every image read here with the same checks as buffers:
// a local regular file of bounded size, a bufferView, or a data uri, each decoded once.
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "bounded_draco.h"  // prts_bounded_draco
#include "io/mesh_io.h"
#include "io/texture.h"

namespace prt {
namespace {

using nlohmann::json;

// The deepest node hierarchy accepted.
constexpr int kMaxNodeDepth = 256;
// The largest external buffer read.
constexpr uint64_t kMaxBufferBytes = uint64_t(4) << 30;
// A Draco primitive's accessors may claim any count; the payload must hold at least one byte per
// this many triangles (and points), a ratio no real mesh reaches (connectivity alone takes more
// than a bit per triangle), so that a small file cannot make Draco allocate for a huge mesh.
constexpr uint64_t kMaxDracoElementsPerByte = 16;

// The bytes of a base64 text; `ok` false on a malformed one.
std::string DecodeBase64(std::string_view text, bool& ok) {
  std::string out;
  out.reserve(text.size() / 4 * 3);
  uint32_t bits = 0;
  int count = 0;
  ok = true;
  for (char c : text) {
    int v;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    else if (c == '=')
      break;
    else {
      ok = false;
      return {};
    }
    bits = (bits << 6) | uint32_t(v);
    if (++count == 4) {
      out += char(bits >> 16), out += char(bits >> 8), out += char(bits);
      bits = 0, count = 0;
    }
  }
  if (count == 2) out += char(bits >> 4);
  if (count == 3) out += char(bits >> 10), out += char(bits >> 2);
  return out;
}

// A uri's percent-encoded bytes decoded (glTF uris are RFC 3986 references: "my%20texture.png").
std::string PercentDecoded(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    const auto hex = [](char c) {
      return c >= '0' && c <= '9'   ? c - '0'
             : c >= 'a' && c <= 'f' ? c - 'a' + 10
             : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                    : -1;
    };
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

uint32_t Le32(const std::string& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it

Mat4 Multiply(const Mat4& a, const Mat4& b) {
  Mat4 out{};
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) out[4 * c + r] += a[4 * k + r] * b[4 * c + k];
  return out;
}

constexpr Mat4 kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

// One texture of a material as the document names it: which, through which coordinates.
struct TextureUse {
  int32_t texture = -1;  // into the reader's textures
  uint64_t tex_coord = 0;
  // KHR_texture_transform as a 2x3 matrix on (u, v, 1); the identity without one.
  std::array<double, 6> transform = {1, 0, 0, 0, 1, 0};
};

// What a material's base colour is, resolved from the document.
struct BaseColour {
  std::string name;
  std::array<float, 3> factor = {1, 1, 1};
  TextureUse texture;  // its baseColorTexture
  // pbrMetallicRoughness's factors (glTF's defaults); a primitive without a material is a dielectric.
  float metallic = 1, roughness = 1;
  bool states_metallic = false;  // metallicFactor given (and above 0), not glTF's default
  TextureUse metal_rough;        // with LoadOptions::material_specular: its metallicRoughnessTexture
  // The texture coordinates its primitives are read with (one set per primitive): the base colour's,
  // or the metallic-roughness texture's when only it is sampled.
  uint64_t coordinates() const {
    return texture.texture < 0 && metal_rough.texture >= 0 ? metal_rough.tex_coord : texture.tex_coord;
  }
};

class GltfReader {
  struct View {
    uint64_t buffer, offset, length, stride;
  };
  struct Accessor {
    uint64_t count, component;
    int components, component_bytes;
    bool normalized;
    size_t view;
    uint64_t offset, stride;
  };

 public:
  GltfReader(std::string path, json doc, std::string bin, bool glb, const LoadOptions& options)
      : path_(std::move(path)),
        doc_(std::move(doc)),
        bin_(std::move(bin)),
        glb_(glb),
        textures_cache_(options.max_texture_texels),
        keep_textures_(options.keep_textures),
        material_specular_(options.material_specular),
        lightmap_uv_(options.lightmap_uv) {
    std::copy_n(options.default_albedo, 3, default_albedo_.begin());
    if (material_specular_) mesh_.specular_brdf = FileBrdf::kGgx;
  }

  // Every check, before anything is read through an index.
  Status Check() {
    if (!doc_.is_object()) return Bad("the JSON is not an object");
    PRT_RETURN_IF_ERROR(Version());
    PRT_RETURN_IF_ERROR(Buffers());
    PRT_RETURN_IF_ERROR(BufferViews());
    PRT_RETURN_IF_ERROR(Accessors());
    PRT_RETURN_IF_ERROR(Meshes());
    PRT_RETURN_IF_ERROR(Nodes());
    return Scenes();
  }

  // The default scene as one mesh (after Check).
  Result<RawMesh> Read() {
    PRT_RETURN_IF_ERROR(Materials());
    PRT_ASSIGN_OR_RETURN(const std::vector<uint64_t> roots, SceneRoots());
    for (uint64_t root : roots) PRT_RETURN_IF_ERROR(Visit(root, kIdentity));
    if (ignored_primitives_)
      mesh_.warnings.push_back(path_ + ": " + std::to_string(ignored_primitives_) +
                               " primitives of points or lines ignored: only triangles bake");
    if (!any_normals_missing_) {
      mesh_.corner_normal = mesh_.corner_position;
    } else {
      if (!mesh_.normals.empty())
        mesh_.warnings.push_back(path_ + ": some primitives have no normals; every normal is computed");
      mesh_.normals.clear();
    }
    if (untextured_)
      mesh_.warnings.push_back(
          path_ + ": " + std::to_string(untextured_) +
          " faces of textured materials have no texture coordinates; their baseColorFactor is the albedo");
    if (metallic_faces_)
      mesh_.warnings.push_back(path_ + ": " + std::to_string(metallic_faces_) +
                               " faces of materials with a metallicFactor above 0 bake as matte base colour; "
                               "--brdf material bakes them as authored");
    mesh_.object_names = {"gltf"};
    const auto any = [](const std::vector<int32_t>& textures) {
      return std::any_of(textures.begin(), textures.end(), [](int32_t t) { return t >= 0; });
    };
    if (material_specular_ && (any(face_texture_) || any(face_mr_texture_))) {
      // The metallic-roughness split texel by texel: a textured base colour or metalness moves both
      // the albedo and F0.
      std::vector<MetalRoughness> materials;
      for (const BaseColour& c : base_colour_) materials.push_back({c.factor, c.metallic, c.roughness});
      std::vector<uint32_t> material(face_material_.size());
      for (size_t f = 0; f < material.size(); ++f) material[f] = face_material_[f] / 2;
      BakeTextureSpecular(
          mesh_, {materials, material, face_texture_, face_mr_texture_, face_uv_, face_mr_uv_}, textures_);
    } else if (any(face_texture_)) {
      BakeTextureAlbedo(mesh_, face_uv_, face_texture_, textures_);
    }
    if (keep_textures_) PRT_RETURN_IF_ERROR(KeepTextures());
    return std::move(mesh_);
  }

 private:
  Status Bad(const std::string& what) const { return InvalidInput(path_ + ": " + what); }

  // The array `key` of `o` (absent: empty); fails unless it is an array of objects.
  Result<const json*> Array(const json& o, const char* key, const std::string& where) const {
    static const json kEmpty = json::array();
    if (!o.contains(key)) return &kEmpty;
    const json& a = o[key];
    if (!a.is_array()) return Bad(where + std::string(key) + " is not an array");
    for (const json& e : a)
      if (!e.is_object()) return Bad(where + std::string(key) + " holds something that is not an object");
    return &a;
  }
  Result<const json*> Array(const char* key) const { return Array(doc_, key, ""); }
  // A non-negative integer property (absent: `fallback`; required when fallback < 0).
  Result<uint64_t> Uint(const json& o, const char* key, int64_t fallback, const std::string& where) const {
    if (!o.contains(key)) {
      if (fallback < 0) return Bad(where + ": no " + key);
      return uint64_t(fallback);
    }
    const json& v = o[key];
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
      return Bad(where + ": " + key + " is not a non-negative integer");
    return v.get<uint64_t>();
  }
  // A required index into an array of `count` elements.
  Result<uint64_t> Index(const json& o, const char* key, size_t count, const std::string& where) const {
    PRT_ASSIGN_OR_RETURN(const uint64_t i, Uint(o, key, -1, where));
    if (i >= count)
      return Bad(where + ": " + key + " " + std::to_string(i) + " is out of range (" + std::to_string(count) +
                 ")");
    return i;
  }
  // `count` finite numbers at `key` (absent: `fallback`).
  template <size_t N>
  Result<std::array<double, N>> Numbers(const json& o, const char* key, std::array<double, N> fallback,
                                        const std::string& where) const {
    if (!o.contains(key)) return fallback;
    const json& a = o[key];
    if (!a.is_array() || a.size() != N)
      return Bad(where + ": " + key + " is not " + std::to_string(N) + " numbers");
    std::array<double, N> out;
    for (size_t i = 0; i < N; ++i) {
      if (!a[i].is_number() || !std::isfinite(a[i].get<double>()))
        return Bad(where + ": " + key + " holds something that is not a finite number");
      out[i] = a[i].get<double>();
    }
    return out;
  }
  // A local file a uri names, checked as a regular file of at most `max_bytes` before it is read.
  Result<std::string> ReadUri(const std::string& uri, uint64_t max_bytes, const std::string& where) const {
    if (uri.find("://") != std::string::npos) return Bad(where + ": only local files and data uris are read");
    const std::string file = (std::filesystem::path(path_).parent_path() / PercentDecoded(uri)).string();
    return ReadFile(file, max_bytes);
  }
  // The bytes of a data uri, base64 only.
  Result<std::string> DataUri(const std::string& uri, const std::string& where) const {
    const size_t comma = uri.find(',');
    if (comma == std::string::npos) return Bad(where + ": a data uri without data");
    if (comma < 7 || uri.compare(comma - 7, 7, ";base64") != 0)
      return Bad(where + ": a data uri that is not base64");
    bool ok = false;
    std::string bytes = DecodeBase64(std::string_view(uri).substr(comma + 1), ok);
    if (!ok) return Bad(where + ": its data uri is not valid base64");
    return bytes;
  }

  Status Version() {
    const json* asset = doc_.contains("asset") && doc_["asset"].is_object() ? &doc_["asset"] : nullptr;
    const std::string version = asset && asset->contains("version") && (*asset)["version"].is_string()
                                    ? (*asset)["version"].get<std::string>()
                                    : "";
    if (version.rfind("1.", 0) == 0 || (doc_.contains("buffers") && doc_["buffers"].is_object()))
      return Unsupported(path_ +
                         ": glTF 1.0 is not supported (only glTF 2.0): convert it, for example with "
                         "the Khronos glTF-Pipeline's gltf1to2 or Blender");
    if (version.rfind("2.", 0) != 0)
      return Bad("not a glTF 2.0 file (asset.version is " +
                 (version.empty() ? "missing" : "'" + version + "'") + ")");
    return Status::Ok();
  }

  Status Buffers() {
    PRT_ASSIGN_OR_RETURN(const json* buffers, Array("buffers"));
    for (size_t i = 0; i < buffers->size(); ++i) {
      const json& b = (*buffers)[i];
      const std::string where = "buffers[" + std::to_string(i) + "]";
      PRT_ASSIGN_OR_RETURN(const uint64_t length, Uint(b, "byteLength", -1, where));
      std::string bytes;
      if (!b.contains("uri")) {
        if (!glb_ || i != 0) return Bad(where + ": no uri");
        if (bin_.size() < length) return Bad(where + ": the BIN chunk is shorter than byteLength");
        bytes = std::move(bin_);
      } else {
        if (!b["uri"].is_string()) return Bad(where + ": uri is not a string");
        const std::string uri = b["uri"].get<std::string>();
        if (uri.rfind("data:", 0) == 0) {
          PRT_ASSIGN_OR_RETURN(bytes, DataUri(uri, where));
          if (bytes.size() < length) return Bad(where + ": its data uri is shorter than byteLength");
        } else {
          PRT_ASSIGN_OR_RETURN(bytes, ReadUri(uri, kMaxBufferBytes, where));
          if (bytes.size() < length) return Bad(where + ": " + uri + " is shorter than byteLength");
        }
      }
      buffer_length_.push_back(length);
      buffer_bytes_.push_back(std::move(bytes));
    }
    return Status::Ok();
  }

  Status BufferViews() {
    PRT_ASSIGN_OR_RETURN(const json* views, Array("bufferViews"));
    for (size_t i = 0; i < views->size(); ++i) {
      const json& v = (*views)[i];
      const std::string where = "bufferViews[" + std::to_string(i) + "]";
      PRT_ASSIGN_OR_RETURN(const uint64_t buffer, Index(v, "buffer", buffer_length_.size(), where));
      PRT_ASSIGN_OR_RETURN(const uint64_t offset, Uint(v, "byteOffset", 0, where));
      PRT_ASSIGN_OR_RETURN(const uint64_t length, Uint(v, "byteLength", -1, where));
      PRT_ASSIGN_OR_RETURN(const uint64_t stride, Uint(v, "byteStride", 0, where));
      if (offset > buffer_length_[buffer] || length > buffer_length_[buffer] - offset)
        return Bad(where + ": reaches past the end of buffer " + std::to_string(buffer));
      if (stride && (stride < 4 || stride > 252))
        return Bad(where + ": byteStride " + std::to_string(stride));
      views_.push_back({buffer, offset, length, stride});
    }
    return Status::Ok();
  }

  Status Accessors() {
    PRT_ASSIGN_OR_RETURN(const json* accessors, Array("accessors"));
    static const std::pair<const char*, int> kTypes[] = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4},
                                                         {"MAT2", 4},   {"MAT3", 9}, {"MAT4", 16}};
    for (size_t i = 0; i < accessors->size(); ++i) {
      const json& a = (*accessors)[i];
      const std::string where = "accessors[" + std::to_string(i) + "]";
      PRT_ASSIGN_OR_RETURN(const uint64_t component, Uint(a, "componentType", -1, where));
      int component_bytes = 0;
      if (component == 5120 || component == 5121) component_bytes = 1;
      if (component == 5122 || component == 5123) component_bytes = 2;
      if (component == 5125 || component == 5126) component_bytes = 4;
      if (!component_bytes) return Bad(where + ": componentType " + std::to_string(component));
      int components = 0;
      if (a.contains("type") && a["type"].is_string())
        for (const auto& [name, n] : kTypes)
          if (a["type"].get<std::string>() == name) components = n;
      if (!components) return Bad(where + ": no valid type");
      PRT_ASSIGN_OR_RETURN(const uint64_t count, Uint(a, "count", -1, where));
      if (a.contains("sparse")) return Unsupported(path_ + ": " + where + ": sparse accessors");
      const bool normalized =
          a.contains("normalized") && a["normalized"].is_boolean() && a["normalized"].get<bool>();
      Accessor acc{count, component, components, component_bytes, normalized, SIZE_MAX, 0, 0};
      if (a.contains("bufferView")) {
        PRT_ASSIGN_OR_RETURN(const uint64_t view, Index(a, "bufferView", views_.size(), where));
        PRT_ASSIGN_OR_RETURN(const uint64_t offset, Uint(a, "byteOffset", 0, where));
        const View& v = views_[view];
        const uint64_t element = uint64_t(component_bytes) * components;
        const uint64_t stride = v.stride ? v.stride : element;
        if (count && (offset > v.length || (count - 1) > (v.length - offset) / stride ||
                      offset + (count - 1) * stride + element > v.length))
          return Bad(where + ": " + std::to_string(count) + " elements do not fit in bufferView " +
                     std::to_string(view));
        acc.view = view, acc.offset = offset, acc.stride = stride;
      }
      accessors_.push_back(acc);
    }
    return Status::Ok();
  }

  static const json* DracoExtension(const json& prim) {
    if (prim.contains("extensions") && prim["extensions"].is_object() &&
        prim["extensions"].contains("KHR_draco_mesh_compression"))
      return &prim["extensions"]["KHR_draco_mesh_compression"];
    return nullptr;
  }

  Status Meshes() {
    PRT_ASSIGN_OR_RETURN(const json* meshes, Array("meshes"));
    PRT_ASSIGN_OR_RETURN(const json* materials, Array("materials"));
    for (size_t m = 0; m < meshes->size(); ++m) {
      const json& mesh = (*meshes)[m];
      if (!mesh.contains("primitives") || !mesh["primitives"].is_array())
        return Bad("meshes[" + std::to_string(m) + "]: no primitives");
      const json& primitives = mesh["primitives"];
      for (size_t p = 0; p < primitives.size(); ++p) {
        const json& prim = primitives[p];
        const std::string where = "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]";
        if (!prim.is_object() || !prim.contains("attributes") || !prim["attributes"].is_object())
          return Bad(where + ": no attributes");
        uint64_t vertices = UINT64_MAX;
        for (const auto& [name, value] : prim["attributes"].items()) {
          if (!value.is_number_unsigned() || value.get<uint64_t>() >= accessors_.size())
            return Bad(where + ": attribute " + name + " names no accessor");
          const uint64_t count = accessors_[value.get<uint64_t>()].count;
          if (vertices != UINT64_MAX && count != vertices)
            return Bad(where + ": its attributes differ in count");
          vertices = count;
        }
        if (!prim["attributes"].contains("POSITION")) return Bad(where + ": no POSITION");
        if (vertices > UINT32_MAX) return Bad(where + ": more than 2^32 vertices");
        PRT_ASSIGN_OR_RETURN(const uint64_t mode, Uint(prim, "mode", 4, where));
        if (mode > 6) return Bad(where + ": mode " + std::to_string(mode));
        const json* draco = DracoExtension(prim);
        if (draco) {
          if (!draco->is_object()) return Bad(where + ": a malformed Draco extension");
          PRT_RETURN_IF_ERROR(Index(*draco, "bufferView", views_.size(), where + " (Draco)").status());
          if (!draco->contains("attributes") || !(*draco)["attributes"].is_object())
            return Bad(where + ": the Draco extension names no attributes");
          for (const auto& [name, value] : (*draco)["attributes"].items())
            if (!value.is_number_unsigned() || value.get<uint64_t>() > 255)
              return Bad(where + ": Draco attribute " + name + " has no valid id");
          PRT_RETURN_IF_ERROR(DracoPayload(prim, *draco, vertices, where));
        }
        if (prim.contains("indices")) {
          PRT_ASSIGN_OR_RETURN(const uint64_t i, Index(prim, "indices", accessors_.size(), where));
          const Accessor& idx = accessors_[i];
          if (idx.components != 1 ||
              (idx.component != 5121 && idx.component != 5123 && idx.component != 5125))
            return Bad(where + ": indices are not unsigned scalars");
          if (!draco) PRT_RETURN_IF_ERROR(IndicesBelow(idx, vertices, where));
        }
        if (prim.contains("material"))
          PRT_RETURN_IF_ERROR(Index(prim, "material", materials->size(), where).status());
      }
    }
    mesh_count_ = meshes->size();
    return Status::Ok();
  }

  // Decodes the Draco payload of a primitive within the counts its accessors promise, each
  // attribute the extension names with the components its accessor has; kept for reading. A
  // bufferView decoded for one primitive fills exactly its accessors, so another primitive
  // sharing it must use the same.
  Status DracoPayload(const json& prim, const json& draco, uint64_t vertices, const std::string& where) {
    const uint64_t view_index = draco["bufferView"].get<uint64_t>();
    if (!prim.contains("indices"))
      return Unsupported(path_ + ": " + where + ": a Draco primitive without indices");
    PRT_ASSIGN_OR_RETURN(const uint64_t indices, Index(prim, "indices", accessors_.size(), where));
    std::string used = std::to_string(indices);
    for (const auto& [name, value] : prim["attributes"].items()) used += "," + name + "=" + value.dump();
    if (const auto [it, fresh] = draco_users_.emplace(view_index, used); !fresh) {
      if (it->second != used)
        return Bad(where + ": shares Draco bufferView " + std::to_string(view_index) +
                   " with a primitive of other accessors");
      return Status::Ok();
    }
    const View& view = views_[view_index];
    const uint64_t index_count = accessors_[indices].count;
    if (index_count == 0 || index_count % 3)
      return Bad(where + ": " + std::to_string(index_count) + " indices are no triangles");
    const uint64_t faces = index_count / 3;
    if (faces > kMaxDracoElementsPerByte * view.length || vertices > kMaxDracoElementsPerByte * view.length)
      return Bad(where + ": its accessors claim " + std::to_string(faces) + " triangles and " +
                 std::to_string(vertices) + " vertices for " + std::to_string(view.length) +
                 " bytes of Draco data");
    std::map<uint32_t, int> expected;  // unique id -> the components its accessor has
    for (const auto& [name, value] : draco["attributes"].items()) {
      const json& accessor = prim["attributes"].contains(name) ? prim["attributes"][name] : json();
      if (accessor.is_null())
        return Bad(where + ": Draco attribute " + name + " is no attribute of the primitive");
      expected[value.get<uint32_t>()] = accessors_[accessor.get<uint64_t>()].components;
    }
    draco_bounds::Limits limits;
    limits.faces = uint32_t(faces);
    limits.points = uint32_t(vertices);
    limits.attribute_connectivities = uint32_t(expected.size());
    limits.allow_metadata = true;
    limits.promised_by = "its accessors";
    limits.attributes = [&](const draco::PointCloud& pc) -> std::string {
      if (pc.num_attributes() != int32_t(expected.size()))
        return std::to_string(pc.num_attributes()) + " Draco attributes where the extension names " +
               std::to_string(expected.size());
      for (const auto& [id, components] : expected) {
        const draco::PointAttribute* a = pc.GetAttributeByUniqueId(id);
        if (!a) return "no Draco attribute has id " + std::to_string(id);
        if (a->num_components() != components)
          return "Draco attribute " + std::to_string(id) + " has " + std::to_string(a->num_components()) +
                 " components where its accessor has " + std::to_string(components);
      }
      return {};
    };
    const std::string& buffer = buffer_bytes_[view.buffer];
    Result<std::unique_ptr<draco::Mesh>> mesh = draco_bounds::DecodeMesh(
        {reinterpret_cast<const uint8_t*>(buffer.data()) + view.offset, size_t(view.length)}, limits);
    if (!mesh.ok())
      return Status(mesh.status().code(), path_ + ": " + where + ": " + mesh.status().message());
    draco_meshes_[view_index] = std::move(mesh).value();
    return Status::Ok();
  }

  // Every index of `idx` below `vertices`.
  Status IndicesBelow(const Accessor& idx, uint64_t vertices, const std::string& where) const {
    if (idx.view == SIZE_MAX) return Status::Ok();  // all zeros
    const View& v = views_[idx.view];
    const std::string& bytes = buffer_bytes_[v.buffer];
    for (uint64_t k = 0; k < idx.count; ++k) {
      const uint64_t at = v.offset + idx.offset + k * idx.stride;
      uint32_t value = 0;
      std::memcpy(&value, bytes.data() + at, size_t(idx.component_bytes));
      if (value >= vertices)
        return Bad(where + ": index " + std::to_string(k) + " is " + std::to_string(value) + ", past its " +
                   std::to_string(vertices) + " vertices");
    }
    return Status::Ok();
  }

  Status Nodes() {
    PRT_ASSIGN_OR_RETURN(const json* nodes, Array("nodes"));
    node_count_ = nodes->size();
    children_.resize(node_count_);
    for (size_t i = 0; i < node_count_; ++i) {
      const json& n = (*nodes)[i];
      const std::string where = "nodes[" + std::to_string(i) + "]";
      if (n.contains("mesh")) PRT_RETURN_IF_ERROR(Index(n, "mesh", mesh_count_, where).status());
      PRT_RETURN_IF_ERROR(LocalTransform(n, where).status());
      if (!n.contains("children")) continue;
      if (!n["children"].is_array()) return Bad(where + ": children is not an array");
      for (const json& c : n["children"]) {
        if (!c.is_number_unsigned() || c.get<uint64_t>() >= node_count_)
          return Bad(where + ": a child that is no node");
        children_[i].push_back(c.get<uint32_t>());
      }
    }
    // Every node has at most one parent and no node is its own ancestor: the hierarchy is a forest.
    parents_.assign(node_count_, 0);
    for (const auto& list : children_)
      for (uint32_t c : list)
        if (++parents_[c] > 1) return Bad("node " + std::to_string(c) + " has more than one parent");
    std::vector<int> depth(node_count_, -1);
    for (size_t root = 0; root < node_count_; ++root) {
      if (parents_[root]) continue;
      std::vector<std::pair<uint32_t, int>> stack = {{uint32_t(root), 0}};
      while (!stack.empty()) {
        const auto [n, d] = stack.back();
        stack.pop_back();
        if (d > kMaxNodeDepth)
          return Bad("the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth));
        depth[n] = d;
        for (uint32_t c : children_[n]) stack.push_back({c, d + 1});
      }
    }
    for (size_t i = 0; i < node_count_; ++i)
      if (depth[i] < 0) return Bad("node " + std::to_string(i) + " is its own ancestor");
    return Status::Ok();
  }

  Status Scenes() {
    PRT_ASSIGN_OR_RETURN(const json* scenes, Array("scenes"));
    for (size_t s = 0; s < scenes->size(); ++s) {
      const json& scene = (*scenes)[s];
      if (!scene.contains("nodes")) continue;
      if (!scene["nodes"].is_array()) return Bad("scenes[" + std::to_string(s) + "]: nodes is not an array");
      for (const json& n : scene["nodes"])
        if (!n.is_number_unsigned() || n.get<uint64_t>() >= node_count_)
          return Bad("scenes[" + std::to_string(s) + "]: a node that is no node");
    }
    if (doc_.contains("scene"))
      PRT_RETURN_IF_ERROR(Index(doc_, "scene", scenes->size(), "the document").status());
    return Status::Ok();
  }

  // The node's own transform: its matrix, or translation * rotation * scale.
  Result<Mat4> LocalTransform(const json& n, const std::string& where) const {
    if (n.contains("matrix")) {
      PRT_ASSIGN_OR_RETURN(const auto m, (Numbers<16>(n, "matrix", {}, where)));
      Mat4 out;
      std::copy(m.begin(), m.end(), out.begin());
      return out;
    }
    PRT_ASSIGN_OR_RETURN(const auto t, (Numbers<3>(n, "translation", {0, 0, 0}, where)));
    PRT_ASSIGN_OR_RETURN(const auto q, (Numbers<4>(n, "rotation", {0, 0, 0, 1}, where)));
    PRT_ASSIGN_OR_RETURN(const auto s, (Numbers<3>(n, "scale", {1, 1, 1}, where)));
    const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double x = len > 0 ? q[0] / len : 0, y = len > 0 ? q[1] / len : 0, z = len > 0 ? q[2] / len : 0,
                 w = len > 0 ? q[3] / len : 1;
    // The rotation's columns, each scaled.
    const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                         2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                         2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
    Mat4 out = kIdentity;
    for (int c = 0; c < 3; ++c)
      for (int row = 0; row < 3; ++row) out[4 * c + row] = r[3 * c + row] * s[c];
    for (int row = 0; row < 3; ++row) out[12 + row] = t[row];
    return out;
  }

  Result<std::vector<uint64_t>> SceneRoots() const {
    const json& scenes = doc_.contains("scenes") ? doc_["scenes"] : json::array();
    std::vector<uint64_t> roots;
    if (!scenes.empty()) {
      const json& scene = scenes[doc_.contains("scene") ? doc_["scene"].get<size_t>() : 0];
      if (scene.contains("nodes"))
        for (const json& n : scene["nodes"]) roots.push_back(n.get<uint64_t>());
    } else {
      for (size_t i = 0; i < node_count_; ++i)
        if (!parents_[i]) roots.push_back(i);
    }
    if (roots.empty()) return Bad("the scene holds no nodes");
    return roots;
  }

  Status Visit(uint64_t node, const Mat4& parent) {
    const json& n = doc_["nodes"][node];
    PRT_ASSIGN_OR_RETURN(const Mat4 local, LocalTransform(n, "nodes[" + std::to_string(node) + "]"));
    const Mat4 world = Multiply(parent, local);
    if (n.contains("mesh")) {
      const json& primitives = doc_["meshes"][n["mesh"].get<size_t>()]["primitives"];
      for (size_t p = 0; p < primitives.size(); ++p)
        PRT_RETURN_IF_ERROR(AddPrimitive(
            primitives[p], world,
            "meshes[" + std::to_string(n["mesh"].get<size_t>()) + "].primitives[" + std::to_string(p) + "]"));
    }
    for (uint32_t c : children_[node]) PRT_RETURN_IF_ERROR(Visit(c, world));
    return Status::Ok();
  }

  // Accessor `a` as floats, `components` per element (glTF's normalized integers mapped to [0, 1]
  // or [-1, 1], other integers as they are).
  std::vector<float> Floats(const Accessor& a) const {
    std::vector<float> out(size_t(a.count) * size_t(a.components), 0.0f);
    if (a.view == SIZE_MAX) return out;
    const View& v = views_[a.view];
    const uint8_t* base =
        reinterpret_cast<const uint8_t*>(buffer_bytes_[v.buffer].data()) + v.offset + a.offset;
    for (uint64_t i = 0; i < a.count; ++i)
      for (int c = 0; c < a.components; ++c) {
        const uint8_t* p = base + i * a.stride + size_t(c) * size_t(a.component_bytes);
        double x = 0;
        switch (a.component) {
          case 5120:
            x = a.normalized ? std::max(int8_t(*p) / 127.0, -1.0) : int8_t(*p);
            break;
          case 5121:
            x = a.normalized ? *p / 255.0 : *p;
            break;
          case 5122: {
            int16_t s;
            std::memcpy(&s, p, 2);
            x = a.normalized ? std::max(s / 32767.0, -1.0) : s;
            break;
          }
          case 5123: {
            uint16_t s;
            std::memcpy(&s, p, 2);
            x = a.normalized ? s / 65535.0 : s;
            break;
          }
          case 5125: {
            uint32_t s;
            std::memcpy(&s, p, 4);
            x = s;
            break;
          }
          default: {
            float f;
            std::memcpy(&f, p, 4);
            x = f;
          }
        }
        out[size_t(i) * size_t(a.components) + size_t(c)] = float(x);
      }
    return out;
  }
  std::vector<uint32_t> Indices(const Accessor& a) const {
    std::vector<uint32_t> out(size_t(a.count), 0);
    if (a.view == SIZE_MAX) return out;
    const View& v = views_[a.view];
    const uint8_t* base =
        reinterpret_cast<const uint8_t*>(buffer_bytes_[v.buffer].data()) + v.offset + a.offset;
    for (uint64_t i = 0; i < a.count; ++i)
      std::memcpy(&out[size_t(i)], base + i * a.stride, size_t(a.component_bytes));
    return out;
  }

  // One primitive's vertex attribute `name` (absent: empty), `components` floats per vertex, and
  // its triangles as corner indices; from the Draco payload when the primitive has one.
  struct Primitive {
    std::vector<float> positions, normals, uv;
    std::vector<float> lightmap;  // with LoadOptions::lightmap_uv: TEXCOORD_1, else TEXCOORD_0
    std::vector<uint32_t> corners;
  };
  Result<Primitive> ReadPrimitive(const json& prim, uint64_t tex_coord, const std::string& where) {
    Primitive out;
    const json& attributes = prim["attributes"];
    const std::string uv_name = "TEXCOORD_" + std::to_string(tex_coord);
    if (const json* draco = DracoExtension(prim)) {
      const draco::Mesh& mesh = *draco_meshes_.at((*draco)["bufferView"].get<uint64_t>());
      const auto read = [&](const char* name, int components, std::vector<float>& into) {
        if (!(*draco)["attributes"].contains(name)) return;
        const draco::PointAttribute* a =
            mesh.GetAttributeByUniqueId((*draco)["attributes"][name].get<uint32_t>());
        if (!a || a->num_components() != components) return;
        into.resize(size_t(mesh.num_points()) * size_t(components));
        for (uint32_t p = 0; p < mesh.num_points(); ++p)
          a->ConvertValue<float>(a->mapped_index(draco::PointIndex(p)), int8_t(components),
                                 &into[size_t(p) * size_t(components)]);
      };
      read("POSITION", 3, out.positions);
      read("NORMAL", 3, out.normals);
      read(uv_name.c_str(), 2, out.uv);
      if (lightmap_uv_)
        read((*draco)["attributes"].contains("TEXCOORD_1") ? "TEXCOORD_1" : "TEXCOORD_0", 2, out.lightmap);
      if (out.positions.empty()) return Bad(where + ": its Draco payload has no 3D POSITION");
      for (uint32_t f = 0; f < mesh.num_faces(); ++f)
        for (int k = 0; k < 3; ++k) out.corners.push_back(mesh.face(draco::FaceIndex(f))[k].value());
      return out;
    }
    const auto read = [&](const std::string& name, int components, std::vector<float>& into) -> Status {
      if (!attributes.contains(name)) return Status::Ok();
      const Accessor& a = accessors_[attributes[name].get<size_t>()];
      if (a.components != components)
        return Bad(where + ": " + name + " has " + std::to_string(a.components) + " components, not " +
                   std::to_string(components));
      into = Floats(a);
      return Status::Ok();
    };
    PRT_RETURN_IF_ERROR(read("POSITION", 3, out.positions));
    PRT_RETURN_IF_ERROR(read("NORMAL", 3, out.normals));
    PRT_RETURN_IF_ERROR(read(uv_name, 2, out.uv));
    if (lightmap_uv_)
      PRT_RETURN_IF_ERROR(
          read(attributes.contains("TEXCOORD_1") ? "TEXCOORD_1" : "TEXCOORD_0", 2, out.lightmap));
    const uint32_t vertices = uint32_t(out.positions.size() / 3);
    std::vector<uint32_t> order;
    if (prim.contains("indices")) {
      order = Indices(accessors_[prim["indices"].get<size_t>()]);
    } else {
      order.resize(vertices);
      for (uint32_t i = 0; i < vertices; ++i) order[i] = i;
    }
    const uint64_t mode = prim.contains("mode") ? prim["mode"].get<uint64_t>() : 4;
    if (mode == 4) {
      for (size_t i = 0; i + 2 < order.size(); i += 3)
        out.corners.insert(out.corners.end(), {order[i], order[i + 1], order[i + 2]});
    } else if (mode == 5) {  // strip: every other triangle turned back to the strip's orientation
      for (size_t i = 0; i + 2 < order.size(); ++i)
        out.corners.insert(out.corners.end(),
                           i % 2 ? std::initializer_list<uint32_t>{order[i + 1], order[i], order[i + 2]}
                                 : std::initializer_list<uint32_t>{order[i], order[i + 1], order[i + 2]});
    } else if (mode == 6) {  // fan
      for (size_t i = 1; i + 1 < order.size(); ++i)
        out.corners.insert(out.corners.end(), {order[0], order[i], order[i + 1]});
    }
    return out;
  }

  Status AddPrimitive(const json& prim, const Mat4& m, const std::string& where) {
    const uint64_t mode = prim.contains("mode") ? prim["mode"].get<uint64_t>() : 4;
    if (mode < 4) {
      ++ignored_primitives_;
      return Status::Ok();
    }
    const size_t material =
        prim.contains("material") ? prim["material"].get<size_t>() : base_colour_.size() - 1;
    const BaseColour& colour = base_colour_[material];
    PRT_ASSIGN_OR_RETURN(Primitive p, ReadPrimitive(prim, colour.coordinates(), where));
    const size_t base = mesh_.positions.size() / 3, count = p.positions.size() / 3;
    // Points by M; normals by the inverse transpose of its 3x3 part A: the cofactor matrix, which
    // is det(A) A^-T, the determinant's scale and sign removed by normalising (a mirroring M turns the
    // winding around instead). c below is the adjugate, row-major, det(A)
    // A^-1, so the cofactor matrix is read down its columns.
    const double c[9] = {m[5] * m[10] - m[6] * m[9], m[6] * m[8] - m[4] * m[10], m[4] * m[9] - m[5] * m[8],
                         m[2] * m[9] - m[1] * m[10], m[0] * m[10] - m[2] * m[8], m[1] * m[8] - m[0] * m[9],
                         m[1] * m[6] - m[2] * m[5],  m[2] * m[4] - m[0] * m[6],  m[0] * m[5] - m[1] * m[4]};
    const double det = m[0] * c[0] + m[4] * c[3] + m[8] * c[6];
    for (size_t v = 0; v < count; ++v) {
      const float* q = &p.positions[3 * v];
      for (int row = 0; row < 3; ++row)
        mesh_.positions.push_back(float(m[row] * q[0] + m[4 + row] * q[1] + m[8 + row] * q[2] + m[12 + row]));
    }
    if (p.normals.empty()) {
      any_normals_missing_ = true;
    } else {
      mesh_.normals.resize(3 * base, 0.0f);  // earlier primitives without normals (computed anyway)
      for (size_t v = 0; v < count; ++v) {
        const float* q = &p.normals[3 * v];
        double n[3];
        for (int row = 0; row < 3; ++row)
          n[row] = c[row] * q[0] + c[3 + row] * q[1] + c[6 + row] * q[2];  // c holds the adjugate
        const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) * (det < 0 ? -1 : 1);
        for (double x : n) mesh_.normals.push_back(len != 0 ? float(x / len) : 0.0f);
      }
    }
    const bool textured = colour.texture.texture >= 0 && !p.uv.empty();
    const bool mr_textured = material_specular_ && colour.metal_rough.texture >= 0 && !p.uv.empty();
    untextured_ += colour.texture.texture >= 0 && p.uv.empty() ? p.corners.size() / 3 : 0;
    metallic_faces_ += !material_specular_ && colour.states_metallic ? p.corners.size() / 3 : 0;
    for (size_t f = 0; f + 2 < p.corners.size(); f += 3) {
      uint32_t k[3] = {p.corners[f], p.corners[f + 1], p.corners[f + 2]};
      if (det < 0) std::swap(k[1], k[2]);
      for (uint32_t corner : k) {
        if (corner >= count)
          return Bad(where + ": a triangle names vertex " + std::to_string(corner) + " of " +
                     std::to_string(count));
        mesh_.corner_position.push_back(uint32_t(base + corner));
        if (lightmap_uv_) {
          const bool has = p.lightmap.size() == 2 * count;
          for (int a = 0; a < 2; ++a)
            mesh_.corner_lightmap.push_back(has ? p.lightmap[2 * corner + size_t(a)] : -1.0f);
        }
      }
      if (material_specular_) {
        // glTF's metallic-roughness split: the diffuse albedo is what the metal share leaves, and
        // F0 blends the dielectric 0.04 towards the base colour.
        const float metal = colour.metallic;
        for (int a = 0; a < 3; ++a) mesh_.face_albedo.push_back(colour.factor[size_t(a)] * (1 - metal));
        for (int a = 0; a < 3; ++a)
          mesh_.face_specular.push_back(0.04f * (1 - metal) + colour.factor[size_t(a)] * metal);
        mesh_.face_specular.push_back(colour.roughness);
      } else {
        mesh_.face_albedo.insert(mesh_.face_albedo.end(), colour.factor.begin(), colour.factor.end());
      }
      face_texture_.push_back(textured ? colour.texture.texture : -1);
      // A face of a textured material without coordinates keeps the material's colour alone.
      face_material_.push_back(uint32_t(2 * material + (colour.texture.texture >= 0 && !textured)));
      if (material_specular_) face_mr_texture_.push_back(mr_textured ? colour.metal_rough.texture : -1);
      for (uint32_t corner : k) {
        PRT_RETURN_IF_ERROR(
            AddImageCoordinates(p, corner, textured, colour.texture.transform, face_uv_, where));
        if (material_specular_)
          PRT_RETURN_IF_ERROR(
              AddImageCoordinates(p, corner, mr_textured, colour.metal_rough.transform, face_mr_uv_, where));
      }
    }
    return Status::Ok();
  }

  // Corner `corner`'s image coordinates through `transform` onto `out` (0, 0 when not `textured`).
  Status AddImageCoordinates(const Primitive& p, uint32_t corner, bool textured,
                             const std::array<double, 6>& x, std::vector<float>& out,
                             const std::string& where) const {
    double u = 0, v = 0;
    if (textured) {
      const double s = p.uv[2 * corner], t = p.uv[2 * corner + 1];
      u = x[0] * s + x[1] * t + x[2], v = x[3] * s + x[4] * t + x[5];
      if (!std::isfinite(u) || !std::isfinite(v))
        return Bad(where + ": a texture coordinate is NaN or infinite");
    }
    out.push_back(float(u)), out.push_back(float(v));
    return Status::Ok();
  }

  // The materials and images as they are, for a bake that keeps its textures: material i of the
  // document is scene materials 2i (as given) and 2i + 1 (its faces without texture coordinates,
  // its colour alone); the images are the decoded textures' own bytes, each once.
  Status KeepTextures() {
    std::map<const std::vector<uint8_t>*, int32_t> image_of;
    std::vector<SurfaceMaterial> materials;
    for (size_t i = 0; i < base_colour_.size(); ++i) {
      const BaseColour& c = base_colour_[i];
      SurfaceMaterial m;
      m.name = i + 1 < base_colour_.size() ? c.name : "default";
      m.base_colour = c.factor;
      // Taking the specular, the base colour a runtime multiplies in is the diffuse part alone:
      // base (1 - metallic). Faces without texture coordinates take the factors.
      const bool metal = material_specular_ && (c.metallic > 0 || c.metal_rough.texture >= 0);
      SurfaceMaterial plain = m;
      if (metal)
        for (float& f : plain.base_colour) f *= 1 - c.metallic;
      if (c.texture.texture >= 0) {
        const Texture& t = textures_[size_t(c.texture.texture)];
        m.wrap_s = uint8_t(t.wrap_s), m.wrap_t = uint8_t(t.wrap_t);
        if (metal) {
          const Texture* metal_rough =
              c.metal_rough.texture >= 0 ? &textures_[size_t(c.metal_rough.texture)] : nullptr;
          Result<std::vector<uint8_t>> diffuse =
              DiffuseImage(t, metal_rough, c.texture.transform, c.metal_rough.transform, c.metallic);
          if (!diffuse.ok())
            return Bad("materials[" + std::to_string(i) + "]: " + diffuse.status().message());
          m.image = int32_t(mesh_.images.size());
          mesh_.images.push_back(
              {c.name + " (diffuse: base colour x (1 - metallic))", std::move(diffuse).value()});
        } else {
          const auto [it, fresh] = image_of.emplace(t.encoded.get(), int32_t(mesh_.images.size()));
          if (fresh) mesh_.images.push_back({"image " + std::to_string(it->second), *t.encoded});
          m.image = it->second;
        }
      } else if (metal) {
        m.base_colour = plain.base_colour;
        if (c.metal_rough.texture >= 0)
          mesh_.warnings.push_back(
              path_ + ": " + c.name +
              " has a metallicRoughnessTexture but no baseColorTexture; with kept textures "
              "its diffuse part takes its metallicFactor");
      }
      materials.push_back(m);
      materials.push_back(plain);
    }
    mesh_.materials = std::move(materials);
    mesh_.face_material = std::move(face_material_);
    mesh_.corner_uv = face_uv_;
    return Status::Ok();
  }

  // Each material's base colour, and the load's default albedo last for primitives without one; its
  // texture read and decoded (once per distinct image) unless it cannot be, which is warned about.
  Status Materials() {
    PRT_ASSIGN_OR_RETURN(const json* materials, Array("materials"));
    PRT_ASSIGN_OR_RETURN(const json* textures, Array("textures"));
    PRT_ASSIGN_OR_RETURN(const json* images, Array("images"));
    PRT_ASSIGN_OR_RETURN(const json* samplers, Array("samplers"));
    DecodedTextures decoded;
    for (size_t i = 0; i < materials->size(); ++i) {
      const json& mat = (*materials)[i];
      const std::string where = "materials[" + std::to_string(i) + "]";
      BaseColour colour;
      colour.name = mat.contains("name") && mat["name"].is_string() ? mat["name"].get<std::string>()
                                                                    : "material " + std::to_string(i);
      const json* pbr = mat.contains("pbrMetallicRoughness") && mat["pbrMetallicRoughness"].is_object()
                            ? &mat["pbrMetallicRoughness"]
                            : nullptr;
      if (pbr) {
        PRT_ASSIGN_OR_RETURN(const auto f, (Numbers<4>(*pbr, "baseColorFactor", {1, 1, 1, 1}, where)));
        for (int a = 0; a < 3; ++a) colour.factor[a] = float(std::clamp(f[a], 0.0, 1.0));
        const auto factor = [&](const char* key) -> Result<double> {
          if (!pbr->contains(key)) return 1.0;
          const json& v = (*pbr)[key];
          if (!v.is_number() || !std::isfinite(v.get<double>()))
            return Bad(where + ".pbrMetallicRoughness: " + key + " is not a finite number");
          return std::clamp(v.get<double>(), 0.0, 1.0);
        };
        PRT_ASSIGN_OR_RETURN(const double metallic, factor("metallicFactor"));
        PRT_ASSIGN_OR_RETURN(const double roughness, factor("roughnessFactor"));
        colour.metallic = float(metallic);
        colour.roughness = float(roughness);
        colour.states_metallic = pbr->contains("metallicFactor") && metallic > 0;
      }
      if (pbr && pbr->contains("baseColorTexture") && (*pbr)["baseColorTexture"].is_object()) {
        PRT_ASSIGN_OR_RETURN(
            colour.texture, ReadTextureUse((*pbr)["baseColorTexture"], where, "baseColorTexture", *textures,
                                           *images, *samplers, decoded, "its baseColorFactor is the albedo"));
      }
      if (material_specular_ && pbr && pbr->contains("metallicRoughnessTexture") &&
          (*pbr)["metallicRoughnessTexture"].is_object()) {
        PRT_ASSIGN_OR_RETURN(
            colour.metal_rough,
            ReadTextureUse((*pbr)["metallicRoughnessTexture"], where, "metallicRoughnessTexture", *textures,
                           *images, *samplers, decoded,
                           "its metallicFactor and roughnessFactor are the specular"));
        // One set of coordinates per primitive is read: the base colour's, when both are textured.
        if (colour.metal_rough.texture >= 0 && colour.texture.texture >= 0 &&
            colour.metal_rough.tex_coord != colour.texture.tex_coord) {
          mesh_.warnings.push_back(path_ + ": " + where +
                                   "'s metallicRoughnessTexture uses other texture coordinates than its "
                                   "baseColorTexture and is not sampled; its factors are the specular");
          colour.metal_rough.texture = -1;
        }
      }
      base_colour_.push_back(colour);
    }
    BaseColour none;  // a primitive without a material: the load's default albedo, a rough dielectric
    none.factor = default_albedo_;
    none.metallic = 0;
    base_colour_.push_back(none);
    return Status::Ok();
  }

  // A material's texture `info` (its `key`, in `where`): the texture, decoded once per image and wrap
  // modes into `decoded`, its coordinates and KHR_texture_transform. An image that cannot be read is
  // warned about with `fallback` (the texture is then -1); a malformed one fails.
  using DecodedTextures = std::map<std::tuple<uint64_t, Wrap, Wrap>, int32_t>;  // (image, wraps) -> texture
  Result<TextureUse> ReadTextureUse(const json& info, const std::string& where, const char* key,
                                    const json& textures, const json& images, const json& samplers,
                                    DecodedTextures& decoded, const char* fallback) {
    TextureUse use;
    PRT_ASSIGN_OR_RETURN(const uint64_t t, Index(info, "index", textures.size(), where + "." + key));
    PRT_ASSIGN_OR_RETURN(use.tex_coord, Uint(info, "texCoord", 0, where));
    if (info.contains("extensions") && info["extensions"].is_object() &&
        info["extensions"].contains("KHR_texture_transform")) {
      const json& x = info["extensions"]["KHR_texture_transform"];
      if (!x.is_object()) return Bad(where + ": a malformed KHR_texture_transform");
      PRT_ASSIGN_OR_RETURN(const auto offset, (Numbers<2>(x, "offset", {0, 0}, where)));
      PRT_ASSIGN_OR_RETURN(const auto scale, (Numbers<2>(x, "scale", {1, 1}, where)));
      const double rotation =
          x.contains("rotation") && x["rotation"].is_number() ? x["rotation"].get<double>() : 0.0;
      if (!std::isfinite(rotation)) return Bad(where + ": KHR_texture_transform's rotation is not finite");
      PRT_ASSIGN_OR_RETURN(use.tex_coord, Uint(x, "texCoord", int64_t(use.tex_coord), where));
      // uv' = T R S uv with R = [cos sin; -sin cos] (the extension's definition).
      const double cr = std::cos(rotation), sr = std::sin(rotation);
      use.transform = {cr * scale[0], sr * scale[1], offset[0], -sr * scale[0], cr * scale[1], offset[1]};
    }
    const json& texture = textures[t];
    const std::string tex_where = "textures[" + std::to_string(t) + "]";
    if (!texture.contains("source")) return use;
    PRT_ASSIGN_OR_RETURN(const uint64_t image, Index(texture, "source", images.size(), tex_where));
    Wrap wrap_s = Wrap::kRepeat, wrap_t = Wrap::kRepeat;
    if (texture.contains("sampler")) {
      PRT_ASSIGN_OR_RETURN(const uint64_t sampler, Index(texture, "sampler", samplers.size(), tex_where));
      const auto wrap = [&](const char* mode_key) -> Result<Wrap> {
        PRT_ASSIGN_OR_RETURN(const uint64_t mode, Uint(samplers[sampler], mode_key, 10497,
                                                       "samplers[" + std::to_string(sampler) + "]"));
        return mode == 33071 ? Wrap::kClamp : mode == 33648 ? Wrap::kMirror : Wrap::kRepeat;
      };
      PRT_ASSIGN_OR_RETURN(wrap_s, wrap("wrapS"));
      PRT_ASSIGN_OR_RETURN(wrap_t, wrap("wrapT"));
    }
    const auto found = std::tuple{image, wrap_s, wrap_t};
    if (const auto it = decoded.find(found); it != decoded.end()) {
      use.texture = it->second;
      return use;
    }
    const std::string name = path_ + ": " + where + "'s " + key;
    Result<Texture> read = Image(images[image], "images[" + std::to_string(image) + "]", name);
    if (read.ok()) {
      read->wrap_s = wrap_s, read->wrap_t = wrap_t;
      use.texture = decoded[found] = int32_t(textures_.size());
      textures_.push_back(std::move(read).value());
    } else if (read.status().code() == StatusCode::kIoError) {
      mesh_.warnings.push_back(read.status().message() + "; " + fallback);
    } else {
      return read.status();
    }
    return use;
  }

  // An image's texture, from its bufferView, data uri or file (IoError when the file cannot be
  // read: the caller warns).
  Result<Texture> Image(const json& image, const std::string& where, const std::string& name) {
    if (image.contains("bufferView")) {
      PRT_ASSIGN_OR_RETURN(const uint64_t view, Index(image, "bufferView", views_.size(), where));
      const View& v = views_[view];
      const std::string& buffer = buffer_bytes_[v.buffer];
      return textures_cache_.Bytes(
          {reinterpret_cast<const uint8_t*>(buffer.data()) + v.offset, size_t(v.length)},
          name + " (" + where + ")");
    }
    if (!image.contains("uri") || !image["uri"].is_string())
      return Bad(where + ": neither a bufferView nor a uri");
    const std::string uri = image["uri"].get<std::string>();
    if (uri.rfind("data:", 0) == 0) {
      PRT_ASSIGN_OR_RETURN(const std::string bytes, DataUri(uri, where));
      return textures_cache_.Bytes({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()},
                                   name + " (" + where + ", a data uri)");
    }
    if (uri.find("://") != std::string::npos) return Bad(where + ": only local files and data uris are read");
    const std::string file = (std::filesystem::path(path_).parent_path() / PercentDecoded(uri)).string();
    Result<Texture> t = textures_cache_.File(file);
    if (!t.ok() && t.status().code() == StatusCode::kIoError)
      return IoError(name + ", " + file + ", cannot be read");
    return t;
  }

  std::string path_;
  json doc_;
  std::string bin_;
  bool glb_;
  TextureCache textures_cache_;
  const bool keep_textures_;
  const bool material_specular_;
  const bool lightmap_uv_;
  std::array<float, 3> default_albedo_;
  std::vector<uint64_t> buffer_length_;
  std::vector<std::string> buffer_bytes_;
  std::map<uint64_t, std::string> draco_users_;  // Draco bufferView -> the accessors it fills
  std::map<uint64_t, std::unique_ptr<draco::Mesh>> draco_meshes_;
  std::vector<View> views_;
  std::vector<Accessor> accessors_;
  size_t mesh_count_ = 0, node_count_ = 0;
  std::vector<std::vector<uint32_t>> children_;
  std::vector<int> parents_;
  // What reading builds.
  std::vector<BaseColour> base_colour_;
  std::vector<Texture> textures_;
  RawMesh mesh_;
  std::vector<float> face_uv_;
  std::vector<int32_t> face_texture_;
  // With material_specular_: the metallic-roughness texture per face (-1: none) and its coordinates.
  std::vector<float> face_mr_uv_;
  std::vector<int32_t> face_mr_texture_;
  std::vector<uint32_t> face_material_;  // 2 x the document's material (+1: without coordinates)
  bool any_normals_missing_ = false;
  size_t ignored_primitives_ = 0, untextured_ = 0;
  size_t metallic_faces_ = 0;  // faces a diffuse bake shows matte though they are metal
};

}  // namespace

Result<RawMesh> ReadGltf(const std::string& path, const LoadOptions& options) {
  PRT_ASSIGN_OR_RETURN(std::string file, ReadFile(path));
  const bool glb = file.size() >= 4 && file.compare(0, 4, "glTF") == 0;
  std::string json_text, bin;
  if (glb) {
    if (file.size() < 20) return InvalidInput(path + ": a GLB shorter than its header");
    if (Le32(file, 4) != 2)
      return Unsupported(path + ": GLB version " + std::to_string(Le32(file, 4)) +
                         " (only glTF 2.0 is read)");
    if (Le32(file, 8) > file.size())
      return InvalidInput(path + ": the GLB header claims more bytes than the file has");
    size_t at = 12;
    for (int chunk = 0; at + 8 <= Le32(file, 8); ++chunk) {
      const uint32_t length = Le32(file, at), type = Le32(file, at + 4);
      if (length > file.size() - at - 8)
        return InvalidInput(path + ": GLB chunk " + std::to_string(chunk) + " runs past the end");
      if (chunk == 0 && type != 0x4E4F534A) return InvalidInput(path + ": the GLB's first chunk is not JSON");
      if (chunk == 0) json_text = file.substr(at + 8, length);
      if (chunk == 1 && type == 0x004E4942) bin = file.substr(at + 8, length);
      at += 8 + size_t(length);
    }
    if (json_text.empty()) return InvalidInput(path + ": the GLB has no JSON chunk");
  } else {
    json_text = std::move(file);
  }
  json doc = json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) return InvalidInput(path + ": the glTF JSON does not parse");
  GltfReader reader(path, std::move(doc), std::move(bin), glb, options);
  PRT_RETURN_IF_ERROR(reader.Check());
  return reader.Read();
}

}  // namespace prt

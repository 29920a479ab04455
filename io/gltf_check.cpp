// Validation of a glTF 2.0 file before Draco's reader (and the tinygltf inside it) indexes anything
// with it: those index buffers, accessors and nodes as the file says and crash when it lies.
#include "io/gltf_check.h"

#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "bounded_draco.h"  // prts_bounded_draco
#include "io/mesh_io.h"

namespace prt {
namespace {

using nlohmann::json;

// The deepest node hierarchy accepted (Draco's reader walks it recursively).
constexpr int kMaxNodeDepth = 256;
// The largest external buffer read.
constexpr uint64_t kMaxBufferBytes = uint64_t(4) << 30;
// A Draco primitive's accessors may claim any count; the payload must hold at least one byte per
// this many triangles (and points), a ratio no real mesh reaches (connectivity alone takes more
// than a bit per triangle), so that a small file cannot make Draco allocate for a huge mesh.
constexpr uint64_t kMaxDracoElementsPerByte = 16;

// The bytes of a base64 data uri's payload; empty on a malformed one.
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

uint32_t Le32(const std::string& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

class Checker {
  struct View {
    uint64_t buffer, offset, length, stride;
  };
  struct Accessor {
    uint64_t count, component;
    int components, component_bytes;
    size_t view;
    uint64_t offset, stride;
  };

 public:
  Checker(std::string path, json doc, std::string bin, bool glb)
      : path_(std::move(path)), doc_(std::move(doc)), bin_(std::move(bin)), glb_(glb) {}

  Status Run() {
    if (!doc_.is_object()) return Bad("the JSON is not an object");
    PRT_RETURN_IF_ERROR(Buffers());
    PRT_RETURN_IF_ERROR(BufferViews());
    PRT_RETURN_IF_ERROR(Accessors());
    PRT_RETURN_IF_ERROR(Meshes());
    PRT_RETURN_IF_ERROR(Nodes());
    return Scenes();
  }

 private:
  Status Bad(const std::string& what) const { return InvalidInput(path_ + ": " + what); }

  // The array `key` (absent: empty); fails unless it is an array of objects.
  Result<const json*> Array(const char* key) const {
    static const json kEmpty = json::array();
    if (!doc_.contains(key)) return &kEmpty;
    const json& a = doc_[key];
    if (!a.is_array()) return Bad(std::string(key) + " is not an array");
    for (const json& e : a)
      if (!e.is_object()) return Bad(std::string(key) + " holds something that is not an object");
    return &a;
  }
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
        bytes = bin_;
      } else {
        if (!b["uri"].is_string()) return Bad(where + ": uri is not a string");
        const std::string uri = b["uri"].get<std::string>();
        if (uri.rfind("data:", 0) == 0) {
          const size_t comma = uri.find(',');
          if (comma == std::string::npos) return Bad(where + ": a data uri without data");
          if (comma < 7 || uri.compare(comma - 7, 7, ";base64") != 0)
            return Bad(where + ": a data uri that is not base64");
          bool ok = false;
          bytes = DecodeBase64(std::string_view(uri).substr(comma + 1), ok);
          if (!ok) return Bad(where + ": its data uri is not valid base64");
          if (bytes.size() < length) return Bad(where + ": its data uri is shorter than byteLength");
        } else {
          if (uri.find("://") != std::string::npos)
            return Bad(where + ": only local files and data uris are read");
          const std::string file = (std::filesystem::path(path_).parent_path() / uri).string();
          Result<std::string> read = ReadFile(file, kMaxBufferBytes);
          if (!read.ok()) return read.status();
          if (read->size() < length) return Bad(where + ": " + uri + " is shorter than byteLength");
          bytes = std::move(read).value();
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
      if (a.contains("sparse"))
        return Status(StatusCode::kUnsupported, path_ + ": " + where + ": sparse accessors");
      Accessor acc{count, component, components, component_bytes, SIZE_MAX, 0, 0};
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

  Status Meshes() {
    PRT_ASSIGN_OR_RETURN(const json* meshes, Array("meshes"));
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
        const json* draco = nullptr;
        if (prim.contains("extensions") && prim["extensions"].is_object() &&
            prim["extensions"].contains("KHR_draco_mesh_compression"))
          draco = &prim["extensions"]["KHR_draco_mesh_compression"];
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
        if (prim.contains("material") && !doc_.contains("materials"))
          return Bad(where + ": a material but no materials");
        if (prim.contains("material"))
          PRT_RETURN_IF_ERROR(Index(prim, "material", doc_["materials"].size(), where).status());
      }
    }
    mesh_count_ = meshes->size();
    return Status::Ok();
  }

  // Decodes the Draco payload of a primitive the way the reader behind this check will (tinygltf
  // decodes it and copies each attribute with up to four components, by unique id, into buffers
  // sized from the decoded counts; one bufferView is decoded once), within the counts the
  // accessors promise, and fails where that reader would crash or read past what it allocated.
  Status DracoPayload(const json& prim, const json& draco, uint64_t vertices, const std::string& where) {
    const uint64_t view_index = draco["bufferView"].get<uint64_t>();
    if (!prim.contains("indices"))
      return Status(StatusCode::kUnsupported, path_ + ": " + where + ": a Draco primitive without indices");
    PRT_ASSIGN_OR_RETURN(const uint64_t indices, Index(prim, "indices", accessors_.size(), where));
    // Accessors used by the primitive, in a canonical order: a bufferView decoded for one
    // primitive fills exactly these, so another primitive sharing it must use the same.
    std::string used = std::to_string(indices);
    for (const auto& [name, value] : prim["attributes"].items()) used += "," + name + "=" + value.dump();
    if (const auto [it, fresh] = draco_views_.emplace(view_index, used); !fresh && it->second != used)
      return Bad(where + ": shares Draco bufferView " + std::to_string(view_index) +
                 " with a primitive of other accessors");
    const View& view = views_[view_index];
    const uint64_t index_count = accessors_[indices].count;
    if (index_count == 0 || index_count % 3)
      return Bad(where + ": " + std::to_string(index_count) + " indices are no triangles");
    const uint64_t faces = index_count / 3;
    if (faces > kMaxDracoElementsPerByte * view.length || vertices > kMaxDracoElementsPerByte * view.length ||
        vertices > UINT32_MAX)
      return Bad(where + ": its accessors claim " + std::to_string(faces) + " triangles and " +
                 std::to_string(vertices) + " vertices for " + std::to_string(view.length) +
                 " bytes of Draco data");
    // Unique id to the components its accessor expects.
    std::map<uint32_t, int> expected;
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
    const Result<std::unique_ptr<draco::Mesh>> mesh = draco_bounds::DecodeMesh(
        {reinterpret_cast<const uint8_t*>(buffer.data()) + view.offset, size_t(view.length)}, limits);
    if (!mesh.ok())
      return Status(mesh.status().code(), path_ + ": " + where + ": " + mesh.status().message());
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
      if (!n.contains("children")) continue;
      if (!n["children"].is_array()) return Bad(where + ": children is not an array");
      for (const json& c : n["children"]) {
        if (!c.is_number_unsigned() || c.get<uint64_t>() >= node_count_)
          return Bad(where + ": a child that is no node");
        children_[i].push_back(c.get<uint32_t>());
      }
    }
    // Every node has at most one parent and no node is its own ancestor: the hierarchy is a forest.
    std::vector<int> parents(node_count_, 0);
    for (const auto& list : children_)
      for (uint32_t c : list)
        if (++parents[c] > 1) return Bad("node " + std::to_string(c) + " has more than one parent");
    std::vector<int> depth(node_count_, -1);
    for (size_t root = 0; root < node_count_; ++root) {
      if (parents[root]) continue;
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

  std::string path_;
  json doc_;
  std::string bin_;
  bool glb_;
  std::vector<uint64_t> buffer_length_;
  std::vector<std::string> buffer_bytes_;
  std::map<uint64_t, std::string> draco_views_;  // Draco bufferView -> the accessors it fills
  std::vector<View> views_;
  std::vector<Accessor> accessors_;
  size_t mesh_count_ = 0, node_count_ = 0;
  std::vector<std::vector<uint32_t>> children_;
};

}  // namespace

Status CheckGltf(const std::string& path) {
  const Result<std::string> read = ReadFile(path);
  if (!read.ok()) return read.status();
  const std::string& file = read.value();
  const bool glb = file.size() >= 4 && file.compare(0, 4, "glTF") == 0;
  std::string json_text, bin;
  if (glb) {
    if (file.size() < 20) return InvalidInput(path + ": a GLB shorter than its header");
    if (Le32(file, 4) != 2)
      return Status(StatusCode::kUnsupported, path + ": GLB version " + std::to_string(Le32(file, 4)));
    if (Le32(file, 8) > file.size())
      return InvalidInput(path + ": the GLB header claims more bytes than the file has");
    size_t at = 12;
    for (int chunk = 0; at + 8 <= Le32(file, 8); ++chunk) {
      const uint32_t length = Le32(file, at), type = Le32(file, at + 4);
      if (length > file.size() - at - 8)
        return InvalidInput(path + ": GLB chunk " + std::to_string(chunk) + " runs past the end");
      const std::string body = file.substr(at + 8, length);
      if (chunk == 0 && type != 0x4E4F534A) return InvalidInput(path + ": the GLB's first chunk is not JSON");
      if (chunk == 0) json_text = body;
      if (chunk == 1 && type == 0x004E4942) bin = body;
      at += 8 + size_t(length);
    }
    if (json_text.empty()) return InvalidInput(path + ": the GLB has no JSON chunk");
  } else {
    json_text = file;
  }
  json doc = json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) return InvalidInput(path + ": the glTF JSON does not parse");
  return Checker(path, std::move(doc), std::move(bin), glb).Run();
}

}  // namespace prt

// Stanford PLY, ascii and binary (either endianness): vertex x y z, optional nx ny nz and
// red green blue (8-bit colours are sRGB, floats linear), face vertex_indices (any polygon).
// Other elements and properties are read past. Counts are checked against the bytes left before
// anything is allocated, so a lying header cannot cause a huge allocation.
#include <bit>
#include <cmath>
#include <cstring>

#include "io/mesh_io.h"
#include "io/text_lexer.h"

namespace prt {
namespace {

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64, kNone };

Type ParseType(std::string_view s) {
  if (s == "char" || s == "int8") return Type::kInt8;
  if (s == "uchar" || s == "uint8") return Type::kUint8;
  if (s == "short" || s == "int16") return Type::kInt16;
  if (s == "ushort" || s == "uint16") return Type::kUint16;
  if (s == "int" || s == "int32") return Type::kInt32;
  if (s == "uint" || s == "uint32") return Type::kUint32;
  if (s == "float" || s == "float32") return Type::kFloat32;
  if (s == "double" || s == "float64") return Type::kFloat64;
  return Type::kNone;
}

size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
    case Type::kNone:
      break;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::kNone;
  Type count_type = Type::kNone;  // kNone for a scalar property
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Encoding { kAscii, kLittle, kBig };

// Reads values one at a time from the body in whichever encoding; false at the end of data or on
// a malformed ascii token.
class BodyReader {
 public:
  BodyReader(std::string_view body, Encoding encoding) : body_(body), encoding_(encoding) {}

  bool Read(Type type, double& value) {
    if (encoding_ == Encoding::kAscii) {
      while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
      size_t end = pos_;
      while (end < body_.size() && !std::isspace(static_cast<unsigned char>(body_[end]))) ++end;
      if (end == pos_) return false;
      const bool ok = TextLexer::ParseDouble(body_.substr(pos_, end - pos_), value);
      pos_ = end;
      return ok;
    }
    const size_t size = TypeSize(type);
    if (body_.size() - pos_ < size) return false;
    unsigned char raw[8];
    std::memcpy(raw, body_.data() + pos_, size);
    pos_ += size;
    if ((encoding_ == Encoding::kBig) == (std::endian::native == std::endian::little))
      for (size_t i = 0; i < size / 2; ++i) std::swap(raw[i], raw[size - 1 - i]);
    switch (type) {
      case Type::kInt8:
        value = double(int8_t(raw[0]));
        break;
      case Type::kUint8:
        value = raw[0];
        break;
      case Type::kInt16: {
        int16_t v;
        std::memcpy(&v, raw, 2);
        value = v;
        break;
      }
      case Type::kUint16: {
        uint16_t v;
        std::memcpy(&v, raw, 2);
        value = v;
        break;
      }
      case Type::kInt32: {
        int32_t v;
        std::memcpy(&v, raw, 4);
        value = v;
        break;
      }
      case Type::kUint32: {
        uint32_t v;
        std::memcpy(&v, raw, 4);
        value = v;
        break;
      }
      case Type::kFloat32: {
        float v;
        std::memcpy(&v, raw, 4);
        value = v;
        break;
      }
      case Type::kFloat64: {
        double v;
        std::memcpy(&v, raw, 8);
        value = v;
        break;
      }
      case Type::kNone:
        return false;
    }
    return true;
  }
  size_t remaining() const { return body_.size() - pos_; }
  size_t offset() const { return pos_; }

 private:
  std::string_view body_;
  Encoding encoding_;
  size_t pos_ = 0;
};

// The header: the body's encoding, its elements in order, where the body starts.
struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  size_t body_start = 0;
};

Result<Header> ParseHeader(const std::string& bytes, const std::string& path) {
  const auto fail = [&](const std::string& what) { return InvalidInput(path + ": " + what); };
  if (bytes.rfind("ply", 0) != 0) return fail("not a PLY file (no 'ply' magic)");
  const size_t marker = bytes.find("end_header");
  if (marker == std::string::npos || marker > (1u << 20)) return fail("no 'end_header' in the header");
  Header h;
  h.body_start = bytes.find('\n', marker);
  if (h.body_start == std::string::npos) return fail("nothing after 'end_header'");
  ++h.body_start;
  TextLexer lex(std::string_view(bytes).substr(0, marker));
  lex.NextLine();  // "ply"
  bool have_format = false;
  while (lex.NextLine('\0')) {
    const size_t line = lex.line_number();
    const std::string_view key = lex.Token();
    const auto bad = [&](const std::string& what) { return InvalidInput(AtLine(path, line, what)); };
    if (key == "format") {
      const std::string_view f = lex.Token();
      if (f == "ascii")
        h.encoding = Encoding::kAscii;
      else if (f == "binary_little_endian")
        h.encoding = Encoding::kLittle;
      else if (f == "binary_big_endian")
        h.encoding = Encoding::kBig;
      else
        return bad("unknown format '" + std::string(f) + "'");
      have_format = true;
    } else if (key == "element") {
      Element e;
      e.name = std::string(lex.Token());
      int64_t count;
      if (!TextLexer::ParseInt(lex.Token(), count) || count < 0) return bad("bad element count");
      e.count = uint64_t(count);
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) return bad("property before any element");
      Property p;
      std::string_view t = lex.Token();
      if (t == "list") {
        p.count_type = ParseType(lex.Token());
        p.type = ParseType(lex.Token());
        if (p.count_type == Type::kNone || p.type == Type::kNone) return bad("bad list property types");
        if (p.count_type == Type::kFloat32 || p.count_type == Type::kFloat64)
          return bad("list count must be an integer type");
      } else {
        p.type = ParseType(t);
        if (p.type == Type::kNone) return bad("unknown property type '" + std::string(t) + "'");
      }
      p.name = std::string(lex.Token());
      h.elements.back().properties.push_back(std::move(p));
    } else if (key != "comment" && key != "obj_info") {
      return bad("unknown header line '" + std::string(key) + "'");
    }
  }
  if (!have_format) return fail("the header has no 'format' line");
  return h;
}

// Where an element's properties of interest are: the scalar slots x y z nx ny nz red green blue
// (-1: absent) and the face's index list.
struct Layout {
  int slot[9];
  bool normals = false, colour = false;
  int index_list = -1;
};

Layout Locate(const Element& e) {
  Layout l;
  const char* wanted[9] = {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"};
  for (int s = 0; s < 9; ++s) {
    l.slot[s] = -1;
    for (size_t i = 0; i < e.properties.size(); ++i)
      if (e.properties[i].name == wanted[s] && e.properties[i].count_type == Type::kNone) l.slot[s] = int(i);
  }
  l.normals = l.slot[3] >= 0 && l.slot[4] >= 0 && l.slot[5] >= 0;
  l.colour = l.slot[6] >= 0 && l.slot[7] >= 0 && l.slot[8] >= 0;
  for (size_t i = 0; i < e.properties.size(); ++i)
    if ((e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index") &&
        e.properties[i].count_type != Type::kNone)
      l.index_list = int(i);
  return l;
}

// Fails unless the body left can hold `e`'s rows at the fewest bytes a row can take: bounds the
// count before anything is allocated for it.
Status CheckRowCount(const Element& e, Encoding encoding, const BodyReader& body, const std::string& path) {
  size_t min_row = 0;
  for (const Property& p : e.properties)
    min_row +=
        encoding == Encoding::kAscii ? 2 : TypeSize(p.count_type != Type::kNone ? p.count_type : p.type);
  if (min_row == 0 && e.count > 0) return InvalidInput(path + ": element '" + e.name + "' has no properties");
  if (e.count > body.remaining() / std::max<size_t>(min_row, 1))
    return InvalidInput(path + ": element '" + e.name + "' claims " + std::to_string(e.count) +
                        " rows but the file holds at most " + std::to_string(body.remaining() / min_row));
  return Status::Ok();
}

// A colour property's value as linear: 8- and 16-bit integers are sRGB, floats linear already.
float LinearColour(Type type, double value) {
  if (type == Type::kFloat32 || type == Type::kFloat64) return float(value);
  return SrgbToLinear(value / (type == Type::kUint8 ? 255.0 : 65535.0));
}

// Reads element `e`'s rows from `body`: a vertex element's positions (normals, colours) and a
// face element's polygons (fan-triangulated) into `m`; any other element is read past.
Status ReadElement(const Element& e, const Layout& l, BodyReader& body, RawMesh& m, const std::string& path) {
  const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
  std::vector<double> row(e.properties.size());
  std::vector<uint32_t> poly;
  const auto fail = [&](const std::string& what) { return InvalidInput(path + ": " + what); };
  for (uint64_t r = 0; r < e.count; ++r) {
    const auto truncated = [&] {
      return fail("element '" + e.name + "' row " + std::to_string(r) +
                  ": truncated or malformed data near body byte " + std::to_string(body.offset()));
    };
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (p.count_type == Type::kNone) {
        if (!body.Read(p.type, row[i])) return truncated();
        continue;
      }
      double n;
      // Every item takes at least one byte; compared as a double first, since an ASCII count can be
      // beyond what a size_t holds.
      if (!body.Read(p.count_type, n) || !(n >= 0) || n > double(body.remaining())) return truncated();
      const size_t count = size_t(n);
      const bool keep = is_face && int(i) == l.index_list;
      if (keep) poly.clear();
      for (size_t k = 0; k < count; ++k) {
        double v;
        if (!body.Read(p.type, v)) return truncated();
        if (keep) {
          if (!(v >= 0 && v < 4294967295.0)) return fail("face " + std::to_string(r) + ": bad vertex index");
          poly.push_back(uint32_t(v));
        }
      }
    }
    if (is_vertex) {
      for (int s = 0; s < 3; ++s) m.positions.push_back(float(row[l.slot[s]]));
      if (l.normals)
        for (int s = 3; s < 6; ++s) m.normals.push_back(float(row[l.slot[s]]));
      if (l.colour)
        for (int s = 6; s < 9; ++s)
          m.position_albedo.push_back(LinearColour(e.properties[l.slot[s]].type, row[l.slot[s]]));
    } else if (is_face) {
      if (poly.size() < 3) return fail("face " + std::to_string(r) + " has fewer than 3 vertices");
      for (size_t k = 1; k + 1 < poly.size(); ++k)
        m.corner_position.insert(m.corner_position.end(), {poly[0], poly[k], poly[k + 1]});
    }
  }
  return Status::Ok();
}

}  // namespace

Result<RawMesh> ParsePly(const std::string& bytes, const std::string& path) {
  PRT_ASSIGN_OR_RETURN(const Header header, ParseHeader(bytes, path));
  RawMesh m;
  BodyReader body(std::string_view(bytes).substr(header.body_start), header.encoding);
  bool have_vertices = false;
  for (const Element& e : header.elements) {
    PRT_RETURN_IF_ERROR(CheckRowCount(e, header.encoding, body, path));
    const Layout layout = Locate(e);
    if (e.name == "vertex") {
      if (layout.slot[0] < 0 || layout.slot[1] < 0 || layout.slot[2] < 0)
        return InvalidInput(path + ": vertex element lacks x, y or z");
      have_vertices = true;
      m.positions.reserve(e.count * 3);
      if (layout.normals) m.normals.reserve(e.count * 3);
      if (layout.colour) m.position_albedo.reserve(e.count * 3);
    }
    if (e.name == "face" && layout.index_list < 0)
      return InvalidInput(path + ": face element lacks a vertex_indices list");
    PRT_RETURN_IF_ERROR(ReadElement(e, layout, body, m, path));
  }
  if (!have_vertices) return InvalidInput(path + ": no vertex element");
  if (!m.normals.empty()) m.corner_normal = m.corner_position;
  return m;
}

}  // namespace prt

#include "io/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "io/atomic_file.h"

namespace prt {

namespace {

// The byte count of every fixed-size EXR attribute type. OpenEXR reads these by their natural size
// whatever the declared count says, so a count that differs would make its walk and ours diverge.
int FixedAttributeSize(const std::string& type) {
  static const std::pair<const char*, int> kSizes[] = {
      {"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
      {"compression", 1}, {"double", 8},   {"envmap", 1},
      {"float", 4},       {"int", 4},      {"keycode", 28},
      {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
      {"m44f", 64},       {"m44d", 128},   {"rational", 8},
      {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
      {"v2f", 8},         {"v2d", 16},     {"v3i", 12},
      {"v3f", 12},        {"v3d", 24},     {"deepImageState", 1}};
  for (const auto& [name, size] : kSizes)
    if (type == name) return size;
  return -1;
}

// Walks the EXR header's attributes (name, type, byte count, value) before OpenEXR reads them: its
// reader allocates from declared counts first (an unknown type's value, a preview's pixels, each
// string of a string vector), so a 40-byte file could claim gigabytes. Every count must fit in what
// the file still holds, fixed-size types must declare their size, a preview its pixels and a string
// vector strings that fit, and the names must end.
Status CheckExrHeader(const std::string& path, uint64_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(path + ": cannot open the file");
  uint32_t magic = 0, version = 0;
  in.read(reinterpret_cast<char*>(&magic), 4).read(reinterpret_cast<char*>(&version), 4);
  if (!in || magic != 20000630) return InvalidInput(path + ": not an OpenEXR file");
  const bool multipart = version & 0x1000;
  const size_t max_name = (version & 0x400) ? 255 : 31;
  const auto read_string = [&](std::string& out) {
    out.clear();
    for (char c; in.get(c);) {
      if (c == '\0') return true;
      if (out.size() == max_name) return false;
      out += c;
    }
    return false;
  };
  std::string name, type;
  for (int part = 0;; ++part) {
    for (int attributes = 0;; ++attributes) {
      if (!read_string(name)) return InvalidInput(path + ": the header ends inside an attribute's name");
      if (name.empty()) break;
      int32_t size = 0;
      if (!read_string(type) || !in.read(reinterpret_cast<char*>(&size), 4))
        return InvalidInput(path + ": the header ends inside attribute '" + name + "'");
      const uint64_t at = uint64_t(in.tellg());
      if (size < 0 || uint64_t(size) > file_size - at)
        return InvalidInput(path + ": attribute '" + name + "' claims " + std::to_string(size) +
                            " bytes, the file has " + std::to_string(file_size - at) + " left");
      const auto bad = [&](const std::string& why) {
        return InvalidInput(path + ": attribute '" + name + "' of type " + type + ": " + why);
      };
      if (const int fixed = FixedAttributeSize(type); fixed >= 0 && size != fixed)
        return bad("declares " + std::to_string(size) + " bytes, its type has " + std::to_string(fixed));
      if (type == "box2i" && (name == "dataWindow" || name == "displayWindow")) {
        // OpenEXR sizes its line buffers and decompressors from the data window as it opens the
        // file, before a caller can look: the window is bounded here.
        int32_t box[4];
        if (!in.read(reinterpret_cast<char*>(box), 16)) return bad("too short");
        const int64_t w = int64_t(box[2]) - box[0] + 1, h = int64_t(box[3]) - box[1] + 1;
        if (w <= 0 || h <= 0 || w > kMaxEnvironmentWidth || h > kMaxEnvironmentWidth / 2)
          return InvalidInput(path + ": " + std::to_string(w) + "x" + std::to_string(h) +
                              " pixels; environment maps may be at most " +
                              std::to_string(kMaxEnvironmentWidth) + "x" +
                              std::to_string(kMaxEnvironmentWidth / 2) + " (downsample it)");
        in.seekg(std::streamoff(at), std::ios::beg);
      } else if (type == "tiledesc") {
        uint32_t tile[2];
        if (!in.read(reinterpret_cast<char*>(tile), 8)) return bad("too short");
        if (tile[0] == 0 || tile[1] == 0 || tile[0] > kMaxEnvironmentWidth || tile[1] > kMaxEnvironmentWidth)
          return bad("tiles of " + std::to_string(tile[0]) + "x" + std::to_string(tile[1]) + " pixels");
        in.seekg(std::streamoff(at), std::ios::beg);
      } else if (type == "preview") {
        uint32_t wh[2] = {0, 0};
        if (size < 8 || !in.read(reinterpret_cast<char*>(wh), 8)) return bad("too short");
        if (uint64_t(wh[0]) * wh[1] * 4 + 8 != uint64_t(size)) return bad("its pixels do not fill it");
        in.seekg(std::streamoff(at), std::ios::beg);
      } else if (type == "chlist") {
        // Channels (a name, then 16 bytes) up to an empty name: OpenEXR reads to that name, not to
        // the declared count, so both must end together.
        int64_t used = 0;
        for (std::string channel;;) {
          if (!read_string(channel)) return bad("a channel name does not end");
          used += int64_t(channel.size()) + 1;
          if (channel.empty()) break;
          in.seekg(16, std::ios::cur);
          used += 16;
          if (used > size) break;
        }
        if (used != size) return bad("its channels do not fill it exactly");
        in.seekg(std::streamoff(at), std::ios::beg);
      } else if (type == "stringvector") {
        for (int64_t left = size; left > 0;) {
          int32_t length = 0;
          if (left < 4 || !in.read(reinterpret_cast<char*>(&length), 4) || length < 0 || length > left - 4)
            return bad("a string runs past its end");
          in.seekg(length, std::ios::cur);
          left -= 4 + int64_t(length);
        }
        in.seekg(std::streamoff(at), std::ios::beg);
      }
      in.seekg(size, std::ios::cur);
      if (attributes > 4096) return InvalidInput(path + ": more than 4096 header attributes");
    }
    if (!multipart || part > 64) break;
    // A multi-part file lists headers until an empty one.
    if (in.peek() == 0) break;
  }
  return Status::Ok();
}

// Scan lines per block of each compression (the OpenEXR specification's table), which OpenEXR 3.1
// does not export.
int LinesPerBlock(Imf::Compression c) {
  switch (c) {
    case Imf::ZIP_COMPRESSION:
    case Imf::PXR24_COMPRESSION:
      return 16;
    case Imf::PIZ_COMPRESSION:
    case Imf::B44_COMPRESSION:
    case Imf::B44A_COMPRESSION:
    case Imf::DWAA_COMPRESSION:
      return 32;
    case Imf::DWAB_COMPRESSION:
      return 256;
    default:
      return 1;
  }
}

// Every block of scan lines holds data: OpenEXR reads a block whose size field says 0 as nothing
// and leaves its pixels as they were (black), so a file of empty blocks would load as a dark map.
Status CheckScanlineBlocks(Imf::InputFile& file, const std::string& path) {
  const Imath::Box2i dw = file.header().dataWindow();
  const int lines = LinesPerBlock(file.header().compression());
  for (int64_t y = dw.min.y; y <= dw.max.y; y += lines) {
    const char* data = nullptr;
    int size = 0;
    file.rawPixelData(int(y), data, size);
    if (size <= 0)
      return InvalidInput(path + ": the block of scan lines from " + std::to_string(y) +
                          " holds no pixel data");
  }
  return Status::Ok();
}

}  // namespace

Result<Environment> ReadExrEnvironment(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return IoError(path + ": no such file");
  // Only a regular file: OpenEXR would block on a FIFO and read a device without end.
  if (!std::filesystem::is_regular_file(path, ec)) return InvalidInput(path + ": not a regular file");
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return IoError(path + ": cannot read its size");
  PRT_RETURN_IF_ERROR(CheckExrHeader(path, file_size));
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t width = int64_t(dw.max.x) - dw.min.x + 1, height = int64_t(dw.max.y) - dw.min.y + 1;
    // The header sets the allocation (12 bytes a pixel), so it is bounded before anything is read:
    // an 8192 x 4096 map is far past what SH lighting of band 7 can use.
    if (width <= 0 || height <= 0 || width > kMaxEnvironmentWidth || height > kMaxEnvironmentWidth / 2)
      return InvalidInput(path + ": " + std::to_string(width) + "x" + std::to_string(height) +
                          " pixels; environment maps may be at most " + std::to_string(kMaxEnvironmentWidth) +
                          "x" + std::to_string(kMaxEnvironmentWidth / 2) + " (downsample it)");
    if (width != 2 * height)
      return InvalidInput(path + ": " + std::to_string(width) + "x" + std::to_string(height) +
                          " is not a 2:1 latitude-longitude map");
    const Imf::ChannelList& channels = file.header().channels();
    const bool rgb = channels.findChannel("R") && channels.findChannel("G") && channels.findChannel("B");
    const bool grey = channels.findChannel("Y") != nullptr;
    if (!rgb && !grey) return InvalidInput(path + ": no R,G,B or Y channels");
    // Every scanline block must be in the file: its offset table says so before a pixel is read.
    if (!file.isComplete()) return InvalidInput(path + ": the file lacks pixel data its header declares");
    Environment env;
    env.width = int(width);
    env.height = int(height);
    env.rgb.assign(size_t(width * height * 3), 0.0f);
    Imf::FrameBuffer fb;
    // The slice base points at pixel (0,0) of the window's coordinate system.
    char* base = reinterpret_cast<char*>(env.rgb.data()) -
                 (int64_t(dw.min.x) + int64_t(dw.min.y) * width) * 3 * int64_t(sizeof(float));
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
      fb.insert(rgb ? names[c] : "Y", Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 3 * sizeof(float),
                                                 size_t(width) * 3 * sizeof(float)));
    if (!file.header().hasTileDescription()) PRT_RETURN_IF_ERROR(CheckScanlineBlocks(file, path));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    for (float& v : env.rgb) {
      if (!(v > 0) || !std::isfinite(v)) v = std::isinf(v) && v > 0 ? 65504.0f : 0.0f;
      if (v > kMaxRadiance) {
        char value[32];
        std::snprintf(value, sizeof value, "%g", double(v));
        return InvalidInput(path + ": a pixel of radiance " + value +
                            ", above 1e30 (its SH light would not be finite)");
      }
    }
    return env;
  } catch (const std::exception& e) {
    return InvalidInput(path + ": " + e.what());
  }
}

Result<LatLongCentre> ParseLatLongCentre(const std::string& text) {
  if (text == "+x") return LatLongCentre::kPlusX;
  if (text == "-z") return LatLongCentre::kMinusZ;
  return InvalidInput("environment centre '" + text +
                      "': expected +x (Blender, three.js) or -z (prtbake before 2026-12)");
}

const char* LatLongCentreName(LatLongCentre centre) { return centre == LatLongCentre::kPlusX ? "+x" : "-z"; }

Result<Environment> LoadEnvironment(const std::string& spec, LatLongCentre centre) {
  if (spec == "sky") return ProceduralSky();
  if (spec.rfind("constant:", 0) == 0) {
    const std::string number = spec.substr(9);
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    if (number.empty() || *end != '\0' || !std::isfinite(value) || value < 0)
      return InvalidInput("environment '" + spec + "': expected constant:V with a finite V >= 0");
    if (value > kMaxRadiance)
      return InvalidInput("environment '" + spec +
                          "': a radiance above 1e30 (its SH light would not be finite)");
    return ConstantEnvironment(float(value));
  }
  PRT_ASSIGN_OR_RETURN(Environment env, ReadExrEnvironment(spec));
  env.centre = centre;
  return env;
}

Status WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
  Result<std::vector<uint8_t>> bytes = EncodePng(width, height, rgb);
  if (!bytes.ok()) return Status(bytes.status().code(), path + ": " + bytes.status().message());
  AtomicFile out(path);
  PRT_RETURN_IF_ERROR(out.Open());
  PRT_RETURN_IF_ERROR(out.Write(bytes->data(), bytes->size()));
  return out.Commit();
}

namespace {

// OpenEXR's output stream over an AtomicFile's FILE*, so EXR pictures take the one atomic-write path.
class AtomicExrStream : public Imf::OStream {
 public:
  explicit AtomicExrStream(AtomicFile& file, const std::string& name)
      : Imf::OStream(name.c_str()), file_(file) {}
  void write(const char c[], int n) override {
    if (!file_.Write(c, size_t(n)).ok()) throw std::runtime_error("write failed");
  }
  uint64_t tellp() override { return uint64_t(std::ftell(file_.file())); }
  void seekp(uint64_t pos) override {
    if (std::fseek(file_.file(), long(pos), SEEK_SET) != 0) throw std::runtime_error("seek failed");
  }

 private:
  AtomicFile& file_;
};

}  // namespace

Status WriteExr(const std::string& path, int width, int height, const std::vector<float>& rgb) {
  AtomicFile out(path);
  PRT_RETURN_IF_ERROR(out.Open());
  try {
    AtomicExrStream stream(out, path);
    Imf::Header header(width, height);
    const char* names[3] = {"R", "G", "B"};
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c) {
      header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, (char*)(rgb.data() + c), 3 * sizeof(float),
                                     size_t(width) * 3 * sizeof(float)));
    }
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(fb);
    file.writePixels(height);
  } catch (const std::exception& e) {
    return IoError(path + ": " + e.what());
  }
  return out.Commit();
}

}  // namespace prt

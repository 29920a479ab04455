#include "io/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include "io/atomic_file.h"

namespace prt {

Result<Environment> ReadExrEnvironment(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return IoError(path + ": no such file");
  // Only a regular file: OpenEXR would block on a FIFO and read a device without end.
  if (!std::filesystem::is_regular_file(path, ec)) return InvalidInput(path + ": not a regular file");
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
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    for (float& v : env.rgb)
      if (!(v > 0) || !std::isfinite(v)) v = std::isinf(v) && v > 0 ? 65504.0f : 0.0f;
    return env;
  } catch (const std::exception& e) {
    return InvalidInput(path + ": " + e.what());
  }
}

Result<Environment> LoadEnvironment(const std::string& spec) {
  if (spec == "sky") return ProceduralSky();
  if (spec.rfind("constant:", 0) == 0) {
    const std::string number = spec.substr(9);
    char* end = nullptr;
    const double value = std::strtod(number.c_str(), &end);
    if (number.empty() || *end != '\0' || !std::isfinite(value) || value < 0)
      return InvalidInput("environment '" + spec + "': expected constant:V with a finite V >= 0");
    return ConstantEnvironment(float(value));
  }
  return ReadExrEnvironment(spec);
}

Status WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
  AtomicFile out(path);
  PRT_RETURN_IF_ERROR(out.Open());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    return Internal(path + ": libpng initialisation failed");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return IoError(path + ": writing the PNG failed");
  }
  png_init_io(png, out.file());
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) png_write_row(png, const_cast<png_bytep>(&rgb[size_t(y) * width * 3]));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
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

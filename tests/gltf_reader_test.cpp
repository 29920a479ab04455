// The glTF reader on small generated files: materials by primitive (in any order), node
// transforms and mirroring, strips and fans, images from files, bufferViews and data uris each
// decoded once, and the problems a real folder has (missing, special and oversized images, glTF
// 1.0) said as what they are.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/image_io.h"
#include "io/mesh_io.h"
#include "io/texture.h"

namespace prt {
namespace {

using nlohmann::json;

std::string Dir() {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / "prt_gltf_reader_test";
  std::filesystem::create_directories(d);
  return d.string();
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (n > 1) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (n > 2) v |= uint8_t(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += n > 1 ? kAlphabet[(v >> 6) & 63] : '=';
    out += n > 2 ? kAlphabet[v & 63] : '=';
  }
  return out;
}

// A document of quads in the xz plane (each its own mesh and node), one buffer embedded as a data
// uri: quad q has positions, normals (+y), texture coordinates and 6 indices.
struct Doc {
  json gltf = {{"asset", {{"version", "2.0"}}},
               {"scene", 0},
               {"scenes", {{{"nodes", json::array()}}}},
               {"nodes", json::array()},
               {"meshes", json::array()},
               {"accessors", json::array()},
               {"bufferViews", json::array()}};
  std::string bin;

  int View(const void* data, size_t bytes) {
    while (bin.size() % 4) bin += '\0';
    gltf["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}});
    bin.append(static_cast<const char*>(data), bytes);
    return int(gltf["bufferViews"].size()) - 1;
  }
  int Accessor(const void* data, size_t bytes, int component, size_t count, const char* type) {
    const int view = View(data, bytes);
    gltf["accessors"].push_back(
        {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return int(gltf["accessors"].size()) - 1;
  }
  // A unit quad at height y, with a primitive of `material` (-1: none) and a node of `node`'s
  // properties.
  void Quad(float y, int material, json node = json::object(), int mode = 4) {
    const float p[12] = {0, y, 0, 1, y, 0, 1, y, 1, 0, y, 1};
    const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    const float up[12] = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
    // Counter-clockwise from +y: 0, 3, 2 and 0, 2, 1; a strip or fan of the same two triangles.
    const uint16_t triangles[6] = {0, 3, 2, 0, 2, 1}, strip[4] = {0, 3, 1, 2}, fan[4] = {0, 3, 2, 1};
    const uint16_t* idx = mode == 4 ? triangles : mode == 5 ? strip : fan;
    const size_t n = mode == 4 ? 6 : 4;
    json prim = {{"attributes",
                  {{"POSITION", Accessor(p, sizeof p, 5126, 4, "VEC3")},
                   {"NORMAL", Accessor(up, sizeof up, 5126, 4, "VEC3")},
                   {"TEXCOORD_0", Accessor(uv, sizeof uv, 5126, 4, "VEC2")}}},
                 {"indices", Accessor(idx, 2 * n, 5123, n, "SCALAR")},
                 {"mode", mode}};
    gltf["accessors"][prim["attributes"]["POSITION"].get<int>()]["min"] = {0, y, 0};
    gltf["accessors"][prim["attributes"]["POSITION"].get<int>()]["max"] = {1, y, 1};
    if (material >= 0) prim["material"] = material;
    gltf["meshes"].push_back({{"primitives", {prim}}});
    node["mesh"] = gltf["meshes"].size() - 1;
    gltf["nodes"].push_back(node);
    gltf["scenes"][0]["nodes"].push_back(gltf["nodes"].size() - 1);
  }
  std::string Write(const std::string& name) {
    gltf["buffers"] = {
        {{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + Base64(bin)}}};
    const std::string path = Dir() + "/" + name;
    std::ofstream(path) << gltf.dump();
    return path;
  }
};

json Colour(float r, float g, float b) {
  return {{"pbrMetallicRoughness", {{"baseColorFactor", {r, g, b, 1}}}}};
}

// A 2x2 PNG of one colour, as bytes.
std::string SolidPng(uint8_t r, uint8_t g, uint8_t b, const std::string& name) {
  const std::string path = Dir() + "/" + name;
  const std::vector<uint8_t> rgb = {r, g, b, r, g, b, r, g, b, r, g, b};
  EXPECT_TRUE(WritePng(path, 2, 2, rgb).ok());
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The albedo of the vertices at height y (all alike on a quad of one material).
std::array<float, 3> AlbedoAt(const Scene& s, float y) {
  for (size_t v = 0; v < s.vertex_count(); ++v)
    if (std::abs(s.positions[3 * v + 1] - y) < 1e-6f)
      return {s.albedo[3 * v], s.albedo[3 * v + 1], s.albedo[3 * v + 2]};
  ADD_FAILURE() << "no vertex at height " << y;
  return {};
}

TEST(GltfReader, EachPrimitiveGetsItsOwnMaterialWhateverTheOrder) {
  // Primitives use materials 2, 0, 1 and none: Draco's reader mapped such files' materials by the
  // order of first use and gave them each other's colours.
  Doc d;
  d.gltf["materials"] = {Colour(0.9f, 0, 0), Colour(0, 0.9f, 0), Colour(0, 0, 0.9f)};
  d.Quad(0, 2);
  d.Quad(1, 0);
  d.Quad(2, 1);
  d.Quad(3, -1);
  Result<Scene> s = LoadScene(d.Write("order.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(AlbedoAt(s.value(), 0), (std::array<float, 3>{0, 0, 0.9f}));
  EXPECT_EQ(AlbedoAt(s.value(), 1), (std::array<float, 3>{0.9f, 0, 0}));
  EXPECT_EQ(AlbedoAt(s.value(), 2), (std::array<float, 3>{0, 0.9f, 0}));
  EXPECT_EQ(AlbedoAt(s.value(), 3), (std::array<float, 3>{0.8f, 0.8f, 0.8f}))
      << "no material: the default albedo";
}

TEST(GltfReader, NodeTransformsMoveTurnAndMirror) {
  Doc d;
  // Moved up by 5 and scaled by 2; turned 90 degrees about x (the quad's +y normal to +z); mirrored
  // in x (the winding turns, so the faces still face +y); sheared, x += y, which leaves the plane's
  // normal +y (a normal taken through the matrix itself or its inverse would lean).
  d.Quad(0, -1, {{"translation", {0, 5, 0}}, {"scale", {2, 2, 2}}});
  d.Quad(0, -1, {{"translation", {0, 10, 0}}, {"rotation", {std::sin(M_PI / 4), 0, 0, std::cos(M_PI / 4)}}});
  d.Quad(0, -1, {{"matrix", {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 20, 0, 1}}});
  d.Quad(0, -1, {{"matrix", {1, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 30, 0, 1}}});
  Result<Scene> s = LoadScene(d.Write("transforms.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  size_t seen[4] = {0, 0, 0, 0};
  for (size_t t = 0; t < s->triangle_count(); ++t) {
    const float* a = &s->positions[3 * s->triangles[3 * t]];
    const std::array<double, 3> n = TriangleNormal(a, &s->positions[3 * s->triangles[3 * t + 1]],
                                                   &s->positions[3 * s->triangles[3 * t + 2]]);
    const float* vn = &s->normals[3 * s->triangles[3 * t]];
    if (std::abs(a[1] - 5) < 1e-5f) {
      ++seen[0];
      EXPECT_NEAR(n[1], 4, 1e-4) << "twice the size: four times the area (|n| is twice the area)";
      EXPECT_NEAR(vn[1], 1, 1e-6);
    } else if (a[1] >= 9 && a[1] <= 11) {
      ++seen[1];
      EXPECT_GT(n[2], 0.9) << "turned to face +z";
      EXPECT_NEAR(vn[2], 1, 1e-6);
    } else if (a[1] < 25) {
      ++seen[2];
      EXPECT_NEAR(a[1], 20, 1e-5f);
      EXPECT_LE(a[0], 0) << "mirrored to -x";
      EXPECT_GT(n[1], 0) << "the mirrored quad still faces up: its winding was turned";
      EXPECT_NEAR(vn[1], 1, 1e-6) << "and so do its normals";
    } else {
      ++seen[3];
      EXPECT_NEAR(a[1], 30, 1e-5f);
      EXPECT_GT(n[1], 0);
      EXPECT_NEAR(vn[0], 0, 1e-6) << "the sheared plane's normal is still +y";
      EXPECT_NEAR(vn[1], 1, 1e-6);
    }
  }
  EXPECT_EQ(seen[0], 2u);
  EXPECT_EQ(seen[1], 2u);
  EXPECT_EQ(seen[2], 2u);
  EXPECT_EQ(seen[3], 2u);
}

TEST(GltfReader, StripsAndFansAreTrianglesFacingTheSameWay) {
  Doc d;
  d.Quad(0, -1, json::object(), 5);
  d.Quad(1, -1, json::object(), 6);
  Result<Scene> s = LoadScene(d.Write("strips.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->triangle_count(), 4u);
  for (size_t t = 0; t < 4; ++t) {
    const std::array<double, 3> n =
        TriangleNormal(&s->positions[3 * s->triangles[3 * t]], &s->positions[3 * s->triangles[3 * t + 1]],
                       &s->positions[3 * s->triangles[3 * t + 2]]);
    EXPECT_NEAR(n[1], 1, 1e-6) << "triangle " << t;
  }
}

// A quad textured with `image` (a json image entry) under a white factor.
std::string TexturedQuad(const std::string& name, json image, const std::string& embedded = "") {
  Doc d;
  d.gltf["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  d.gltf["textures"] = {{{"source", 0}}};
  if (!embedded.empty()) image["bufferView"] = d.View(embedded.data(), embedded.size());
  d.gltf["images"] = {image};
  d.Quad(0, 0);
  return d.Write(name);
}

TEST(GltfReader, ImagesFromFilesBufferViewsAndDataUris) {
  const std::string png = SolidPng(200, 100, 50, "solid.png");
  const float r = SrgbToLinear(200 / 255.0), g = SrgbToLinear(100 / 255.0), b = SrgbToLinear(50 / 255.0);
  for (const std::string& path :
       {TexturedQuad("file.gltf", {{"uri", "solid.png"}}),
        TexturedQuad("view.gltf", {{"mimeType", "image/png"}}, png),
        TexturedQuad("data.gltf", {{"uri", "data:image/png;base64," + Base64(png)}})}) {
    LoadReport report;
    Result<Scene> s = LoadScene(path, {}, &report);
    ASSERT_TRUE(s.ok()) << path << ": " << s.status().message();
    EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
    const std::array<float, 3> a = AlbedoAt(s.value(), 0);
    EXPECT_NEAR(a[0], r, 1e-5f) << path;
    EXPECT_NEAR(a[1], g, 1e-5f) << path;
    EXPECT_NEAR(a[2], b, 1e-5f) << path;
  }
}

TEST(GltfReader, AMissingImageIsAWarningNamingTheFile) {
  LoadReport report;
  Result<Scene> s = LoadScene(TexturedQuad("missing.gltf", {{"uri", "not%20there.png"}}), {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("not there.png, cannot be read"), std::string::npos)
      << report.warnings[0];
  EXPECT_EQ(AlbedoAt(s.value(), 0), (std::array<float, 3>{1, 1, 1})) << "the factor alone";
}

TEST(GltfReader, SpecialAndOversizedImagesAreRefusedBeforeAByteIsRead) {
  const std::string dir = Dir();
  std::filesystem::remove(dir + "/fifo.png");
  ASSERT_EQ(mkfifo((dir + "/fifo.png").c_str(), 0600), 0);
  std::filesystem::create_directories(dir + "/folder.png");
  {  // sparse: its size says 300 MiB, past the limit, and nothing is read
    std::ofstream(dir + "/huge.png").put('x');
    std::filesystem::resize_file(dir + "/huge.png", uint64_t(300) << 20);
  }
  for (const auto& [image, says] : std::vector<std::pair<std::string, std::string>>{
           {"fifo.png", "fifo.png: not a regular file"},
           {"folder.png", "folder.png: not a regular file"},
           {"huge.png", "huge.png: 314572800 bytes, more than the"}}) {
    Result<Scene> s = LoadScene(TexturedQuad("special.gltf", {{"uri", image}}));
    ASSERT_FALSE(s.ok()) << image;
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(s.status().message().find(says), std::string::npos) << s.status().message();
  }
}

TEST(GltfReader, AnImageNamedManyTimesIsDecodedOnceAndTheTexelsAreBudgeted) {
  SolidPng(10, 20, 30, "once.png");
  Doc d;
  // 40 materials, each with its own texture and image entry, all naming the same file spelled
  // four ways: one decode, so a budget of one image's texels (4) is enough.
  for (int i = 0; i < 40; ++i) {
    d.gltf["materials"].push_back({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", i}}}}}});
    d.gltf["textures"].push_back({{"source", i}});
    const char* spellings[] = {"once.png", "./once.png", "../prt_gltf_reader_test/once.png", "%6Fnce.png"};
    d.gltf["images"].push_back({{"uri", spellings[i % 4]}});
    d.Quad(float(i), i);
  }
  const std::string path = d.Write("many.gltf");
  LoadOptions tight;
  tight.max_texture_texels = 4;
  LoadReport report;
  Result<Scene> s = LoadScene(path, tight, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(report.warnings.empty());
  // Another image over the budget is refused, saying so.
  SolidPng(1, 2, 3, "second.png");
  Doc two;
  two.gltf["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}},
                           {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}}}}};
  two.gltf["textures"] = {{{"source", 0}}, {{"source", 1}}};
  two.gltf["images"] = {{{"uri", "once.png"}}, {{"uri", "second.png"}}};
  two.Quad(0, 0);
  two.Quad(1, 1);
  Result<Scene> over = LoadScene(two.Write("two.gltf"), tight);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("would take the textures past"), std::string::npos)
      << over.status().message();
}

TEST(GltfReader, Gltf1IsNamedAsSuch) {
  const std::string path = Dir() + "/old.gltf";
  std::ofstream(path) << R"({"asset": {"version": "1.0"}, "buffers": {"b": {"uri": "x.bin"}}})";
  Result<Scene> s = LoadScene(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kUnsupported);
  EXPECT_NE(s.status().message().find("glTF 1.0 is not supported"), std::string::npos)
      << s.status().message();
}

// A PNG of width x 1 texels from `rgb` (3 bytes each), as bytes.
std::string RowPng(const std::vector<uint8_t>& rgb, const std::string& name) {
  const std::string path = Dir() + "/" + name;
  EXPECT_TRUE(WritePng(path, int(rgb.size() / 3), 1, rgb).ok());
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The specular (F0 RGB, roughness) of the vertex at (x, 0, z).
std::array<float, 4> SpecularAt(const Scene& s, float x, float z) {
  for (size_t v = 0; v < s.vertex_count(); ++v)
    if (std::abs(s.positions[3 * v] - x) < 1e-6f && std::abs(s.positions[3 * v + 2] - z) < 1e-6f)
      return {s.specular[4 * v], s.specular[4 * v + 1], s.specular[4 * v + 2], s.specular[4 * v + 3]};
  ADD_FAILURE() << "no vertex at " << x << ", " << z;
  return {};
}

TEST(GltfReader, TheMetallicRoughnessTextureIsSampledTexelByTexel) {
  // A base colour texture of one colour and a metallic-roughness texture (linear: green roughness, blue
  // metalness) of one value, under factors: albedo = base (1 - m), F0 = mix(0.04, base, m).
  Doc d;
  const std::string base = SolidPng(200, 100, 50, "mr_base.png");
  const std::string mr = RowPng({0, 128, 255, 0, 128, 255}, "mr_solid.png");
  d.gltf["materials"] = {{{"pbrMetallicRoughness",
                           {{"baseColorTexture", {{"index", 0}}},
                            {"metallicRoughnessTexture", {{"index", 1}}},
                            {"metallicFactor", 0.5},
                            {"roughnessFactor", 0.8}}}}};
  d.gltf["textures"] = {{{"source", 0}}, {{"source", 1}}};
  d.gltf["images"] = {{{"uri", "data:image/png;base64," + Base64(base)}},
                      {{"uri", "data:image/png;base64," + Base64(mr)}}};
  d.Quad(0, 0);
  LoadOptions o;
  o.material_specular = true;
  LoadReport report;
  Result<Scene> s = LoadScene(d.Write("mr.gltf"), o, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  const float colour[3] = {SrgbToLinear(200 / 255.0), SrgbToLinear(100 / 255.0), SrgbToLinear(50 / 255.0)};
  const float metal = 0.5f, roughness = 0.8f * 128 / 255;
  const std::array<float, 3> albedo = AlbedoAt(s.value(), 0);
  const std::array<float, 4> specular = SpecularAt(s.value(), 0, 0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(albedo[a], colour[a] * (1 - metal), 1e-5f) << a;
    EXPECT_NEAR(specular[a], 0.04f * (1 - metal) + colour[a] * metal, 1e-5f) << a;
  }
  EXPECT_NEAR(specular[3], roughness, 1e-5f);

  // Metal on the left half of the texture, a dielectric on the right, clamped at the edges: the
  // corners at u = 0 average mostly metal texels (F0 near the white base), those at u = 1 mostly
  // dielectric ones (F0 near 0.04), and so do their albedos the other way round.
  Doc split;
  const std::string halves = RowPng({0, 255, 255, 0, 255, 0}, "mr_halves.png");
  split.gltf["materials"] = {{{"pbrMetallicRoughness", {{"metallicRoughnessTexture", {{"index", 0}}}}}}};
  split.gltf["samplers"] = {{{"wrapS", 33071}, {"wrapT", 33071}}};
  split.gltf["textures"] = {{{"source", 0}, {"sampler", 0}}};
  split.gltf["images"] = {{{"uri", "data:image/png;base64," + Base64(halves)}}};
  split.Quad(0, 0);
  Result<Scene> t = LoadScene(split.Write("mr_halves.gltf"), o);
  ASSERT_TRUE(t.ok()) << t.status().message();
  const std::array<float, 4> left = SpecularAt(t.value(), 0, 0), right = SpecularAt(t.value(), 1, 0);
  EXPECT_GT(left[0], 0.6f);
  EXPECT_LT(right[0], 0.45f);
  EXPECT_LT(left[0] + right[0], 1.1f);  // averaged texels, each side nearer its own
  EXPECT_NEAR(left[3], 1.0f, 1e-5f);
}

// Keeping its textures and taking its specular, a material's kept base colour is its diffuse part:
// a base colour image of its own, texel by texel base (1 - metallic) with the metalness from the
// metallic-roughness texture (here a row of metal, half metal and a dielectric), under the base
// factor; a material without an image takes factor (1 - metallicFactor). A dielectric keeps its
// image as it was.
TEST(GltfReader, KeptTexturesOfAMetalHoldItsDiffusePartTexelByTexel) {
  Doc d;
  const std::string base = RowPng({200, 100, 50, 200, 100, 50, 200, 100, 50}, "kept_base.png");
  const std::string mr = RowPng({0, 128, 255, 0, 128, 128, 0, 128, 0}, "kept_mr.png");
  d.gltf["materials"] = {{{"pbrMetallicRoughness",
                           {{"baseColorTexture", {{"index", 0}}},
                            {"metallicRoughnessTexture", {{"index", 1}}},
                            {"metallicFactor", 0.8}}}}};
  d.gltf["samplers"] = {{{"magFilter", 9728}, {"wrapS", 33071}, {"wrapT", 33071}}};
  d.gltf["textures"] = {{{"source", 0}, {"sampler", 0}}, {{"source", 1}, {"sampler", 0}}};
  d.gltf["images"] = {{{"uri", "data:image/png;base64," + Base64(base)}},
                      {{"uri", "data:image/png;base64," + Base64(mr)}}};
  d.Quad(0, 0);
  LoadOptions o;
  o.material_specular = true;
  o.keep_textures = true;
  Result<Scene> s = LoadScene(d.Write("kept_metal.gltf"), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_FALSE(s->materials.empty());
  const SurfaceMaterial& m = s->materials[0];
  ASSERT_GE(m.image, 0);
  Result<Texture> image = DecodeTexture(s->images[size_t(m.image)].bytes, "kept");
  ASSERT_TRUE(image.ok()) << image.status().message();
  ASSERT_EQ(image->width, 3);
  const float metal[3] = {0.8f, 0.8f * 128 / 255, 0.0f};
  const float colour[3] = {SrgbToLinear(200 / 255.0), SrgbToLinear(100 / 255.0), SrgbToLinear(50 / 255.0)};
  for (int x = 0; x < 3; ++x)
    for (int a = 0; a < 3; ++a) {
      const uint8_t expected = EncodeSrgb8(colour[a] * (1 - metal[x]));
      EXPECT_NEAR((*image->srgb)[size_t(3 * x + a)], expected, 1) << "texel " << x << ", channel " << a;
    }
  for (int a = 0; a < 3; ++a) EXPECT_FLOAT_EQ(m.base_colour[size_t(a)], 1.0f);

  // A metal without an image: its factor times 1 - metallicFactor.
  Doc untextured;
  untextured.gltf["materials"] = {
      {{"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.5, 0.5, 1}}, {"metallicFactor", 0.8}}}}};
  untextured.Quad(0, 0);
  Result<Scene> u = LoadScene(untextured.Write("kept_untextured.gltf"), o);
  ASSERT_TRUE(u.ok()) << u.status().message();
  ASSERT_FALSE(u->materials.empty());
  EXPECT_NEAR(u->materials[0].base_colour[0], 0.5f * 0.2f, 1e-6f);
  EXPECT_EQ(u->materials[0].image, -1);

  // A dielectric keeps its image's own bytes.
  Doc plain;
  plain.gltf["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}}}}};
  plain.gltf["textures"] = {{{"source", 0}}};
  plain.gltf["images"] = {{{"uri", "data:image/png;base64," + Base64(base)}}};
  plain.Quad(0, 0);
  Result<Scene> p = LoadScene(plain.Write("kept_plain.gltf"), o);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_GE(p->materials[0].image, 0);
  EXPECT_EQ(std::string(p->images[0].bytes.begin(), p->images[0].bytes.end()), base);
}

}  // namespace
}  // namespace prt

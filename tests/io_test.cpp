// Mesh readers on small generated files, including malformed ones; built-in scenes; glTF/Draco.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <tuple>

#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/mesh_io.h"
#include "io/ply_export.h"
#include "io/texture.h"
#include "pipeline/core/json_text.h"
#include "pipeline/light.h"

namespace prt {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("prt_io_test_" + name)).string();
}

std::string Write(const std::string& name, const std::string& bytes) {
  const std::string path = TempPath(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

const char* kCubeObj = R"(# a unit cube without normals
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";

TEST(Obj, CubeWithoutNormalsKeepsHardEdgesSplit) {
  LoadReport report;
  Result<Scene> s = LoadScene(Write("cube.obj", kCubeObj), {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->triangle_count(), 12u);
  EXPECT_EQ(s->vertex_count(), 24u);  // 8 corners x 3 faces: every edge is a 90 degree crease
  EXPECT_TRUE(report.normals_computed);
  // Each vertex's normal is its face's: axis-aligned, pointing out of the cube.
  for (size_t v = 0; v < s->vertex_count(); ++v) {
    const float* n = &s->normals[3 * v];
    const float* p = &s->positions[3 * v];
    int axis = -1;
    for (int a = 0; a < 3; ++a)
      if (std::abs(std::abs(n[a]) - 1) < 1e-6) axis = a;
    ASSERT_GE(axis, 0);
    EXPECT_EQ(n[axis] > 0, p[axis] > 0.5f);
  }
}

TEST(Obj, SmoothSurfaceSharesVertices) {
  LoadOptions o;
  o.crease_degrees = 180;
  Result<Scene> s = LoadScene(Write("cube_smooth.obj", kCubeObj), o);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->vertex_count(), 8u);
  const float* n = &s->normals[0];
  EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-6);
}

TEST(Obj, NormalsNegativeIndicesObjectsAndMaterials) {
  Write("mat.mtl", "newmtl red\nKd 0.9 0.1 0.1\n");
  const std::string obj = Write("mat.obj",
                                "mtllib prt_io_test_mat.mtl\no first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n"
                                "usemtl red\nf -3//1 -2//1 -1//1\no second\nv 0 0 1\nv 1 0 1\nv 0 1 1\n"
                                "f 4//1 5//1 6//1\n");
  Result<Scene> s = LoadScene(obj);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->triangle_count(), 2u);
  EXPECT_EQ(s->object_names, (std::vector<std::string>{"first", "second"}));
  EXPECT_EQ(s->object_id[s->triangles[0]], 0u);
  EXPECT_EQ(s->object_id[s->triangles[3]], 1u);
  EXPECT_FLOAT_EQ(s->albedo[3 * s->triangles[0]], 0.9f);
  EXPECT_FLOAT_EQ(s->albedo[3 * s->triangles[0] + 1], 0.1f);
}

struct BadCase {
  const char* name;
  const char* text;
  const char* message;  // a fragment the error must contain
};

class BadObj : public testing::TestWithParam<BadCase> {};

TEST_P(BadObj, IsRejectedWithFileAndLine) {
  const BadCase& c = GetParam();
  const std::string path = Write(std::string(c.name) + ".obj", c.text);
  Result<Scene> s = LoadScene(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().exit_code(), 2);
  EXPECT_NE(s.status().message().find(path), std::string::npos) << s.status().message();
  EXPECT_NE(s.status().message().find(c.message), std::string::npos) << s.status().message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadObj,
    testing::Values(BadCase{"malformed", "v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n", ":3: malformed number"},
                    BadCase{"range", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n", ":4: bad vertex index"},
                    BadCase{"nan", "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n", ":2: NaN"},
                    BadCase{"inf", "v 0 0 0\nv 1 0 inf\nv 1 1 0\nf 1 2 3\n", ":2: NaN"},
                    BadCase{"empty", "v 0 0 0\n", "no triangles"},
                    BadCase{"degenerate", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "all 1 degenerate"},
                    BadCase{"short_face", "v 0 0 0\nv 1 0 0\nf 1 2\n", ":3: a face needs"},
                    BadCase{"freeform", "cstype bspline\n", ":1: free-form"},
                    BadCase{"unknown", "v 0 0 0\nbogus 1 2\n", ":2: unknown statement"}),
    [](const testing::TestParamInfo<BadCase>& param) { return std::string(param.param.name); });

TEST(Mesh, DegenerateTrianglesAreDroppedAndCounted) {
  LoadReport report;
  Result<Scene> s = LoadScene(
      Write("degen.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n"), {}, &report);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->triangle_count(), 1u);
  EXPECT_EQ(report.degenerate_dropped, 2u);
}

TEST(Mesh, MissingFileAndUnknownFormat) {
  Result<Scene> a = LoadScene("/nonexistent/mesh.obj");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("/nonexistent/mesh.obj"), std::string::npos);
  EXPECT_FALSE(LoadScene("mesh.xyz").ok());
  EXPECT_FALSE(LoadScene("builtin:teapot").ok());
}

std::string PlyHeader(const std::string& format, int vertices, int faces, bool colour) {
  return "ply\nformat " + format + " 1.0\ncomment test\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\n" +
         (colour ? "property uchar red\nproperty uchar green\nproperty uchar blue\n" : "") + "element face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string BinaryQuadPly() {
  std::string bytes = PlyHeader("binary_little_endian", 4, 1, true);
  const float p[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& v : p) {
    bytes.append(reinterpret_cast<const char*>(v), 12);
    const unsigned char rgb[3] = {255, 128, 0};
    bytes.append(reinterpret_cast<const char*>(rgb), 3);
  }
  const unsigned char n = 4;
  const int32_t idx[4] = {0, 1, 2, 3};
  bytes.append(reinterpret_cast<const char*>(&n), 1);
  bytes.append(reinterpret_cast<const char*>(idx), 16);
  return bytes;
}

TEST(Ply, AsciiAndBinaryAgree) {
  const std::string ascii = PlyHeader("ascii", 4, 1, true) +
                            "0 0 0 255 128 0\n1 0 0 255 128 0\n1 1 0 255 128 0\n0 1 0 255 128 0\n4 0 1 2 3\n";
  Result<Scene> a = LoadScene(Write("a.ply", ascii));
  Result<Scene> b = LoadScene(Write("b.ply", BinaryQuadPly()));
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(a->triangle_count(), 2u);
  EXPECT_EQ(a->positions, b->positions);
  EXPECT_EQ(a->triangles, b->triangles);
  EXPECT_EQ(a->albedo, b->albedo);
  EXPECT_FLOAT_EQ(a->albedo[0], 1.0f);         // sRGB 255 -> linear 1
  EXPECT_NEAR(a->albedo[1], 0.2158605, 1e-5);  // sRGB 128 -> linear
  EXPECT_FLOAT_EQ(a->albedo[2], 0.0f);
}

TEST(Ply, EveryTruncationIsRejectedCleanly) {
  const std::string full = BinaryQuadPly();
  ASSERT_TRUE(LoadScene(Write("full.ply", full)).ok());
  for (size_t n = 0; n < full.size(); ++n) {
    Result<Scene> s = LoadScene(Write("trunc.ply", full.substr(0, n)));
    EXPECT_FALSE(s.ok()) << "prefix of " << n << " bytes was accepted";
  }
}

TEST(Ply, LyingCountsAreRejectedBeforeAllocating) {
  std::string bytes = PlyHeader("binary_little_endian", 2000000000, 1, false);
  bytes += std::string(64, '\0');
  Result<Scene> s = LoadScene(Write("huge.ply", bytes));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("claims 2000000000 rows"), std::string::npos) << s.status().message();
}

TEST(Ply, AListCountBeyondSizeTIsRefused) {
  // An ASCII list count of 1.8e76 (found by the loader fuzzer): refused as malformed, not converted.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n" +
      std::string("17") + std::string(75, '7') + " 0 1 2\n";
  Result<Scene> s = LoadScene(Write("count.ply", ply));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("truncated or malformed"), std::string::npos) << s.status().message();
}

TEST(Off, ReadsAPolygonMesh) {
  Result<Scene> s =
      LoadScene(Write("quad.off", "OFF\n# comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->triangle_count(), 2u);
  EXPECT_EQ(s->vertex_count(), 4u);
  EXPECT_FALSE(LoadScene(Write("bad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 9\n")).ok());
  EXPECT_FALSE(LoadScene(Write("short.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n")).ok());
  EXPECT_FALSE(LoadScene(Write("huge.off", "OFF\n999999999 1 0\n0 0 0\n")).ok());
}

// The OBJ cube written out as binary and as ASCII STL (one facet per triangle, no shared
// vertices, facet normals zero as many exporters leave them) reads back as the same mesh: corners
// welded, the hard edges split, normals computed pointing out.
TEST(Stl, BinaryAndAsciiReadAsTheCubeTheyWereWrittenFrom) {
  Result<Scene> cube = LoadScene(Write("cube_for_stl.obj", kCubeObj));
  ASSERT_TRUE(cube.ok()) << cube.status().message();
  std::string binary(80, ' '), ascii = "solid cube\n";
  const uint32_t count = uint32_t(cube->triangle_count());
  binary.append(reinterpret_cast<const char*>(&count), 4);
  for (size_t t = 0; t < cube->triangle_count(); ++t) {
    binary.append(12, '\0');
    ascii += "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const float* p = &cube->positions[3 * cube->triangles[3 * t + k]];
      binary.append(reinterpret_cast<const char*>(p), 12);
      ascii += "      vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
               std::to_string(p[2]) + "\n";
    }
    binary.append(2, '\0');
    ascii += "    endloop\n  endfacet\n";
  }
  ascii += "endsolid cube\n";
  for (const auto& [name, bytes] : {std::pair{"cube_b.stl", binary}, std::pair{"cube_a.stl", ascii}}) {
    LoadReport report;
    Result<Scene> s = LoadScene(Write(name, bytes), {}, &report);
    ASSERT_TRUE(s.ok()) << name << ": " << s.status().message();
    EXPECT_EQ(s->triangle_count(), 12u) << name;
    EXPECT_EQ(s->vertex_count(), 24u) << name;
    EXPECT_TRUE(report.normals_computed);
    for (size_t v = 0; v < s->vertex_count(); ++v) {
      const float* n = &s->normals[3 * v];
      const float* p = &s->positions[3 * v];
      for (int a = 0; a < 3; ++a) {
        if (std::abs(std::abs(n[a]) - 1) < 1e-6) {
          EXPECT_EQ(n[a] > 0, p[a] > 0.5f) << name;
        }
      }
    }
  }
  std::string cut = binary;
  cut.resize(cut.size() - 7);
  const auto says = [](const std::string& path, const std::string& words) {
    Result<Scene> s = LoadScene(path);
    ASSERT_FALSE(s.ok()) << path;
    EXPECT_NE(s.status().message().find(words), std::string::npos) << s.status().message();
  };
  says(Write("cut.stl", cut), "a binary STL of 12 triangles is 684 bytes");
  std::string nan = binary;
  const float bad = std::nanf("");
  std::memcpy(&nan[84 + 12], &bad, 4);
  says(Write("nan.stl", nan), "triangle 0 has a NaN");
  says(Write("open.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"), "ends inside a loop");
  says(Write("stray.stl", "solid x\nvertex 0 0 0\nendsolid\n"), "stray.stl:2: a vertex outside");
  says(Write("noend.stl", "solid x\n"), "no 'endsolid'");
  says(Write("tiny.stl", "abc"), "too short for a binary STL");
}

// What the bake ignores is said, naming the file: lines, points, a texture it cannot read.
TEST(Obj, IgnoredElementsAreWarnedAbout) {
  Write("tex.mtl", "newmtl wood\nKd 0.5 0.4 0.3\nmap_Kd wood.png\n");
  const std::string obj =
      Write("ignored.obj",
            "mtllib prt_io_test_tex.mtl\nusemtl wood\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1 2 3\n"
            "l 1 2\nl 2 3\np 1\n");
  LoadReport report;
  Result<Scene> s = LoadScene(obj, {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(report.warnings.size(), 3u);
  EXPECT_NE(report.warnings[0].find("wood.png of material wood cannot be read; its Kd is the albedo"),
            std::string::npos)
      << report.warnings[0];
  EXPECT_EQ(report.warnings[1], obj + ": 2 line elements (l) ignored: only faces bake");
  EXPECT_EQ(report.warnings[2], obj + ": 1 point elements (p) ignored: only faces bake");
  LoadReport clean;
  ASSERT_TRUE(LoadScene(Write("clean.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), {}, &clean).ok());
  EXPECT_TRUE(clean.warnings.empty());
}

// A grid of n x n quads over the unit square in the xz plane, with texture coordinates u = x and
// v = z, all in material `material` of prt_io_test_`mtl`.
std::string TexturedGrid(int n, const std::string& mtl, const std::string& material) {
  std::string obj = "mtllib prt_io_test_" + mtl + "\nusemtl " + material + "\n";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const std::string x = std::to_string(double(i) / n), z = std::to_string(double(j) / n);
      obj += "v " + x + " 0 " + z + "\nvt " + x + " " + z + "\n";
    }
  const auto at = [&](int i, int j) { return std::to_string(j * (n + 1) + i + 1); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::string a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      obj += "f " + a + "/" + a + " " + d + "/" + d + " " + c + "/" + c + " " + b + "/" + b + "\n";
    }
  return obj;
}

// A texture of four quadrants, read through OBJ's map_Kd: v runs up the image, so the vertex at
// (u, v) = (0.1, 0.1) shows the image's bottom-left quadrant; colours are sRGB-decoded and
// multiplied by Kd; a vertex shows the texels around it, not the one under it.
TEST(Texture, ObjMapKdIsFilteredSrgbTimesKd) {
  const int size = 64;
  std::vector<uint8_t> rgb(size_t(size) * size * 3);
  const uint8_t quadrant[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};  // TL, TR, BL, BR
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(size_t(y) * size + x) * 3 + c] = quadrant[(y >= size / 2) * 2 + (x >= size / 2)][c];
  ASSERT_TRUE(WritePng(TempPath("quadrants.png"), size, size, rgb).ok());
  Write("quad.mtl", "newmtl q\nKd 0.5 1 1\nmap_Kd prt_io_test_quadrants.png\n");
  LoadReport report;
  Result<Scene> s = LoadScene(Write("quad_tex.obj", TexturedGrid(10, "quad.mtl", "q")), {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  const auto albedo_at = [&](float x, float z) {
    for (size_t v = 0; v < s->vertex_count(); ++v)
      if (std::abs(s->positions[3 * v] - x) < 1e-4f && std::abs(s->positions[3 * v + 2] - z) < 1e-4f)
        return std::array<float, 3>{s->albedo[3 * v], s->albedo[3 * v + 1], s->albedo[3 * v + 2]};
    return std::array<float, 3>{-1, -1, -1};
  };
  const std::array<float, 3> bottom_left = albedo_at(0.2f, 0.2f), top_right = albedo_at(0.8f, 0.8f);
  EXPECT_NEAR(bottom_left[0], 0.0f, 1e-6f);  // blue, from the image's bottom-left
  EXPECT_NEAR(bottom_left[2], 1.0f, 1e-6f);
  EXPECT_NEAR(top_right[0], 0.0f, 1e-6f);  // green, from the image's top-right
  EXPECT_NEAR(top_right[1], 1.0f, 1e-6f);
  EXPECT_NEAR(albedo_at(0.8f, 0.2f)[0], 0.5f, 1e-6f);  // white times Kd
  EXPECT_NEAR(albedo_at(0.2f, 0.8f)[0], 0.5f, 1e-6f);  // red times Kd
  // On the boundary between red and green the vertex stands for both halves.
  const std::array<float, 3> edge = albedo_at(0.5f, 0.8f);
  EXPECT_NEAR(edge[0] / 0.5f + edge[1], 1.0f, 1e-3f);
  EXPECT_GT(edge[0], 0.1f);
  EXPECT_GT(edge[1], 0.2f);

  // One-texel checks on a coarse grid: a point sample would be black or white, the filtered
  // albedo is their mean; a mid-grey byte decodes through sRGB.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * size + x) * 3 + c] = (x + y) % 2 ? 255 : 0;
  ASSERT_TRUE(WritePng(TempPath("checks.png"), size, size, rgb).ok());
  std::fill(rgb.begin(), rgb.end(), uint8_t(128));
  ASSERT_TRUE(WritePng(TempPath("grey.png"), size, size, rgb).ok());
  Write(
      "checks.mtl",
      "newmtl c\nmap_Kd prt_io_test_checks.png\nnewmtl g\nKd 1 1 1\nmap_Kd -clamp on prt_io_test_grey.png\n");
  Result<Scene> checks = LoadScene(Write("checks.obj", TexturedGrid(2, "checks.mtl", "c")));
  ASSERT_TRUE(checks.ok()) << checks.status().message();
  for (float a : checks->albedo) EXPECT_NEAR(a, 0.5f, 0.05f);
  Result<Scene> grey = LoadScene(Write("grey.obj", TexturedGrid(2, "checks.mtl", "g")));
  ASSERT_TRUE(grey.ok()) << grey.status().message();
  for (float a : grey->albedo) EXPECT_NEAR(a, 0.2158605f, 1e-5f);  // sRGB 128/255
}

// OBJ's texture coordinates repeat unless map_Kd says -clamp on: u = 1.25 reads u = 0.25 (the
// black left half) or the right edge (white).
TEST(Texture, ObjRepeatsUnlessClamped) {
  const int size = 16;
  std::vector<uint8_t> rgb(size_t(size) * size * 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * size + x) * 3 + c] = x < size / 2 ? 0 : 255;
  ASSERT_TRUE(WritePng(TempPath("halves.png"), size, size, rgb).ok());
  Write("wrap.mtl",
        "newmtl r\nmap_Kd prt_io_test_halves.png\nnewmtl c\nmap_Kd -clamp on prt_io_test_halves.png\n");
  for (const auto& [material, want] : {std::pair{"r", 0.0f}, std::pair{"c", 1.0f}}) {
    Result<Scene> s = LoadScene(Write(std::string("wrap_") + material + ".obj",
                                      std::string("mtllib prt_io_test_wrap.mtl\nusemtl ") + material +
                                          "\nv 0 0 0\nv 1 0 0\nv 0 0 1\nvt 1.25 0.5\nf 1/1 3/1 2/1\n"));
    ASSERT_TRUE(s.ok()) << s.status().message();
    for (float a : s->albedo) EXPECT_NEAR(a, want, 1e-6f) << "material " << material;
  }
}

// 80 materials naming one texture 80 ways (backslashes as Windows exporters write them, ./, a
// detour through the parent folder): the file is decoded once, so a budget of one image's texels
// holds, and every face gets the texture.
TEST(Texture, ObjDecodesEachFileOnceHoweverItIsSpelled) {
  std::vector<uint8_t> rgb(4 * 3, 0);
  for (size_t i = 0; i < rgb.size(); i += 3) rgb[i] = 255;
  ASSERT_TRUE(WritePng(TempPath("once.png"), 2, 2, rgb).ok());
  const std::string folder = std::filesystem::path(TempPath("")).parent_path().filename().string();
  std::string mtl, obj = "mtllib prt_io_test_many.mtl\nvt 0.5 0.5\n";
  for (int i = 0; i < 80; ++i) {
    const std::string spellings[4] = {"prt_io_test_once.png", ".\\prt_io_test_once.png",
                                      "./prt_io_test_once.png", "../" + folder + "/prt_io_test_once.png"};
    mtl += "newmtl m" + std::to_string(i) + "\nmap_Kd " + spellings[i % 4] + "\n";
    obj +=
        "v 0 " + std::to_string(i) + " 0\nv 1 " + std::to_string(i) + " 0\nv 0 " + std::to_string(i) + " 1\n";
    obj += "usemtl m" + std::to_string(i) + "\nf " + std::to_string(3 * i + 1) + "/1 " +
           std::to_string(3 * i + 3) + "/1 " + std::to_string(3 * i + 2) + "/1\n";
  }
  Write("many.mtl", mtl);
  LoadOptions tight;
  tight.max_texture_texels = 4;
  LoadReport report;
  Result<Scene> s = LoadScene(Write("many.obj", obj), tight, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  for (size_t v = 0; v < s->vertex_count(); ++v) EXPECT_EQ(s->albedo[3 * v], 1.0f) << "vertex " << v;
  // A second file is more than the budget allows: refused, saying why.
  ASSERT_TRUE(WritePng(TempPath("other.png"), 2, 2, rgb).ok());
  Write("two.mtl", "newmtl a\nmap_Kd prt_io_test_once.png\nnewmtl b\nmap_Kd prt_io_test_other.png\n");
  Result<Scene> over = LoadScene(
      Write("two.obj",
            "mtllib prt_io_test_two.mtl\nvt 0 0\nv 0 0 0\nv 1 0 0\nv 0 0 1\nusemtl a\nf 1/1 3/1 2/1\n"
            "usemtl b\nf 1/1 2/1 3/1\n"),
      tight);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("would take the textures past"), std::string::npos)
      << over.status().message();
}

TEST(Texture, MissingBrokenAndHugeTexturesAreSaid) {
  Write("missing.mtl", "newmtl m\nKd 0.3 0.3 0.3\nmap_Kd prt_io_test_nowhere.png\n");
  LoadReport report;
  Result<Scene> s = LoadScene(Write("missing.obj", TexturedGrid(1, "missing.mtl", "m")), {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(
      report.warnings[0].find("prt_io_test_nowhere.png of material m cannot be read; its Kd is the albedo"),
      std::string::npos)
      << report.warnings[0];
  for (float a : s->albedo) EXPECT_FLOAT_EQ(a, 0.3f);
  Write("broken.png", "\x89PNG\r\n\x1a\nnot really");
  Write("broken.mtl", "newmtl b\nmap_Kd prt_io_test_broken.png\n");
  Result<Scene> broken = LoadScene(Write("broken.obj", TexturedGrid(1, "broken.mtl", "b")));
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("prt_io_test_broken.png: a PNG chunk is cut short"),
            std::string::npos)
      << broken.status().message();
  // PNG headers claiming 16385 x 1000 and 5000 x 5000 pixels: refused from the header (one side
  // too long, too many pixels), nothing decoded.
  std::vector<uint8_t> tiny(3, 200);
  ASSERT_TRUE(WritePng(TempPath("tiny.png"), 1, 1, tiny).ok());
  std::ifstream in(TempPath("tiny.png"), std::ios::binary);
  const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [w, h] : {std::pair{16385u, 1000u}, std::pair{5000u, 5000u}}) {
    std::string forged = png;
    for (int b = 0; b < 4; ++b) {
      forged[size_t(16 + b)] = char((w >> (24 - 8 * b)) & 0xff);
      forged[size_t(20 + b)] = char((h >> (24 - 8 * b)) & 0xff);
    }
    Result<Texture> huge =
        DecodeTexture({reinterpret_cast<const uint8_t*>(forged.data()), forged.size()}, "huge.png");
    ASSERT_FALSE(huge.ok());
    EXPECT_NE(huge.status().message().find(std::to_string(w) + "x" + std::to_string(h) +
                                           " texture is past the limit"),
              std::string::npos)
        << huge.status().message();
  }
}

// glTF: the baseColorTexture (uv (0, 0) at the image's top left) times baseColorFactor.
TEST(Texture, GltfBaseColorTextureTimesFactor) {
  const int size = 32;
  std::vector<uint8_t> rgb(size_t(size) * size * 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      uint8_t* p = &rgb[(size_t(y) * size + x) * 3];
      p[0] = 200, p[1] = y < size / 2 ? 100 : 0, p[2] = 50;  // green only in the top half
    }
  ASSERT_TRUE(WritePng(TempPath("gltf_tex.png"), size, size, rgb).ok());
  // A quad in the xz plane: positions, texture coordinates (v = z) and indices in one buffer.
  const float positions[12] = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1};
  const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
  const uint16_t indices[6] = {0, 2, 1, 0, 3, 2};
  std::string bin(reinterpret_cast<const char*>(positions), sizeof positions);
  bin.append(reinterpret_cast<const char*>(uv), sizeof uv);
  bin.append(reinterpret_cast<const char*>(indices), sizeof indices);
  Write("gltf_tex.bin", bin);
  const std::string gltf = Write("tex.gltf", R"({
  "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
  "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1, 1, 1], "baseColorTexture": {"index": 0}}}],
  "textures": [{"source": 0, "sampler": 0}], "samplers": [{"wrapS": 33071, "wrapT": 33071}],
  "images": [{"uri": "prt_io_test_gltf_tex.png"}],
  "buffers": [{"uri": "prt_io_test_gltf_tex.bin", "byteLength": 92}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                  {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 0, 1]},
                {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]
})");
  LoadReport report;
  Result<Scene> s = LoadScene(gltf, {}, &report);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
  const auto linear = [](double byte) {
    const double c = byte / 255;
    return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  };
  for (size_t v = 0; v < s->vertex_count(); ++v) {
    const float* a = &s->albedo[3 * v];
    EXPECT_NEAR(a[0], 0.5f * linear(200), 1e-5f);
    EXPECT_NEAR(a[2], linear(50), 1e-5f);
    // z = 0 is v = 0, the image's top: mostly green there, mostly none at z = 1 (each vertex
    // stands for the texels nearer to it, here a good part of the image, clamped at the edges).
    if (s->positions[3 * v + 2] < 0.5f) {
      EXPECT_GT(a[1], 0.75f * linear(100)) << "vertex " << v;
    } else {
      EXPECT_LT(a[1], 0.25f * linear(100)) << "vertex " << v;
    }
  }
}

TEST(Gltf, ReadsDracoCompressedGlb) {
  Result<Scene> s = LoadScene(std::string(PRT_TEST_DATA) + "/suzanne-draco.glb");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->triangle_count(), 14842u);
  EXPECT_GE(s->vertex_count(), 7000u);
  for (float v : s->normals) ASSERT_TRUE(std::isfinite(v));
}

TEST(Gltf, GarbageIsRejected) {
  Result<Scene> s = LoadScene(Write("garbage.glb", "glTF this is not a real file"));
  EXPECT_FALSE(s.ok());
}

TEST(Builtin, SceneSizesAreCoarseLikeThePapers) {
  Result<Scene> box = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(box.ok());
  EXPECT_EQ(box->vertex_count(), 166u);
  EXPECT_EQ(box->triangle_count(), 240u);
  for (const char* name : {"builtin:sphere-on-plane", "builtin:sphere"}) {
    Result<Scene> s = LoadScene(name);
    ASSERT_TRUE(s.ok()) << name;
    EXPECT_GT(s->triangle_count(), 100u);
  }
}

TEST(Environment, BadSpecsAreRejected) {
  EXPECT_FALSE(LoadEnvironment("constant:abc").ok());
  EXPECT_FALSE(LoadEnvironment("constant:-1").ok());
  EXPECT_FALSE(LoadEnvironment("/nonexistent.exr").ok());
  EXPECT_FALSE(LoadEnvironment(Write("bad.exr", "not an exr")).ok());
  EXPECT_TRUE(LoadEnvironment("constant:2.5").ok());
}

// A light at the radiance bound projects to finite coefficients at every band; one past it is refused
// at load, as a constant and as a map's pixel.
TEST(Environment, RadianceIsBoundedSoThatItsProjectionStaysFinite) {
  Result<Environment> brightest = LoadEnvironment("constant:1e30");
  ASSERT_TRUE(brightest.ok());
  const ShLight light = ProjectEnvironment(brightest.value(), kMaxLmax);
  for (float c : light.coeffs) EXPECT_TRUE(std::isfinite(c));
  // The l = 0 coefficient of a constant L is L sqrt(4 pi): the projection is the exact one.
  EXPECT_NEAR(light.coeffs[0] / (1e30 * std::sqrt(4 * std::numbers::pi)), 1.0, 1e-5);
  const Result<Environment> past = LoadEnvironment("constant:3e38");
  ASSERT_FALSE(past.ok());
  EXPECT_NE(past.status().message().find("above 1e30"), std::string::npos) << past.status().message();
  std::vector<float> rgb(64 * 32 * 3, 1.0f);
  rgb[3 * 700 + 1] = 1e38f;
  const std::string path = TempPath("bright.exr");
  ASSERT_TRUE(WriteExr(path, 64, 32, rgb).ok());
  const Result<Environment> map = LoadEnvironment(path);
  ASSERT_FALSE(map.ok());
  EXPECT_NE(map.status().message().find("a pixel of radiance 1e+38"), std::string::npos)
      << map.status().message();
  rgb[3 * 700 + 1] = 1e30f;
  ASSERT_TRUE(WriteExr(path, 64, 32, rgb).ok());
  EXPECT_TRUE(LoadEnvironment(path).ok());
}

TEST(PlyExport, RoundTripsAndNamesTheCoefficients) {
  Result<Scene> box = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(box.ok());
  for (int channels : {1, 3}) {
    Transfer t;
    t.lmax = 2;
    t.channels = channels;
    t.coeffs.resize(box->vertex_count() * t.stride());
    for (size_t i = 0; i < t.coeffs.size(); ++i) t.coeffs[i] = float(i % 97) * 0.01f;
    const std::vector<uint8_t> colours(box->vertex_count() * 3, 200);
    const std::string path = TempPath("export.ply");
    ASSERT_TRUE(WriteBakedPly(path, box.value(), t, colours).ok());
    Result<std::string> bytes = ReadFile(path);
    ASSERT_TRUE(bytes.ok());
    const std::string header = bytes->substr(0, bytes->find("end_header"));
    EXPECT_NE(header.find(channels == 1 ? "property float t8\n" : "property float t_b8\n"),
              std::string::npos);
    EXPECT_EQ(header.find(channels == 1 ? "property float t9\n" : "property float t_b9\n"),
              std::string::npos);
    Result<Scene> back = LoadScene(path);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->triangles, box->triangles);
    EXPECT_EQ(back->positions, box->positions);
    EXPECT_EQ(back->normals, box->normals);
  }
}

TEST(AtomicFile, NothingAppearsUnlessCommitted) {
  const std::string path = TempPath("atomic.bin");
  std::filesystem::remove(path);
  {
    AtomicFile f(path);
    ASSERT_TRUE(f.Open().ok());
    ASSERT_TRUE(f.Write("abc", 3).ok());
  }  // destroyed without Commit
  EXPECT_FALSE(std::filesystem::exists(path));
  ASSERT_TRUE(WriteFileAtomically(path, "xyz").ok());
  EXPECT_EQ(std::filesystem::file_size(path), 3u);
}

}  // namespace
}  // namespace prt

namespace prt {
namespace {

TEST(Io, NormalsAreLinearInVertexValence) {
  // A flat disc as one fan of 200,000 triangles around its centre: the centre has valence 200,000.
  // Comparing every face with every other there took minutes; it loads in well under a second.
  constexpr int kFan = 200000;
  std::string obj = "v 0 0 0\n";
  obj.reserve(size_t(kFan) * 60);
  for (int i = 0; i < kFan; ++i) {
    const double a = 2 * std::numbers::pi * i / kFan;
    obj += "v " + std::to_string(std::cos(a)) + " 0 " + std::to_string(-std::sin(a)) + "\n";
  }
  for (int i = 0; i < kFan; ++i)
    obj += "f 1 " + std::to_string(2 + i) + " " + std::to_string(2 + (i + 1) % kFan) + "\n";
  const std::string path = ::testing::TempDir() + "/fan.obj";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(f);
  ASSERT_EQ(std::fwrite(obj.data(), 1, obj.size(), f), obj.size());
  std::fclose(f);
  const auto start = std::chrono::steady_clock::now();
  Result<Scene> s = LoadScene(path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_LT(seconds, 2.0);  // a regression guard with room for a slow machine; quadratic was minutes
  EXPECT_EQ(s->triangle_count(), size_t(kFan));
  for (size_t v = 0; v < s->vertex_count(); ++v) ASSERT_NEAR(s->normals[3 * v + 1], 1.0f, 1e-6f) << v;
}

// Each byte of an invalid sequence is escaped alone, by the rules of RFC 3629; the escape is read
// back here independently of the code: every code point U+10FF80..U+10FFFF stands for one byte.
std::string Unescaped(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size();) {
    const auto b = [&](size_t k) { return uint32_t(uint8_t(text[i + k])); };
    if (b(0) == 0xf4 && i + 3 < text.size()) {
      const uint32_t c = ((b(0) & 7) << 18) | ((b(1) & 63) << 12) | ((b(2) & 63) << 6) | (b(3) & 63);
      if (c >= 0x10ff80) {
        out += char(c - 0x10ff00);
        i += 4;
        continue;
      }
    }
    out += text[i++];
  }
  return out;
}

TEST(Utf8, ValidTextPassesAndEveryInvalidByteIsEscapedLosslessly) {
  const std::string valid = "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82 plain";
  EXPECT_EQ(EscapeInvalidUtf8(valid), valid);
  for (const std::string bad :
       {"\xe9", "\xc0\xaf" /* overlong */, "\xed\xa0\x80" /* surrogate */,
        "\xf4\x90\x80\x80" /* past U+10FFFF */, "\xe2\x82" /* cut short */, "\x80", "\xff\xfe"}) {
    const std::string name = "a" + bad + "b";
    const std::string escaped = EscapeInvalidUtf8(name);
    EXPECT_EQ(escaped.size(), 2 + 4 * bad.size()) << "each byte on its own";
    EXPECT_EQ(Unescaped(escaped), name);
    EXPECT_EQ(EscapeInvalidUtf8(escaped), escaped) << "escaped text is valid UTF-8";
    EXPECT_EQ(nlohmann::json::parse("\"" + escaped + "\"").get<std::string>(), escaped);
  }
}

TEST(Utf8, JsonWithNamesThatAreNotUtf8IsDumpedNotThrown) {
  nlohmann::ordered_json j = {{"input", "caf\xe9.obj"}, {"list", {"ok", "\xff"}}};
  j["\xfekey"] = 1;
  EXPECT_THROW(std::ignore = j.dump(), nlohmann::json::type_error);
  const nlohmann::ordered_json back = nlohmann::ordered_json::parse(DumpJson(j, 2));
  EXPECT_EQ(Unescaped(back["input"].get<std::string>()), "caf\xe9.obj");
  EXPECT_EQ(Unescaped(back["list"][1].get<std::string>()), "\xff");
  EXPECT_EQ(Unescaped(back.begin().key()), "input");
  EXPECT_EQ(Unescaped(std::next(back.begin(), 2).key()), "\xfekey");
}

}  // namespace
}  // namespace prt

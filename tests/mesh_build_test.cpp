// BuildScene's phases alone (io/mesh_build.h): which faces are degenerate, the crease normals
// against their definition computed by hand, and how corners weld into vertices.
#include "io/mesh_build.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

namespace prt {
namespace {

RawMesh Soup(std::vector<float> positions, std::vector<uint32_t> corners) {
  RawMesh m;
  m.positions = std::move(positions);
  m.corner_position = std::move(corners);
  return m;
}

std::array<double, 3> Unit(std::array<double, 3> v) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

void ExpectNormal(const CornerNormals& normals, size_t face, int corner, std::array<double, 3> expected) {
  float n[3];
  normals.Normal(face, corner, n);
  expected = Unit(expected);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(n[a], expected[a], 1e-6) << "face " << face << " corner " << corner;
}

TEST(MeshBuild, DegenerateFacesAreThoseWithARepeatedIndexOrNoArea) {
  // 0-1-2 a unit right triangle; 0-1-3 collinear; 0-0-2 repeats; 0-1-4 a sliver of height 1e-7
  // over a unit base: twice its area (1e-7) is above 1e-12 times its longest edge squared, kept;
  // 0-1-5 of height 1e-13: below, dropped.
  const RawMesh m = Soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 0.5f, 1e-7f, 0, 0.5f, 1e-13f, 0},
                         {0, 1, 2, 0, 1, 3, 0, 0, 2, 0, 1, 4, 0, 1, 5});
  const KeptFaces kept = KeepNondegenerateFaces(m);
  ASSERT_EQ(kept.face, (std::vector<uint32_t>{0, 3}));
  // The kept normal is (b - a) x (c - a): length twice the area, pointing along +z here.
  EXPECT_DOUBLE_EQ(kept.normal[2], 1.0);
  EXPECT_DOUBLE_EQ(kept.normal[0], 0.0);
  EXPECT_NEAR(kept.normal[5], 1e-7, 1e-13);
}

// Two triangles folded about the shared edge (0,0,0)-(1,0,0) so that their normals make `angle`:
// the first lies in z = 0, the second leans by `angle` about the x axis.
RawMesh Fold(double angle, double second_scale = 1) {
  const float c = float(std::cos(angle) * second_scale), s = float(std::sin(angle) * second_scale);
  return Soup({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -c, s}, {0, 1, 2, 1, 0, 3});
}

TEST(MeshBuild, CreaseNormalsSumTheFacesWithinTheAngleWeightedByArea) {
  const double deg = std::numbers::pi / 180;
  {
    // 40 degrees apart, under a 60 degree crease: the shared corners get the area-weighted sum
    // of both face normals, the corners on one face alone keep that face's normal. The second
    // face is twice as large, so it weighs twice.
    const RawMesh m = Fold(40 * deg, 2.0);
    const KeptFaces kept = KeepNondegenerateFaces(m);
    const CornerNormals normals(m, kept, 60);
    const std::array<double, 3> n0 = {kept.normal[0], kept.normal[1], kept.normal[2]},
                                n1 = {kept.normal[3], kept.normal[4], kept.normal[5]};
    EXPECT_NEAR(std::sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]), 2.0, 1e-6);
    const std::array<double, 3> sum = {n0[0] + n1[0], n0[1] + n1[1], n0[2] + n1[2]};
    ExpectNormal(normals, 0, 0, sum);
    ExpectNormal(normals, 0, 1, sum);
    ExpectNormal(normals, 0, 2, n0);
    ExpectNormal(normals, 1, 0, sum);
    ExpectNormal(normals, 1, 2, n1);
  }
  {
    // 90 degrees apart: a crease; every corner keeps its own face's normal.
    const RawMesh m = Fold(90 * deg);
    const KeptFaces kept = KeepNondegenerateFaces(m);
    const CornerNormals normals(m, kept, 60);
    for (int k = 0; k < 3; ++k) {
      ExpectNormal(normals, 0, k, {0, 0, 1});
      ExpectNormal(normals, 1, k, {kept.normal[3], kept.normal[4], kept.normal[5]});
    }
  }
}

TEST(MeshBuild, ACornerSumsOnlyTheFacesWithinTheCreaseOfItsOwnFace) {
  // Around the origin: two coplanar faces in z = 0 and a third standing at 90 degrees (in x = 0, facing +x).
  // The position is not smooth, so each corner compares faces: the flat ones sum each other (both
  // +z), the standing one keeps its own.
  const RawMesh m = Soup({0, 0, 0, 1, 0, 0, 0, 1, 0, -1, -1, 0, 0, 0, 1}, {0, 1, 2, 0, 3, 1, 0, 2, 4});
  const KeptFaces kept = KeepNondegenerateFaces(m);
  ASSERT_EQ(kept.size(), 3u);
  const CornerNormals normals(m, kept, 60);
  ExpectNormal(normals, 0, 0, {0, 0, 1});
  ExpectNormal(normals, 1, 0, {0, 0, 1});
  ExpectNormal(normals, 2, 0, {1, 0, 0});  // (0,1,0) x (0,0,1)
}

TEST(MeshBuild, AFilesNormalsAreKeptNormalisedAndAZeroOneFallsBackToTheFace) {
  RawMesh m = Soup({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
  m.normals = {0, 0, 2, 0, 3, 4, 0, 0, 0};
  m.corner_normal = {0, 1, 2};
  const KeptFaces kept = KeepNondegenerateFaces(m);
  const CornerNormals normals(m, kept, 60);
  ExpectNormal(normals, 0, 0, {0, 0, 1});
  ExpectNormal(normals, 0, 1, {0, 0.6, 0.8});
  ExpectNormal(normals, 0, 2, {0, 0, 1});
}

TEST(MeshBuild, CornersWeldWhenEveryAttributeAgrees) {
  const RawMesh m = Soup({0, 0, 0, 1, 0, 0}, {});
  Scene scene;
  VertexWelder weld(m, scene);
  const float up[6] = {0, 0, 1, 0.5f, 0.5f, 0.5f}, up_negative_zero[6] = {-0.0f, 0, 1, 0.5f, 0.5f, 0.5f},
              red[6] = {0, 0, 1, 0.9f, 0.1f, 0.1f}, side[6] = {1, 0, 0, 0.5f, 0.5f, 0.5f};
  weld.AddCorner(1, up, 0);                // vertex 0: the first use
  weld.AddCorner(0, up, 0);                // vertex 1: another position
  weld.AddCorner(1, up_negative_zero, 0);  // -0 == +0: vertex 0 again
  weld.AddCorner(1, red, 0);               // another colour: vertex 2
  weld.AddCorner(1, side, 0);              // another normal: vertex 3
  weld.AddCorner(1, up, 1);                // another object: vertex 4
  weld.AddCorner(1, red, 0);               // vertex 2 again
  EXPECT_EQ(scene.triangles, (std::vector<uint32_t>{0, 1, 0, 2, 3, 4, 2}));
  ASSERT_EQ(scene.vertex_count(), 5u);
  EXPECT_EQ(scene.positions[0], 1.0f);
  EXPECT_EQ(scene.positions[3], 0.0f);
  EXPECT_EQ(scene.object_id, (std::vector<uint32_t>{0, 0, 0, 0, 1}));
  EXPECT_EQ(scene.albedo[6], 0.9f);
}

TEST(MeshBuild, TheSoupIsCheckedBeforeAnythingIsBuilt) {
  RawMesh m = Soup({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 3});
  EXPECT_NE(CheckRawMesh(m, "soup").message().find("soup: triangle 0 uses vertex 3 of 3"), std::string::npos);
  m.corner_position = {0, 1, 2};
  m.face_albedo = {0, NAN, 0};
  EXPECT_NE(CheckRawMesh(m, "soup").message().find("a colour is NaN"), std::string::npos);
  m.face_albedo.clear();
  m.normals = {0, 0, 1};
  m.corner_normal = {0, 0, 1};
  EXPECT_NE(CheckRawMesh(m, "soup").message().find("uses normal 1 of 1"), std::string::npos);
  m.corner_normal = {0, 0, 0};
  EXPECT_TRUE(CheckRawMesh(m, "soup").ok());
}

}  // namespace
}  // namespace prt

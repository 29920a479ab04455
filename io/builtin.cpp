// Built-in scenes: the paper's box on a plane, a Cornell-style room, a sphere on a plane, and a
// lone sphere (convex, for the furnace test), and an integrating sphere (interreflection's exact test).
// Coarse on purpose: refinement is what adds the detail.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include "io/mesh_io.h"

namespace prt {
namespace {

using Vec3 = std::array<float, 3>;

// A grid of nu x nv quads spanning origin + [0,1] u + [0,1] v with one hard normal, as object `object`.
void AddQuadGrid(RawMesh& m, Vec3 origin, Vec3 u, Vec3 v, int nu, int nv, Vec3 normal, uint32_t object) {
  const uint32_t base = uint32_t(m.positions.size() / 3);
  const uint32_t normal_id = uint32_t(m.normals.size() / 3);
  m.normals.insert(m.normals.end(), normal.begin(), normal.end());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i)
      for (int a = 0; a < 3; ++a)
        m.positions.push_back(origin[a] + u[a] * float(i) / float(nu) + v[a] * float(j) / float(nv));
  const Vec3 uxv = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const bool flip = uxv[0] * normal[0] + uxv[1] * normal[1] + uxv[2] * normal[2] < 0;
  const auto at = [&](int i, int j) { return base + uint32_t(j * (nu + 1) + i); };
  const auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (flip) std::swap(b, c);
    m.corner_position.insert(m.corner_position.end(), {a, b, c});
    m.corner_normal.insert(m.corner_normal.end(), {normal_id, normal_id, normal_id});
    m.face_object.push_back(object);
  };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      tri(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      tri(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
}

void AddGround(RawMesh& m, uint32_t object) {
  AddQuadGrid(m, {-1, 0, -1}, {2, 0, 0}, {0, 0, 2}, 10, 10, {0, 1, 0}, object);
}

// An icosahedron subdivided `levels` times and pushed onto the sphere; normals are radial.
void AddSphere(RawMesh& m, Vec3 centre, float radius, int levels, uint32_t object) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<Vec3> p = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& q : p) {
    const float l = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    for (float& c : q) c /= l;
  }
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoint;
    const auto mid = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = midpoint.emplace(key, uint32_t(p.size()));
      if (inserted) {
        Vec3 q = {p[a][0] + p[b][0], p[a][1] + p[b][1], p[a][2] + p[b][2]};
        const float l = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        for (float& c : q) c /= l;
        p.push_back(q);
      }
      return it->second;
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& tri : f) {
      const uint32_t a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  const uint32_t base = uint32_t(m.positions.size() / 3), nbase = uint32_t(m.normals.size() / 3);
  for (const auto& q : p) {
    for (int a = 0; a < 3; ++a) m.positions.push_back(centre[a] + radius * q[a]);
    m.normals.insert(m.normals.end(), q.begin(), q.end());
  }
  for (const auto& tri : f) {
    for (uint32_t c : tri) {
      m.corner_position.push_back(base + c);
      m.corner_normal.push_back(nbase + c);
    }
    m.face_object.push_back(object);
  }
}

// The inside of a unit sphere with the cap y > 1 - 2 f cut away (an opening covering the fraction f
// of the sphere's area), as a latitude-longitude grid whose first ring is the opening's rim;
// normals point to the centre, and triangles turn counter-clockwise seen from inside.
void AddIntegratingSphere(RawMesh& m, float f, int rings, int segments, uint32_t object) {
  const uint32_t base = uint32_t(m.positions.size() / 3), nbase = uint32_t(m.normals.size() / 3);
  const double rim = std::acos(1.0 - 2.0 * f);  // polar angle from +y
  for (int r = 0; r < rings; ++r) {
    const double theta = rim + (std::numbers::pi - rim) * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * std::numbers::pi * s / segments;
      const Vec3 q = {float(std::sin(theta) * std::cos(phi)), float(std::cos(theta)),
                      float(std::sin(theta) * std::sin(phi))};
      m.positions.insert(m.positions.end(), q.begin(), q.end());
      m.normals.insert(m.normals.end(), {-q[0], -q[1], -q[2]});
    }
  }
  m.positions.insert(m.positions.end(), {0, -1, 0});  // the bottom pole
  m.normals.insert(m.normals.end(), {0, 1, 0});
  const uint32_t pole = uint32_t(rings * segments);
  const auto at = [&](int r, int s) { return r == rings ? pole : uint32_t(r * segments + (s % segments)); };
  const auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    for (uint32_t v : {a, b, c}) {
      m.corner_position.push_back(base + v);
      m.corner_normal.push_back(nbase + v);
    }
    m.face_object.push_back(object);
  };
  // Along +phi (s + 1) then down (r + 1) turns counter-clockwise seen from outside: (s+1 x down)
  // is the outward normal; so each triangle lists its corners the other way round.
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      if (r + 1 == rings) {
        tri(at(r, s), pole, at(r, s + 1));
      } else {
        tri(at(r, s), at(r + 1, s), at(r, s + 1));
        tri(at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
      }
    }
}

// Gives the triangles added since `first` the albedo `rgb` (linear), filling in the default grey
// for any earlier triangle that has none.
void Paint(RawMesh& m, size_t first, Vec3 rgb) {
  const size_t triangles = m.corner_position.size() / 3;
  m.face_albedo.resize(3 * first, 0.8f);
  for (size_t t = first; t < triangles; ++t)
    m.face_albedo.insert(m.face_albedo.end(), rgb.begin(), rgb.end());
}

// A block standing on y = 0: footprint 2 half x 2 half centred on (x, z), turned by `degrees`
// about +y, `height` tall; top and four sides of 2 x 2 quads, open at the bottom like the box.
void AddBlock(RawMesh& m, float x, float z, float half, float height, float degrees, uint32_t object) {
  const float a = degrees * 3.14159265f / 180;
  const Vec3 ex = {std::cos(a), 0, -std::sin(a)}, ez = {std::sin(a), 0, std::cos(a)}, up = {0, 1, 0};
  const auto at = [&](float u, float v, float y) {
    return Vec3{x + half * (u * ex[0] + v * ez[0]), y, z + half * (u * ex[2] + v * ez[2])};
  };
  const auto scaled = [](Vec3 d, float s) { return Vec3{d[0] * s, d[1] * s, d[2] * s}; };
  const auto minus = [](Vec3 d) { return Vec3{-d[0], -d[1], -d[2]}; };
  const Vec3 across_x = scaled(ex, 2 * half), across_z = scaled(ez, 2 * half), tall = scaled(up, height);
  AddQuadGrid(m, at(-1, -1, height), across_x, across_z, 2, 2, up, object);
  AddQuadGrid(m, at(-1, 1, 0), across_x, tall, 2, 2, ez, object);
  AddQuadGrid(m, at(-1, -1, 0), across_x, tall, 2, 2, minus(ez), object);
  AddQuadGrid(m, at(1, -1, 0), across_z, tall, 2, 2, ex, object);
  AddQuadGrid(m, at(-1, -1, 0), across_z, tall, 2, 2, minus(ex), object);
}

}  // namespace

std::string BuiltinSceneNames(const std::string& separator, const std::string& prefix) {
  std::string out;
  for (const char* name : kBuiltinScenes) out += (out.empty() ? "" : separator) + prefix + name;
  return out;
}

Result<RawMesh> BuiltinScene(const std::string& name) {
  RawMesh m;
  if (name == "box-on-plane") {
    // The paper's test scene: a box standing on a plane, 166 vertices / 240 triangles. The box is
    // open at the bottom (that face would be hidden in the plane) and its faces are 2x2 quads with
    // hard normals.
    m.object_names = {"ground", "box"};
    AddGround(m, 0);
    const float h = 0.3f, top = 0.6f;
    AddQuadGrid(m, {-h, top, -h}, {2 * h, 0, 0}, {0, 0, 2 * h}, 2, 2, {0, 1, 0}, 1);
    AddQuadGrid(m, {-h, 0, h}, {2 * h, 0, 0}, {0, top, 0}, 2, 2, {0, 0, 1}, 1);
    AddQuadGrid(m, {-h, 0, -h}, {2 * h, 0, 0}, {0, top, 0}, 2, 2, {0, 0, -1}, 1);
    AddQuadGrid(m, {h, 0, -h}, {0, 0, 2 * h}, {0, top, 0}, 2, 2, {1, 0, 0}, 1);
    AddQuadGrid(m, {-h, 0, -h}, {0, 0, 2 * h}, {0, top, 0}, 2, 2, {-1, 0, 0}, 1);
  } else if (name == "room") {
    // A Cornell-style room, 2 x 2 x 2, open at the front (+z): white floor, ceiling and back wall,
    // a red left and a green right wall (the Cornell box's reflectances), and two white blocks
    // standing on the floor, turned as in the original. All surfaces face into the room, and the
    // scene's camera stands just inside the opening. Light enters only through the opening, so
    // every corner and contact of the room is a test of the transfer's origins.
    m.object_names = {"floor", "ceiling", "back", "left", "right", "short block", "tall block"};
    const Vec3 white = {0.725f, 0.71f, 0.68f}, red = {0.63f, 0.065f, 0.05f}, green = {0.14f, 0.45f, 0.091f};
    const auto wall = [&](Vec3 origin, Vec3 u, Vec3 v, Vec3 normal, uint32_t object, Vec3 rgb) {
      const size_t first = m.corner_position.size() / 3;
      AddQuadGrid(m, origin, u, v, 4, 4, normal, object);
      Paint(m, first, rgb);
    };
    wall({-1, 0, -1}, {2, 0, 0}, {0, 0, 2}, {0, 1, 0}, 0, white);
    wall({-1, 2, -1}, {2, 0, 0}, {0, 0, 2}, {0, -1, 0}, 1, white);
    wall({-1, 0, -1}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, 2, white);
    wall({-1, 0, -1}, {0, 0, 2}, {0, 2, 0}, {1, 0, 0}, 3, red);
    wall({1, 0, -1}, {0, 0, 2}, {0, 2, 0}, {-1, 0, 0}, 4, green);
    size_t first = m.corner_position.size() / 3;
    AddBlock(m, 0.33f, 0.3f, 0.3f, 0.6f, -17, 5);
    Paint(m, first, white);
    first = m.corner_position.size() / 3;
    AddBlock(m, -0.33f, -0.35f, 0.3f, 1.2f, 17, 6);
    Paint(m, first, white);
    Camera camera;
    camera.eye = {0, 1.0f, 0.98f};
    camera.target = {0, 0.8f, -1};
    camera.fov_degrees = 78;
    m.camera = camera;
  } else if (name == "sphere-on-plane") {
    m.object_names = {"ground", "sphere"};
    AddGround(m, 0);
    AddSphere(m, {0, 0.35f, 0}, 0.35f, 2, 1);
  } else if (name == "sphere") {
    m.object_names = {"sphere"};
    AddSphere(m, {0, 0, 0}, 1.0f, 3, 0);
  } else if (name == "integrating-sphere") {
    // The closed-form test of interreflection (docs/METHOD.md): an opening of a tenth of the area.
    m.object_names = {"integrating sphere"};
    AddIntegratingSphere(m, 0.1f, 40, 96, 0);
  } else {
    return InvalidInput("builtin:" + name + ": no such built-in scene (" + BuiltinSceneNames() + ")");
  }
  return m;
}

}  // namespace prt

#include "pipeline/core/scene.h"

#include <algorithm>
#include <cmath>

namespace prt {

double Norm(const float* t, size_t stride) {
  double s = 0;
  for (size_t i = 0; i < stride; ++i) s += double(t[i]) * t[i];
  return std::sqrt(s);
}

double LargestNorm(const Transfer& transfer) {
  double largest = 0;
  const size_t stride = transfer.stride(), vertices = stride ? transfer.coeffs.size() / stride : 0;
  for (size_t v = 0; v < vertices; ++v) largest = std::max(largest, Norm(transfer.vertex(v), stride));
  return largest;
}

float Bounds::diagonal() const {
  const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Bounds ComputeBounds(std::span<const float> positions) {
  Bounds b;
  if (positions.empty()) return b;
  for (int a = 0; a < 3; ++a) b.lo[a] = b.hi[a] = positions[a];
  for (size_t i = 0; i < positions.size(); i += 3) {
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], positions[i + a]);
      b.hi[a] = std::max(b.hi[a], positions[i + a]);
    }
  }
  return b;
}

double TriangleArea(const Scene& scene, size_t t) {
  const float* p[3];
  for (int k = 0; k < 3; ++k) p[k] = &scene.positions[3 * size_t(scene.triangles[3 * t + k])];
  const std::array<double, 3> n = TriangleNormal(p[0], p[1], p[2]);
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

void MidpointAttributes(const Scene& scene, uint32_t va, uint32_t vb, float pos[3], float normal[3],
                        float albedo[3]) {
  const float *a = &scene.positions[3 * size_t(va)], *b = &scene.positions[3 * size_t(vb)];
  const float *na = &scene.normals[3 * size_t(va)], *nb = &scene.normals[3 * size_t(vb)];
  const float *ca = &scene.albedo[3 * size_t(va)], *cb = &scene.albedo[3 * size_t(vb)];
  // Written symmetrically in a and b, so both orders give the same bits.
  float n[3];
  for (int i = 0; i < 3; ++i) {
    pos[i] = 0.5f * (a[i] + b[i]);
    n[i] = na[i] + nb[i];
    albedo[i] = 0.5f * (ca[i] + cb[i]);
  }
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int i = 0; i < 3; ++i) normal[i] = len > 0 ? n[i] / len : na[i];
}

Status CheckCamera(const Camera& c) {
  double forward[3], up2 = 0, f2 = 0;
  for (int a = 0; a < 3; ++a) {
    for (float x : {c.eye[a], c.target[a], c.up[a]})
      if (!std::isfinite(x) || std::abs(x) > 1e15f)
        return InvalidInput("camera: coordinates must be finite numbers of at most 1e15 in size");
    forward[a] = double(c.target[a]) - c.eye[a];
    f2 += forward[a] * forward[a];
    up2 += double(c.up[a]) * c.up[a];
  }
  if (!(f2 > 0)) return InvalidInput("camera: the eye is at the target");
  if (!(up2 > 0)) return InvalidInput("camera: the up vector has zero length");
  const double cross[3] = {forward[1] * c.up[2] - forward[2] * c.up[1],
                           forward[2] * c.up[0] - forward[0] * c.up[2],
                           forward[0] * c.up[1] - forward[1] * c.up[0]};
  if (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2] <= 1e-12 * f2 * up2)
    return InvalidInput("camera: the up vector is along the view direction; give one across it");
  if (!(c.fov_degrees > 1 && c.fov_degrees < 179))
    return InvalidInput("camera: the field of view must be in (1, 179) degrees");
  return Status::Ok();
}

std::array<double, 3> R2Barycentrics(uint64_t i) {
  double u = std::fmod(0.5 + double(i) * 0.7548776662466927, 1.0),
         v = std::fmod(0.5 + double(i) * 0.5698402909980532, 1.0);
  if (u + v > 1) u = 1 - u, v = 1 - v;
  return {1 - u - v, u, v};
}

void SurfaceAttributes(const Scene& scene, size_t t, const float b[3], float position[3], float normal[3],
                       float albedo[3]) {
  const uint32_t* corner = &scene.triangles[3 * t];
  for (int a = 0; a < 3; ++a) position[a] = normal[a] = albedo[a] = 0;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) {
      position[a] += b[k] * scene.positions[3 * size_t(corner[k]) + a];
      normal[a] += b[k] * scene.normals[3 * size_t(corner[k]) + a];
      albedo[a] += b[k] * scene.albedo[3 * size_t(corner[k]) + a];
    }
  const float len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  for (int a = 0; a < 3; ++a)
    normal[a] = len > 0 ? normal[a] / len : scene.normals[3 * size_t(corner[0]) + a];
}

bool Scene::has_occluders() const {
  return std::any_of(object_occluder.begin(), object_occluder.end(), [](uint8_t o) { return o != 0; });
}

Scene WithSceneFields(const Scene& scene) {
  Scene out;
  out.object_names = scene.object_names;
  out.camera = scene.camera;
  out.materials = scene.materials;
  out.images = scene.images;
  out.specular_brdf = scene.specular_brdf;
  return out;
}

void AppendVertex(const Scene& from, uint32_t v, Scene& to) {
  const auto row = [v](const std::vector<float>& a, std::vector<float>& b, size_t width) {
    if (!a.empty()) b.insert(b.end(), a.begin() + long(width * v), a.begin() + long(width * (v + 1)));
  };
  row(from.positions, to.positions, 3);
  row(from.normals, to.normals, 3);
  row(from.albedo, to.albedo, 3);
  to.object_id.push_back(from.object_id[v]);
  row(from.uv, to.uv, 2);
  if (!from.material.empty()) to.material.push_back(from.material[v]);
  row(from.specular, to.specular, 4);
  row(from.lightmap_uv, to.lightmap_uv, 2);
}

Transfer PickRows(const Transfer& transfer, std::span<const uint32_t> rows) {
  Transfer out = {
      .lmax = transfer.lmax, .channels = transfer.channels, .bounces = transfer.bounces, .coeffs = {}};
  out.coeffs = PickRows(transfer.coeffs, transfer.stride(), rows);
  return out;
}

Scene WithoutOccluders(const Scene& scene, const Transfer& transfer, Transfer& visible_transfer,
                       std::vector<uint32_t>* kept) {
  std::vector<uint32_t> rows;
  Scene out = WithSceneFields(scene);
  std::vector<uint32_t> renumbered(scene.vertex_count(), UINT32_MAX);
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (scene.occluder_triangle(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = scene.triangles[3 * t + size_t(k)];
      if (renumbered[v] == UINT32_MAX) {
        renumbered[v] = uint32_t(out.vertex_count());
        rows.push_back(v);
        AppendVertex(scene, v, out);
      }
      out.triangles.push_back(renumbered[v]);
    }
  }
  visible_transfer = PickRows(transfer, rows);
  if (kept) *kept = std::move(rows);
  return out;
}

}  // namespace prt

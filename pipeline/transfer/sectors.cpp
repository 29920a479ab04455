#include "pipeline/transfer/sectors.h"

#include <algorithm>
#include <cmath>

namespace prt {

void PointSectors::Add(const float step_into[3], float weight) {
  step.insert(step.end(), step_into, step_into + 3);
  const float before = cumulative.size() > begin.back() ? cumulative.back() : 0.0f;
  cumulative.push_back(before + weight);
}

void PointSectors::EndPoint() {
  const uint32_t first = begin.back(), end = uint32_t(cumulative.size());
  if (end > first) {
    const float total = cumulative[end - 1];
    for (uint32_t s = first; s < end; ++s) cumulative[s] = total > 0 ? cumulative[s] / total : 1.0f;
    cumulative[end - 1] = 1.0f;
  }
  begin.push_back(end);
}

PointSectors PickSectors(const PointSectors& all, std::span<const uint32_t> points) {
  PointSectors out;
  for (const uint32_t p : points) {
    const uint32_t first = all.begin[p], end = all.begin[p + 1];
    out.step.insert(out.step.end(), all.step.begin() + 3 * ptrdiff_t(first),
                    all.step.begin() + 3 * ptrdiff_t(end));
    out.cumulative.insert(out.cumulative.end(), all.cumulative.begin() + first, all.cumulative.begin() + end);
    out.begin.push_back(uint32_t(out.cumulative.size()));
  }
  return out;
}

void SectorStep(const float p[3], const float target[3], float offset, float step[3]) {
  const float d[3] = {target[0] - p[0], target[1] - p[1], target[2] - p[2]};
  const float length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const float scale = length > 0 ? std::min(0.5f * offset, 0.25f * length) / length : 0.0f;
  for (int a = 0; a < 3; ++a) step[a] = d[a] * scale;
}

PointSectors VertexSectors(const Scene& scene, size_t first, float offset) {
  // Incident faces per vertex as CSR, filled in triangle order so the sectors are deterministic.
  const size_t vertices = scene.vertex_count(), points = vertices > first ? vertices - first : 0;
  std::vector<uint32_t> start(points + 1, 0);
  for (uint32_t v : scene.triangles)
    if (v >= first) ++start[v - first + 1];
  for (size_t i = 0; i < points; ++i) start[i + 1] += start[i];
  std::vector<uint32_t> face(start.back()), fill(start.begin(), start.end() - 1);
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k)
      if (const uint32_t v = scene.triangles[3 * t + k]; v >= first)
        face[fill[v - first]++] = uint32_t(t) * 3 + k;
  PointSectors s;
  s.begin.reserve(points + 1);
  s.step.reserve(3 * face.size());
  s.cumulative.reserve(face.size());
  for (size_t i = 0; i < points; ++i) {
    const float* p = &scene.positions[3 * (first + i)];
    for (uint32_t f = start[i]; f < start[i + 1]; ++f) {
      const size_t t = face[f] / 3;
      const int k = int(face[f] % 3);
      AddCornerSector(p, &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 1) % 3])],
                      &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 2) % 3])], offset, s);
    }
    s.EndPoint();
  }
  return s;
}

void AddCornerSector(const float p[3], const float q[3], const float r[3], float offset,
                     PointSectors& sectors) {
  double e1[3], e2[3], l1 = 0, l2 = 0, dot = 0;
  float centroid[3];
  for (int a = 0; a < 3; ++a) {
    e1[a] = double(q[a]) - p[a], e2[a] = double(r[a]) - p[a];
    l1 += e1[a] * e1[a], l2 += e2[a] * e2[a], dot += e1[a] * e2[a];
    centroid[a] = (p[a] + q[a] + r[a]) / 3;
  }
  const double angle = l1 > 0 && l2 > 0 ? std::acos(std::clamp(dot / std::sqrt(l1 * l2), -1.0, 1.0)) : 0.0;
  if (!(angle > 0)) return;
  float step[3];
  SectorStep(p, centroid, offset, step);
  sectors.Add(step, float(angle));
}

void AddEdgeSectors(const float m[3], const float a[3], const float b[3], const float c[3], float offset,
                    PointSectors& sectors) {
  AddCornerSector(m, c, a, offset, sectors);  // (a, m, c) at m
  AddCornerSector(m, b, c, offset, sectors);  // (m, b, c) at m
}

}  // namespace prt

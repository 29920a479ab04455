#include "pipeline/refine/bisection.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <boost/container/small_vector.hpp>
#include <cmath>
#include <cstring>

#include "pipeline/refine/predicates.h"

namespace prt {
namespace {
constexpr uint32_t kNone = UINT32_MAX;
}  // namespace

Bisection::Bisection(Scene& scene) : scene_(scene) {
  // Position ids: vertices with bit-identical positions share one, numbered in order of each
  // position's first vertex. Sorting by (bits, vertex id) puts every position's vertices together,
  // its first vertex leading.
  const uint32_t vertices = uint32_t(scene_.vertex_count());
  const auto bits = [&](uint32_t v) {
    std::array<uint32_t, 3> b;
    std::memcpy(b.data(), Pos(v), 12);
    return b;
  };
  std::vector<uint32_t> order(vertices);
  for (uint32_t v = 0; v < vertices; ++v) order[v] = v;
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ba = bits(a), bb = bits(b);
    return ba != bb ? ba < bb : a < b;
  });
  std::vector<uint32_t> first_of(vertices);  // the lowest vertex id at v's position
  for (size_t i = 0; i < order.size(); ++i)
    first_of[order[i]] = i > 0 && bits(order[i]) == bits(order[i - 1]) ? first_of[order[i - 1]] : order[i];
  position_id_.resize(vertices);
  for (uint32_t v = 0; v < vertices; ++v)
    position_id_[v] = first_of[v] == v ? position_count_++ : position_id_[first_of[v]];
  const uint32_t triangles = uint32_t(scene_.triangle_count());
  edges_.Reserve(size_t(triangles) * 3 / 2 + 16);  // most edges are shared by two triangles
  for (uint32_t t = 0; t < triangles; ++t)
    for (int k = 0; k < 3; ++k) AddEdge(t, k);
  version_.assign(triangles, 0);
  depth_.assign(triangles, 0);
  frozen_.assign(triangles, 0);
  parent_.resize(triangles);
  for (uint32_t t = 0; t < triangles; ++t) parent_[t] = t;
}

uint64_t Bisection::EdgeKey(uint32_t t, int k) const {
  return PairKey(position_id_[Corner(t, k)], position_id_[Corner(t, (k + 1) % 3)]);
}

double Bisection::EdgeLength2(uint32_t t, int k) const {
  const float *a = Pos(Corner(t, k)), *b = Pos(Corner(t, (k + 1) % 3));
  double s = 0;
  for (int i = 0; i < 3; ++i) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return s;
}

// The local index k of t's longest edge (k -> k+1); ties go to the smaller edge key, so that
// neighbours agree on which of two equal edges is "the" longest.
int Bisection::LongestEdge(uint32_t t) const {
  int best = 0;
  double best_len = EdgeLength2(t, 0);
  for (int k = 1; k < 3; ++k) {
    const double len = EdgeLength2(t, k);
    if (len > best_len || (len == best_len && EdgeKey(t, k) < EdgeKey(t, best))) best = k, best_len = len;
  }
  return best;
}

void Bisection::MidpointAttributes(uint32_t va, uint32_t vb, float pos[3], float normal[3],
                                   float albedo[3]) const {
  prt::MidpointAttributes(scene_, va, vb, pos, normal, albedo);
}

uint32_t Bisection::NewMidpointVertex(uint32_t va, uint32_t vb, uint32_t position_id) {
  float p[3], n[3], c[3];
  MidpointAttributes(va, vb, p, n, c);
  const uint32_t v = uint32_t(scene_.vertex_count());
  scene_.positions.insert(scene_.positions.end(), p, p + 3);
  scene_.normals.insert(scene_.normals.end(), n, n + 3);
  scene_.albedo.insert(scene_.albedo.end(), c, c + 3);
  scene_.object_id.push_back(scene_.object_id[va]);
  // A kept texture's coordinate halfway (the edge's two ends are copies of one material).
  if (!scene_.uv.empty())
    for (int a = 0; a < 2; ++a)
      scene_.uv.push_back(0.5f * (scene_.uv[2 * size_t(va) + a] + scene_.uv[2 * size_t(vb) + a]));
  if (!scene_.material.empty()) scene_.material.push_back(scene_.material[va]);
  // The input's specular halfway, as the albedo.
  if (!scene_.specular.empty())
    for (int a = 0; a < 4; ++a)
      scene_.specular.push_back(0.5f *
                                (scene_.specular[4 * size_t(va) + a] + scene_.specular[4 * size_t(vb) + a]));
  position_id_.push_back(position_id);
  return v;
}

bool Bisection::SplitEdge(uint64_t key, const NewVertexFn& on_new_vertex) {
  const EdgeTable::Triangles incident = edges_.Get(key);
  // Check every child of every incident triangle first: all or nothing.
  struct Plan {
    uint32_t t;
    int k;  // local index of the split edge
  };
  boost::container::small_vector<Plan, 2> plans;
  for (uint32_t t : incident) {
    int k = 0;
    while (EdgeKey(t, k) != key) ++k;
    plans.push_back({t, k});
    const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3), c = Corner(t, (k + 2) % 3);
    float m[3], n[3], al[3];
    MidpointAttributes(a, b, m, n, al);
    if (!SameOrientation(Pos(a), m, Pos(c), Pos(a), Pos(b), Pos(c)) ||
        !SameOrientation(m, Pos(b), Pos(c), Pos(a), Pos(b), Pos(c))) {
      for (uint32_t u : incident) {
        frozen_[u] = 1;
        ++version_[u];
      }
      ++refused_splits_;
      return false;
    }
  }
  edges_.Erase(key);
  const uint32_t mid_position = position_count_++;
  // One midpoint vertex per distinct vertex pair on the edge (copies along hard edges).
  boost::container::small_vector<std::pair<uint64_t, uint32_t>, 2> mids;
  for (const Plan& plan : plans) {
    const uint32_t t = plan.t;
    const int k = plan.k;
    const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3), c = Corner(t, (k + 2) % 3);
    const uint64_t pair = PairKey(a, b);
    uint32_t m = kNone;
    for (const auto& [p, v] : mids)
      if (p == pair) m = v;
    if (m == kNone) {
      m = NewMidpointVertex(std::min(a, b), std::max(a, b), mid_position);
      boost::container::small_vector<uint32_t, 4> opposite;
      for (const Plan& other : plans)
        if (PairKey(Corner(other.t, other.k), Corner(other.t, (other.k + 1) % 3)) == pair)
          opposite.push_back(Corner(other.t, (other.k + 2) % 3));
      on_new_vertex(m, std::min(a, b), std::max(a, b),
                    std::span<const uint32_t>(opposite.data(), opposite.size()));
      mids.push_back({pair, m});
    }
    // t = (a, b, c) becomes (a, m, c) and the new triangle u = (m, b, c), same orientation.
    const uint32_t u = uint32_t(scene_.triangle_count());
    const uint64_t bc = EdgeKey(t, (k + 1) % 3);
    scene_.triangles[3 * size_t(t)] = a;
    scene_.triangles[3 * size_t(t) + 1] = m;
    scene_.triangles[3 * size_t(t) + 2] = c;
    scene_.triangles.insert(scene_.triangles.end(), {m, b, c});
    version_.push_back(0);
    depth_.push_back(uint8_t(std::min(255, depth_[t] + 1)));
    depth_[t] = depth_[u];
    frozen_.push_back(0);
    parent_.push_back(t);
    edges_.Replace(bc, t, u);
    AddEdge(t, 0);  // (a, m)
    AddEdge(t, 1);  // (m, c), shared with u
    AddEdge(u, 0);  // (m, b)
    AddEdge(u, 2);  // (c, m); u's (b, c) took t's place above
    Touch(t);
    Touch(u);
  }
  ++splits_;
  return true;
}

void Bisection::OppositeCorners(uint32_t a, uint32_t b,
                                boost::container::small_vector<uint32_t, 4>& out) const {
  out.clear();
  const uint64_t pair = PairKey(a, b);
  for (uint32_t t : edges_.Get(PairKey(position_id_[a], position_id_[b])))
    for (int k = 0; k < 3; ++k)
      if (PairKey(Corner(t, k), Corner(t, (k + 1) % 3)) == pair) out.push_back(Corner(t, (k + 2) % 3));
}

bool Bisection::RefineTriangle(uint32_t t0, const NewVertexFn& on_new_vertex) {
  const uint32_t start_version = version_[t0];
  for (int guard = 0; guard < 4096 && version_[t0] == start_version; ++guard) {
    uint32_t t = t0;
    for (int step = 0;; ++step) {
      const uint64_t key = EdgeKey(t, LongestEdge(t));
      const EdgeTable::Triangles incident = edges_.Get(key);
      uint32_t next = kNone;
      for (uint32_t u : incident)
        if (u != t && EdgeKey(u, LongestEdge(u)) != key) {
          next = u;
          break;
        }
      if (next == kNone || step > 4096) {
        if (!SplitEdge(key, on_new_vertex)) {
          if (!frozen_[t0]) frozen_[t0] = 1, ++version_[t0];
          return false;
        }
        break;
      }
      t = next;
    }
  }
  return true;
}

}  // namespace prt

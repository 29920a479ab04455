// Conforming longest-edge bisection of a triangle mesh in place (Rivara's LEPP): a triangle is
// bisected only across an edge that is the longest of every triangle on it, after refining along
// the longest-edge path, so no T-junction ever forms and angles stay bounded.
//
// Connectivity is by position: vertex copies at one position (hard edges, seams between objects)
// count as the same corner, so a split reaches every copy and no crack opens. New vertices lie
// on their parent's flat triangle, with normal and albedo interpolated; what else a vertex
// carries (its transfer) is the caller's, through the new-vertex callback.
#pragma once

#include <boost/container/small_vector.hpp>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "pipeline/core/scene.h"
#include "pipeline/refine/edge_table.h"

namespace prt {

// Called once per new vertex `v`, the midpoint of vertices a < b, right after the split creates it;
// `opposite` holds the corner opposite the edge of every triangle on it (one per side).
using NewVertexFn =
    std::function<void(uint32_t v, uint32_t a, uint32_t b, std::span<const uint32_t> opposite)>;

class Bisection {
 public:
  // Builds the connectivity of `scene` (position ids, the edge table) from its positions and
  // triangles only. `scene` must outlive this object, and only this object may change its mesh.
  explicit Bisection(Scene& scene);

  // Refines along the longest-edge path until triangle `t` itself is bisected. False if an exact
  // orientation test refused a split (a child would be degenerate or flipped): the triangles
  // involved are frozen and never split again. Every triangle changed is reported by touched().
  bool RefineTriangle(uint32_t t, const NewVertexFn& on_new_vertex);

  // Squared length of triangle t's longest edge.
  double LongestEdgeLength2(uint32_t t) const { return EdgeLength2(t, LongestEdge(t)); }
  // How often t's ancestors were bisected (saturating at 255), and whether a split of it was refused.
  int depth(uint32_t t) const { return depth_[t]; }
  bool frozen(uint32_t t) const { return frozen_[t] != 0; }
  // The triangle t was cut from (t itself for the input's): a split of t keeps t as one child and
  // appends the other.
  uint32_t parent(uint32_t t) const { return parent_[t]; }
  // Bumped on every change of triangle t (split, frozen): a queue entry holding an older value is stale.
  uint32_t version(uint32_t t) const { return version_[t]; }

  // Triangles changed since the last ClearTouched, in order of change, possibly repeated.
  std::vector<uint32_t>& touched() { return touched_; }
  void ClearTouched() { touched_.clear(); }

  // Position, unit normal and albedo of the midpoint of vertices a and b; symmetric in a and b
  // to the bit.
  void MidpointAttributes(uint32_t a, uint32_t b, float position[3], float normal[3], float albedo[3]) const;

  // The corner opposite the edge between vertices a and b of every triangle that has that edge
  // (the same vertex ids, not only the same positions), in the edge table's order.
  void OppositeCorners(uint32_t a, uint32_t b, boost::container::small_vector<uint32_t, 4>& out) const;

  size_t splits() const { return splits_; }
  size_t refused_splits() const { return refused_splits_; }

 private:
  const float* Pos(uint32_t v) const { return &scene_.positions[3 * size_t(v)]; }
  uint32_t Corner(uint32_t t, int k) const { return scene_.triangles[3 * size_t(t) + k]; }
  uint64_t EdgeKey(uint32_t t, int k) const;
  double EdgeLength2(uint32_t t, int k) const;
  int LongestEdge(uint32_t t) const;
  void AddEdge(uint32_t t, int k) { edges_.Add(EdgeKey(t, k), t); }
  bool SplitEdge(uint64_t key, const NewVertexFn& on_new_vertex);
  uint32_t NewMidpointVertex(uint32_t a, uint32_t b, uint32_t position_id);
  void Touch(uint32_t t) {
    ++version_[t];
    touched_.push_back(t);
  }

  Scene& scene_;
  std::vector<uint32_t> position_id_;  // per vertex
  uint32_t position_count_ = 0;
  EdgeTable edges_;  // position edge -> triangles
  std::vector<uint32_t> version_;
  std::vector<uint8_t> depth_, frozen_;  // per triangle
  std::vector<uint32_t> parent_;          // per triangle
  std::vector<uint32_t> touched_;
  size_t splits_ = 0, refused_splits_ = 0;
};

}  // namespace prt

// The triangles on each edge of a mesh under refinement, keyed by the edge's 64-bit key. A flat
// table slot holds the key and up to two triangles, 16 bytes in all; an edge with more
// (non-manifold) keeps its triangles in a side list. Each edge's triangles stay in the order they
// were added, which the refiner's results depend on.
#pragma once

#include <boost/container/small_vector.hpp>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "pipeline/refine/flat_table.h"

namespace prt {

class EdgeTable {
  static constexpr uint32_t kNoTriangle = UINT32_MAX;
  static constexpr uint32_t kSpilled = UINT32_MAX - 1;  // `first` indexes spill_

  struct Pair {
    uint32_t first = kNoTriangle, second = kNoTriangle;
  };

  // A missing edge means the refiner's invariants broke: throw rather than read out of bounds.
  template <typename Self>
  static auto& At(Self& self, uint64_t key) {
    auto* p = self.table_.Find(key);
    if (!p) throw std::out_of_range("EdgeTable: no such edge");
    return *p;
  }

 public:
  using Triangles = boost::container::small_vector<uint32_t, 4>;

  // Makes room for `edges` edges without rehashing.
  void Reserve(size_t edges) { table_.Reserve(edges); }

  // Appends `triangle` to edge `key`'s triangles, adding the edge if it is new. `key` must not be
  // UINT64_MAX.
  void Add(uint64_t key, uint32_t triangle) {
    const auto [pair, added] = table_.Insert(key, {triangle, kNoTriangle});
    if (added) return;
    if (pair->second == kNoTriangle) {
      pair->second = triangle;
    } else if (pair->second == kSpilled) {
      spill_[pair->first].push_back(triangle);
    } else {
      spill_.push_back({pair->first, pair->second, triangle});
      *pair = {uint32_t(spill_.size() - 1), kSpilled};
    }
  }

  bool Contains(uint64_t key) const { return table_.Find(key) != nullptr; }

  // The triangles on edge `key`, in the order they were added. The edge must be present (else
  // std::out_of_range, as for Replace and Erase).
  Triangles Get(uint64_t key) const {
    const Pair& p = At(*this, key);
    if (p.second == kSpilled) return Triangles(spill_[p.first].begin(), spill_[p.first].end());
    if (p.second == kNoTriangle) return {p.first};
    return {p.first, p.second};
  }

  // Replaces `from` by `to` among edge `key`'s triangles, in place.
  void Replace(uint64_t key, uint32_t from, uint32_t to) {
    Pair& p = At(*this, key);
    if (p.second == kSpilled) {
      for (uint32_t& t : spill_[p.first])
        if (t == from) t = to;
      return;
    }
    if (p.first == from) p.first = to;
    if (p.second == from) p.second = to;
  }

  // Removes edge `key`.
  void Erase(uint64_t key) {
    const Pair& p = At(*this, key);
    if (p.second == kSpilled) spill_[p.first] = {};
    table_.Erase(key);
  }

  size_t size() const { return table_.size(); }

 private:
  FlatTable<Pair> table_;
  std::vector<std::vector<uint32_t>> spill_;
};

}  // namespace prt

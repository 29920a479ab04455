// The triangles on each edge of a mesh under refinement, keyed by the edge's 64-bit key: a flat
// open-addressing hash table (linear probing, backward-shift deletion, a power-of-two capacity at
// most three quarters full). A slot holds the key and up to two triangles, 16 bytes in all; an
// edge with more (non-manifold) keeps its triangles in a side list. Each edge's triangles stay in
// the order they were added, which the refiner's results depend on.
#pragma once

#include <boost/container/small_vector.hpp>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace prt {

class EdgeTable {
 public:
  using Triangles = boost::container::small_vector<uint32_t, 4>;

  // Makes room for `edges` edges without rehashing.
  void Reserve(size_t edges) {
    size_t capacity = 16;
    while (capacity * 3 < edges * 4) capacity *= 2;
    if (capacity > slots_.size()) Rehash(capacity);
  }

  // Appends `triangle` to edge `key`'s triangles, adding the edge if it is new. `key` must not be
  // UINT64_MAX.
  void Add(uint64_t key, uint32_t triangle) {
    if ((size_ + 1) * 4 > slots_.size() * 3) Rehash(slots_.empty() ? 16 : 2 * slots_.size());
    size_t i = Home(key);
    while (slots_[i].key != kEmpty && slots_[i].key != key) i = (i + 1) & mask_;
    Slot& s = slots_[i];
    if (s.key == kEmpty) {
      s = {key, triangle, kNoTriangle};
      ++size_;
    } else if (s.second == kNoTriangle) {
      s.second = triangle;
    } else if (s.second == kSpilled) {
      spill_[s.first].push_back(triangle);
    } else {
      spill_.push_back({s.first, s.second, triangle});
      s.first = uint32_t(spill_.size() - 1);
      s.second = kSpilled;
    }
  }

  bool Contains(uint64_t key) const { return Find(key) != kNotFound; }

  // The triangles on edge `key`, in the order they were added. The edge must be present (else
  // std::out_of_range, as for Replace and Erase).
  Triangles Get(uint64_t key) const {
    const Slot& s = slots_[At(key)];
    if (s.second == kSpilled) return Triangles(spill_[s.first].begin(), spill_[s.first].end());
    if (s.second == kNoTriangle) return {s.first};
    return {s.first, s.second};
  }

  // Replaces `from` by `to` among edge `key`'s triangles, in place. The edge must be present.
  void Replace(uint64_t key, uint32_t from, uint32_t to) {
    Slot& s = slots_[At(key)];
    if (s.second == kSpilled) {
      for (uint32_t& t : spill_[s.first])
        if (t == from) t = to;
      return;
    }
    if (s.first == from) s.first = to;
    if (s.second == from) s.second = to;
  }

  // Removes edge `key`, which must be present.
  void Erase(uint64_t key) {
    size_t hole = At(key);
    if (slots_[hole].second == kSpilled) spill_[slots_[hole].first] = {};
    // Backward shift: pull later slots of the same probe run into the hole when their home lies at
    // or before it, so that every key stays reachable from its home without tombstones.
    for (size_t j = (hole + 1) & mask_; slots_[j].key != kEmpty; j = (j + 1) & mask_) {
      const size_t home = Home(slots_[j].key);
      if (((j - home) & mask_) >= ((j - hole) & mask_)) {
        slots_[hole] = slots_[j];
        hole = j;
      }
    }
    slots_[hole] = Slot();
    --size_;
  }

  size_t size() const { return size_; }

 private:
  static constexpr uint64_t kEmpty = UINT64_MAX;
  static constexpr uint32_t kNoTriangle = UINT32_MAX;
  static constexpr uint32_t kSpilled = UINT32_MAX - 1;  // `first` indexes spill_
  static constexpr size_t kNotFound = SIZE_MAX;

  struct Slot {
    uint64_t key = kEmpty;
    uint32_t first = kNoTriangle, second = kNoTriangle;
  };

  // splitmix64's finalizer: edge keys are two small ids side by side, so their low bits alone
  // would crowd a few runs.
  size_t Home(uint64_t key) const {
    key ^= key >> 30;
    key *= 0xbf58476d1ce4e5b9ull;
    key ^= key >> 27;
    key *= 0x94d049bb133111ebull;
    key ^= key >> 31;
    return size_t(key) & mask_;
  }
  size_t Find(uint64_t key) const {
    if (slots_.empty()) return kNotFound;
    for (size_t i = Home(key);; i = (i + 1) & mask_) {
      if (slots_[i].key == key) return i;
      if (slots_[i].key == kEmpty) return kNotFound;
    }
  }
  // A missing edge means the refiner's invariants broke: throw rather than read out of bounds.
  size_t At(uint64_t key) const {
    const size_t i = Find(key);
    if (i == kNotFound) throw std::out_of_range("EdgeTable: no such edge");
    return i;
  }
  void Rehash(size_t capacity) {
    std::vector<Slot> old(capacity);
    old.swap(slots_);
    mask_ = capacity - 1;
    for (const Slot& s : old) {
      if (s.key == kEmpty) continue;
      size_t i = Home(s.key);
      while (slots_[i].key != kEmpty) i = (i + 1) & mask_;
      slots_[i] = s;
    }
  }

  std::vector<Slot> slots_;
  size_t mask_ = 0, size_ = 0;
  std::vector<std::vector<uint32_t>> spill_;
};

}  // namespace prt

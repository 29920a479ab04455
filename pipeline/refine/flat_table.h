// A flat hash table from 64-bit keys to small values, for refinement's per-edge state: open
// addressing with linear probing, backward-shift deletion (no tombstones), a power-of-two capacity
// at most three quarters full. Against std::unordered_map it stores no per-entry node: a slot is the
// key and the value side by side, so lookups touch one or two cache lines.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace prt {

template <typename Value>
class FlatTable {
 public:
  // Every key but this one can be stored.
  static constexpr uint64_t kEmptyKey = UINT64_MAX;

  // Makes room for `entries` entries without rehashing.
  void Reserve(size_t entries) {
    size_t capacity = 16;
    while (capacity * 3 < entries * 4) capacity *= 2;
    if (capacity > slots_.size()) Rehash(capacity);
  }

  // The value stored under `key`, or null. Safe from several threads while nothing inserts or
  // erases.
  const Value* Find(uint64_t key) const {
    const size_t i = Slot(key);
    return i == kNotFound ? nullptr : &slots_[i].value;
  }
  Value* Find(uint64_t key) {
    const size_t i = Slot(key);
    return i == kNotFound ? nullptr : &slots_[i].value;
  }

  // The value under `key`, first stored as `value` if the key is new (then `.second` is true). The
  // pointer holds until the next insertion or erasure.
  std::pair<Value*, bool> Insert(uint64_t key, const Value& value) {
    if ((size_ + 1) * 4 > slots_.size() * 3) Rehash(slots_.empty() ? 16 : 2 * slots_.size());
    size_t i = Home(key);
    while (slots_[i].key != kEmptyKey && slots_[i].key != key) i = (i + 1) & mask_;
    if (slots_[i].key == key) return {&slots_[i].value, false};
    slots_[i] = {key, value};
    ++size_;
    return {&slots_[i].value, true};
  }

  // Removes `key`; false if it was absent.
  bool Erase(uint64_t key) {
    size_t hole = Slot(key);
    if (hole == kNotFound) return false;
    // Backward shift: pull later entries of the same probe run into the hole when their home lies at
    // or before it, so that every key stays reachable from its home.
    for (size_t j = (hole + 1) & mask_; slots_[j].key != kEmptyKey; j = (j + 1) & mask_) {
      const size_t home = Home(slots_[j].key);
      if (((j - home) & mask_) >= ((j - hole) & mask_)) {
        slots_[hole] = slots_[j];
        hole = j;
      }
    }
    slots_[hole] = Entry();
    --size_;
    return true;
  }

  size_t size() const { return size_; }

 private:
  static constexpr size_t kNotFound = SIZE_MAX;
  struct Entry {
    uint64_t key = kEmptyKey;
    Value value{};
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
  size_t Slot(uint64_t key) const {
    if (slots_.empty()) return kNotFound;
    for (size_t i = Home(key);; i = (i + 1) & mask_) {
      if (slots_[i].key == key) return i;
      if (slots_[i].key == kEmptyKey) return kNotFound;
    }
  }
  void Rehash(size_t capacity) {
    std::vector<Entry> old(capacity);
    old.swap(slots_);
    mask_ = capacity - 1;
    for (const Entry& e : old) {
      if (e.key == kEmptyKey) continue;
      size_t i = Home(e.key);
      while (slots_[i].key != kEmptyKey) i = (i + 1) & mask_;
      slots_[i] = e;
    }
  }

  std::vector<Entry> slots_;
  size_t mask_ = 0, size_ = 0;
};

}  // namespace prt

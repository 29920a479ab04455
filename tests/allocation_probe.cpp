#include "tests/allocation_probe.h"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<size_t> largest{0};
}

namespace prt::testing {
void ResetLargestAllocation() { largest = 0; }
size_t LargestAllocation() { return largest; }
}  // namespace prt::testing

void* operator new(size_t n) {
  for (size_t seen = largest; n > seen && !largest.compare_exchange_weak(seen, n);) {
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

// Test helper: the largest single allocation through operator new since the last reset, the
// allocations of shared libraries (Draco) included. Linking allocation_probe.cpp into a test
// binary replaces the global operator new there.
#pragma once

#include <cstddef>

namespace prt::testing {

void ResetLargestAllocation();
size_t LargestAllocation();

}  // namespace prt::testing

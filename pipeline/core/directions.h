// The one deterministic set of sample directions shared by every vertex of a bake.
// Sharing the set (rather than drawing per vertex) means two points with the same normal and the
// same visibility get bit-identical transfer: an open flat region shows no noise for refinement to
// chase, and the error estimators see only real changes of the transfer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "prts/format.h"  // ShCoeffCount

namespace prt {

struct DirectionSet {
  int lmax = 0;
  // Unit directions, SoA: direction j is (x[j], y[j], z[j]).
  std::vector<float> x, y, z;
  // sh[j * coeff_count + k] = Y_k(direction j), so one direction's values are contiguous.
  std::vector<float> sh;
  double weight = 0;  // solid angle per direction: 4 pi / size()

  size_t size() const { return x.size(); }
  int coeff_count() const { return ShCoeffCount(lmax); }
};

// `count` directions of a spherical Fibonacci lattice (near-uniform on the whole sphere, low
// discrepancy) turned by a rotation drawn from `seed`, with their SH values up to `lmax`.
// A surface point sees about half of them above its horizon. Requires count >= 1.
DirectionSet MakeDirectionSet(int count, int lmax, uint64_t seed);

}  // namespace prt

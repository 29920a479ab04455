#include "pipeline/refine/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

#include "pipeline/core/scene.h"

namespace prt {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

Kernel::Point_3 P3(const float p[3]) { return {p[0], p[1], p[2]}; }

// The 2D point seen along `axis` (the two other coordinates, in cyclic order so that a triangle
// facing +axis stays counter-clockwise).
Kernel::Point_2 P2(const float p[3], int axis) { return {p[(axis + 1) % 3], p[(axis + 2) % 3]}; }

}  // namespace

bool IsDegenerate(const float a[3], const float b[3], const float c[3]) {
  return CGAL::collinear(P3(a), P3(b), P3(c));
}

bool SameOrientation(const float a[3], const float b[3], const float c[3], const float ra[3],
                     const float rb[3], const float rc[3]) {
  // The dominant axis of the reference normal (computed inexactly: only the choice of plane
  // depends on it, and any axis within 55 degrees of the normal keeps triangles non-degenerate).
  const std::array<double, 3> n = TriangleNormal(ra, rb, rc);
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) > std::abs(n[axis])) axis = i;
  const CGAL::Orientation ref = CGAL::orientation(P2(ra, axis), P2(rb, axis), P2(rc, axis));
  const CGAL::Orientation child = CGAL::orientation(P2(a, axis), P2(b, axis), P2(c, axis));
  return child != CGAL::COLLINEAR && child == ref && !IsDegenerate(a, b, c);
}

}  // namespace prt

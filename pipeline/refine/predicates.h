// Exact geometric predicates (CGAL's exact-predicates kernel). This header has no CGAL in it:
// CGAL stays inside predicates.cpp, the one translation unit that pays for its compile time.
#pragma once

namespace prt {

// True when a, b, c are exactly collinear (the triangle has zero area).
bool IsDegenerate(const float a[3], const float b[3], const float c[3]);

// True when triangle (a, b, c) is non-degenerate and turns the same way as the reference
// triangle (ra, rb, rc) once both are projected along the reference's dominant normal axis: the
// test that a child of a split is neither degenerate nor flipped relative to its parent.
bool SameOrientation(const float a[3], const float b[3], const float c[3], const float ra[3],
                     const float rb[3], const float rc[3]);

}  // namespace prt

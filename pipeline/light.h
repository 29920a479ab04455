// The light stage: an environment map projected onto SH, the coefficients a runtime multiplies
// with each vertex's transfer.
#pragma once

#include "pipeline/core/environment.h"

namespace prt {

// l_k = integral L(w) Y_k(w) dw, summed over pixels with their exact solid angles
// (2 pi / W) (cos theta0 - cos theta1), in double, rows in parallel and reduced in row order so
// the result does not depend on the thread count. O(W H lmax) time: the basis separates by rows in
// the map's own frame (light.cpp).
ShLight ProjectEnvironment(const Environment& env, int lmax);

}  // namespace prt

#pragma once
// The depth integration of eq. 2.4 with closure 2.5 (see docs/CLOSURE.md for the scheme).
#include "closure/problem.hpp"
#include "closure/solution.hpp"

namespace forceline::closure {

// Finite volumes on a lateral grid that follows the region's bounds (uniform in the mapped
// coordinate, an arbitrary-Lagrangian-Eulerian grid when a free surface moves), the
// Scharfetter-Gummel flux for u sigma - d(D sigma)/dx, and a theta step in depth.
Solution solve(const Problem& problem);

}  // namespace forceline::closure

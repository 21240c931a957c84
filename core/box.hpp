#pragma once
// The simulation box: bounds and periodic axes. On a periodic axis positions are wrapped
// into [lo, hi) at every neighbour rebuild and pair separations use the nearest image.
#include <array>
#include <cmath>

namespace forceline::core {

struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};

  double length(int a) const { return hi[a] - lo[a]; }

  // Wraps a coordinate on a periodic axis into [lo, hi).
  double wrap(int a, double v) const {
    if (!periodic[a]) return v;
    const double L = length(a);
    if (v >= hi[a]) {
      v -= L;
      if (v >= hi[a]) v = lo[a] + std::fmod(v - lo[a], L);
    } else if (v < lo[a]) {
      v += L;
      if (v < lo[a]) v = lo[a] + std::fmod(v - lo[a], L) + L;
      if (v >= hi[a]) v = lo[a];
    }
    return v;
  }
};

}  // namespace forceline::core

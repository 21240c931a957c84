#pragma once
// A tabulated field on a rectilinear grid in (lateral coordinate, depth), interpolated
// bilinearly and held constant beyond the first and last nodes. Plain arrays, so the
// command line can fill it from the reducers' drift output without closure/ knowing them.
#include <string>
#include <vector>

namespace forceline::closure {

struct Table {
  std::vector<double> x;       // lateral nodes, strictly increasing (x, r, or s = x/Rz)
  std::vector<double> z;       // depth nodes, strictly increasing; empty: independent of z
  std::vector<double> values;  // size x.size() * max(1, z.size()), depth-major: [iz * nx + ix]
  bool lateral_scaled_by_Rz = false;  // the x nodes are s = x / Rz (rained pile, eq. 2.7b)

  // Throws std::invalid_argument saying what is wrong (sizes, ordering, non-finite values).
  void validate() const;
  double operator()(double lateral, double depth) const;
};

}  // namespace forceline::closure

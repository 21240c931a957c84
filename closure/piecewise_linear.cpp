#include "closure/piecewise_linear.hpp"

#include <algorithm>

namespace forceline::closure {

double PiecewiseLinear::operator()(double depth) const {
  if (z.size() == 1 || depth <= z.front()) return v.front();
  if (depth >= z.back()) return v.back();
  const std::size_t i =
      static_cast<std::size_t>(std::upper_bound(z.begin(), z.end(), depth) - z.begin()) - 1;
  const double w = (depth - z[i]) / (z[i + 1] - z[i]);
  // Exact at the nodes, so a bound that reaches 0 at a node is exactly 0 there.
  return w == 0 ? v[i] : (w == 1 ? v[i + 1] : v[i] + w * (v[i + 1] - v[i]));
}

double PiecewiseLinear::slope(double depth) const {
  if (z.size() < 2 || depth < z.front() || depth >= z.back()) return 0.0;
  const std::size_t i =
      static_cast<std::size_t>(std::upper_bound(z.begin(), z.end(), depth) - z.begin()) - 1;
  return (v[i + 1] - v[i]) / (z[i + 1] - z[i]);
}

bool PiecewiseLinear::is_constant() const {
  return std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); });
}

}  // namespace forceline::closure

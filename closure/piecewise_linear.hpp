#pragma once
// A continuous piecewise-linear function of depth, clamped beyond its end nodes: the lateral
// bounds of the material (a pile's radius R_z, a peripheral silo's inner surface r_s(z)).
#include <vector>

namespace forceline::closure {

struct PiecewiseLinear {
  std::vector<double> z;  // strictly increasing nodes
  std::vector<double> v;  // values at the nodes

  static PiecewiseLinear constant(double value) { return {{0.0}, {value}}; }
  double operator()(double depth) const;
  // Slope on the piece that starts at or before depth (the right derivative); 0 if constant.
  double slope(double depth) const;
  bool is_constant() const;
};

}  // namespace forceline::closure

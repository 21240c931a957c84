#pragma once
// Drift velocity and diffusivity of the biased random walks (paper section 2.2, Appendix E,
// SPEC section 5): for a step from i down to j, dz = z_i - z_j > 0 and dx_perp the lateral
// displacement; u = <dx_perp>/<dz> binned where the step starts (axisymmetric: the
// component along e_r at the start, not the change of |r|); D = <(dx')^2>/(2 dz) per
// lateral component, dx' about the mean of the walks from the same start particle, fitted
// over its linear range.
#include <cstdint>
#include <vector>

#include "ensemble/reducers/bins.hpp"
#include "ensemble/reducers/random_walks.hpp"

namespace forceline::ensemble::reducers {

struct DriftField {
  BinGrid grid;
  std::vector<double> sum_dx, sum_dz;
  std::vector<std::int64_t> steps;

  explicit DriftField(const BinGrid& g)
      : grid(g), sum_dx(g.size(), 0.0), sum_dz(g.size(), 0.0), steps(g.size(), 0) {}
  void add(const Walks& w);
  // Sums and counts merge exactly (in the order of the calls).
  void merge(const DriftField& o);
  std::vector<double> u() const;  // NaN where no step started
};

struct Diffusivity {
  std::vector<double> depth;         // depth below the start particle
  std::vector<double> var_x, var_y;  // mean variance about the per-start mean
  std::vector<std::int64_t> groups;  // start particles contributing at that depth
  double D_x = 0, D_y = 0;           // slope / 2 of a straight fit over [fit_lo, fit_hi]
  double fit_lo = 0, fit_hi = 0;
};

// Walks must come in groups of `per_start` from the same start (monte_carlo_walks' order).
Diffusivity diffusivity(const Walks& w, int per_start, double depth_step, double max_depth,
                        double fit_lo, double fit_hi);

}  // namespace forceline::ensemble::reducers

#pragma once
// `forceline analyse`: streams over the static states of an ensemble (one state in memory
// at a time), reduces each into exact sums (fields, tractions, drift, diffusivity, weight
// balances) merged in realisation order, and writes one HDF5 file (schema in
// docs/FORMATS.md, "Analysis") plus CSV profiles in the closure's comparison layout. Where a
// realisation has deposition snapshots, their flow (flow.hpp) is reduced the same way.
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/drift.hpp"
#include "ensemble/reducers/fields.hpp"
#include "ensemble/reducers/flow.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble::reducers {

struct AnalysisOptions {
  double bin = 2.0;  // elemental volume, d_p x d_p
  NetworkOptions network;
  int walks_per_start = 20;  // Monte-Carlo walks per start particle
  int max_starts = 4000;     // start particles per state (evenly spread by height)
  std::uint64_t seed = 1;
  bool allow_not_static = false;
  double depth_window_lo = 0.2, depth_window_hi = 1.0;  // u(x) averaged over 0.2 H < z < H
  double fit_lo = -1, fit_hi = -1;                      // D fit range in depth; < 0: 0.1 H .. 0.6 H
  bool flow = true;          // reduce the snapshots beside each state (when there are any)
  double dense = 0.35;       // flow lines only where the solid fraction is at least this
  double surface_bin = 1.0;  // free-surface bins (d_p), for R_z of the cubic drift fit
};

struct Profile {
  std::vector<double> coordinate, value, stderr_;
};

// The ensemble's free surface: mean over states of ensemble::free_surface (highest sphere
// top per lateral bin, smoothed; Cartesian folded to |x|), heights above the base.
struct Surface {
  double bin = 1.0;
  std::vector<double> height_sum;
  std::vector<std::int64_t> states;  // states with grains in the bin
  std::vector<double> coordinate() const;
  std::vector<double> height() const;  // NaN where no state had grains
  // R_z: the lateral coordinate where the mean surface comes down to height z (the outermost
  // crossing, linear between bin centres; the last bin's edge below its height; 0 above).
  double radius_at(double z) const;
};

struct AnalysisResult {
  std::vector<std::string> states;
  BinGrid grid;
  bool planar = false;
  bool pile = false;
  double height = 0;  // fill height H: top of the highest occupied bin
  Fields fields;
  Tractions tractions;
  DriftField drift;
  Diffusivity diffusivity;
  // per state
  std::vector<double> balance_error, residual_fraction, walk_conservation, stranded_fraction;
  // per-realisation traction profiles for the standard errors, and the cross-section
  // integral of sigma_zz at each height (sum over the bins of a layer of sigma_zz x volume)
  std::vector<std::vector<double>> base_zz, base_cz, base_rw, wall_xz, wall_rw, layer_zz;
  Profile u_profile;  // u(c) averaged over the depth window
  std::vector<Line> force_lines, rw_lines;
  Surface surface;
  Flow flow;
  AnalysisResult(const BinGrid& g, const Experiment& e, ForceChoice line_force)
      : grid(g), fields(g), drift(g), flow(g, e, line_force) {}
};

AnalysisResult analyse_states(const Experiment& e, const std::vector<std::string>& states,
                              const AnalysisOptions& opt);

// Writes the HDF5 file (atomically) and CSV profiles beside it (prefix + "_NAME.csv").
void write_analysis(const std::string& path, const AnalysisResult& r, const AnalysisOptions& opt);

}  // namespace forceline::ensemble::reducers

#pragma once
// `forceline analyse`: streams over the static states of an ensemble (one state in memory
// at a time), reduces each into exact sums (fields, tractions, drift, diffusivity, weight
// balances) merged in realisation order, and writes one HDF5 file (schema in
// docs/FORMATS.md, "Analysis") plus CSV profiles in the closure's comparison layout.
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/drift.hpp"
#include "ensemble/reducers/fields.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble::reducers {

// A state file's contact network (the reducers' view).
ContactNetwork network_from_state(const ParticleState& s);

struct AnalysisOptions {
  double bin = 2.0;  // elemental volume, d_p x d_p
  NetworkOptions network;
  int walks_per_start = 20;  // Monte-Carlo walks per start particle
  int max_starts = 4000;     // start particles per state (evenly spread by height)
  std::uint64_t seed = 1;
  bool allow_not_static = false;
  double depth_window_lo = 0.2, depth_window_hi = 1.0;  // u(x) averaged over 0.2 H < z < H
  double fit_lo = -1, fit_hi = -1;                      // D fit range in depth; < 0: 0.1 H .. 0.6 H
};

struct Profile {
  std::vector<double> coordinate, value, stderr_;
};

struct AnalysisResult {
  std::vector<std::string> states;
  BinGrid grid;
  bool planar = false;
  double height = 0;  // fill height H: top of the highest occupied bin
  Fields fields;
  Tractions tractions;
  DriftField drift;
  Diffusivity diffusivity;
  // per state
  std::vector<double> balance_error, residual_fraction, walk_conservation, stranded_fraction;
  // per-realisation traction profiles for the standard errors
  std::vector<std::vector<double>> base_zz, base_cz, base_rw, wall_xz, wall_rw;
  Profile u_profile;  // u(c) averaged over the depth window
  std::vector<std::vector<std::pair<double, double>>> force_lines, rw_lines;
  explicit AnalysisResult(const BinGrid& g) : grid(g), fields(g), drift(g) {}
};

AnalysisResult analyse_states(const Experiment& e, const std::vector<std::string>& states,
                              const AnalysisOptions& opt);

// Writes the HDF5 file (atomically) and CSV profiles beside it (prefix + "_NAME.csv").
void write_analysis(const std::string& path, const AnalysisResult& r, const AnalysisOptions& opt);

}  // namespace forceline::ensemble::reducers

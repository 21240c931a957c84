#pragma once
// The closure stage: the closure (eqs. 2.4-2.6) built from the measured surface, the fitted
// drift, D and the walls' alpha, solved, its outputs rewritten in DIR/closure/ only when its
// configuration changed, and compared with the DEM's tractions, as are the random walks'.
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "closure/comparison.hpp"
#include "closure/config.hpp"
#include "closure/solution.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis_file.hpp"
#include "pipeline/fingerprints.hpp"
#include "pipeline/fit_stage.hpp"
#include "pipeline/geometry.hpp"
#include "pipeline/surface_stage.hpp"

namespace forceline::pipeline {

// The closure as built: its JSON (DIR/closure/closure.json) and the typed config read back.
struct BuiltClosure {
  std::string text;  // the JSON, as written
  closure::ClosureConfig config;
};

// `config_path` names the file in messages.
BuiltClosure build_closure(const ensemble::Experiment& e, const SurfaceResult& s,
                           const ensemble::reducers::DriftFit& fit, double D, double wall_alpha,
                           const std::string& config_path);

struct ClosureInputs {
  const ensemble::Experiment& experiment;
  const SurfaceResult& surface;
  const FitResult& fit;
  const ensemble::reducers::AnalysisFile& analysis;
  double wall_alpha_override = NAN;  // --wall-alpha; NaN: wall_condition_for decides
  std::string dir;                   // DIR
  std::string experiment_path;       // for the outputs' provenance
};

struct L2 {
  double l2 = 0, rms_dem = 0;
};

struct ClosureResult {
  WallCondition wall;
  closure::ClosureConfig config;
  closure::Solution solution;
  std::string fingerprint;                                // of the closure's JSON
  std::vector<closure::ComparisonRow> rows_dem, rows_rw;  // closure vs DEM, vs random walks
  std::map<std::string, L2> rw_vs_dem;                    // random walks vs DEM, by quantity
};

// rw_vs_dem: each random-walk profile against the DEM's of that quantity (one not all zero).
std::map<std::string, L2> compare_walks(const std::vector<closure::Observation>& rw,
                                        const std::vector<closure::Observation>& dem);

ClosureResult closure_stage(const ClosureInputs& in, Stamps& stamps);

}  // namespace forceline::pipeline

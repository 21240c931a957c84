#pragma once
// `forceline pipeline`: one experiment from JSON to figures. Stages, each skipped when its
// inputs have not changed since it last ran (a fingerprint of its inputs is kept in
// DIR/pipeline.json):
//   run       the ensemble (resumable; finished realisations are never redone)
//   analyse   DIR/analysis.h5 (force lines from normal forces, random walks, tractions,
//             drift, diffusivity) and DIR/analysis_total.h5 (force lines from total forces)
//   surface   the ensemble-mean free surface and the weight density the closure uses
//   fit       the drift profile fitted to the geometry's form of the paper (eqs. 2.7-2.9)
//   closure   DIR/closure/closure.json built from the measured surface, fit and D, solved,
//             and compared with the DEM and the random-walk tractions
//   figures   DIR/figures/*.png (scripts/plot_pipeline.py, Debian's python3-matplotlib)
//   summary   DIR/summary.md and DIR/pipeline_summary.json
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble/reducers/drift_fits.hpp"

namespace forceline::apps {

struct PipelineOptions {
  std::string experiment;  // EXPERIMENT.json
  std::string out;         // DIR
  std::int64_t realisations = -1;
  int threads = 0;
  ensemble::reducers::AnalysisOptions analysis;
  std::string drift_form;   // empty: from the geometry (see drift_form_for)
  double wall_alpha = NAN;  // the closure's alpha at silo walls; NaN: wall_condition_for
  bool figures = true;      // run the plotting script
  bool run = true;          // false (--no-run): analyse the finished realisations, run none
  std::string scripts_dir;  // where plot_pipeline.py is; empty: FORCELINE_SCRIPTS or the source tree
  const std::atomic<bool>* stop = nullptr;
};

// The closure's condition at a silo's side walls, eq. 2.6: alpha = -D dsigma_zz/dx / (u
// sigma_zz) there, so the wall carries sigma_xz = (1 + alpha) u sigma_zz. Frictionless walls:
// alpha = -1 (no shear). Frictional walls: the paper's alpha = 0 (no diffusive flux), unless
// the fitted drift at the wall, u(R), points away from it: then alpha = 0 would have the wall
// pull the grains down (sigma_xz < 0), and alpha = -1, the least it can carry, is taken.
// `override_alpha` (finite: --wall-alpha) wins. Piles have no side walls: alpha is unused.
struct WallCondition {
  double alpha = 0;
  double u_wall = NAN;  // the fitted drift at the wall (NaN where not read)
  std::string reason;
};
WallCondition wall_condition_for(const ensemble::Experiment& e,
                                 const ensemble::reducers::DriftFit& fit,
                                 double override_alpha = NAN);

// Returns the exit code: 0 done; 3 some realisations were not static or (--no-run) not
// finished (analysed without them); 4 the figures could not be made (everything else done); 1
// failures; 128 + signal when interrupted.
int run_pipeline(const PipelineOptions& options);

}  // namespace forceline::apps

#pragma once
// `forceline pipeline`: one experiment from JSON to figures. Stages, each skipped when its
// inputs have not changed since it last ran (a fingerprint of its inputs is kept in
// DIR/pipeline.json):
//   run       the ensemble (resumable; finished realisations are never redone)  run_stage.hpp
//   analyse   DIR/analysis.h5 (force lines from normal forces, random walks, tractions,
//             drift, diffusivity) and DIR/analysis_total.h5 (force lines from total
//             forces)                                                          analyse_stage.hpp
//   surface   the ensemble-mean free surface and the weight density the closure uses
//                                                                              surface_stage.hpp
//   fit       the drift profile fitted to the geometry's form of the paper (eqs. 2.7-2.9)
//                                                                                  fit_stage.hpp
//   closure   DIR/closure/closure.json built from the measured surface, fit and D, solved,
//             and compared with the DEM and the random-walk tractions        closure_stage.hpp
//   figures   DIR/figures/*.png (scripts/plot_pipeline.py)                   figures_stage.hpp
//   summary   DIR/summary.md and DIR/pipeline_summary.json                   summary_stage.hpp
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis.hpp"

namespace forceline::pipeline {

struct PipelineOptions {
  // the run stage's: EXPERIMENT.json, DIR, realisations, threads, --max-time, --stop-energy
  // and the stop flag, as `forceline run` takes them
  ensemble::EnsembleOptions ensemble;
  ensemble::reducers::AnalysisOptions analysis;
  std::string drift_form;   // empty: from the geometry (see drift_form_for)
  double wall_alpha = NAN;  // the closure's alpha at silo walls; NaN: from the walls and
                            // the fitted drift (wall_condition_for)
  bool figures = true;      // run the plotting script
  bool run = true;          // false (--no-run): analyse the finished realisations, run none
  // the drift is fitted on the profile's bins with lo <= x <= hi only (distance from the
  // axis or centre line; --drift-range LO:HI); unset: every bin
  std::optional<std::array<double, 2>> drift_range;
  std::string scripts_dir;  // where plot_pipeline.py is (the caller's default)
};

// The drift form the options choose for the experiment; throws std::invalid_argument for a
// form, or a --drift-range, that does not apply.
std::string checked_drift_form(const PipelineOptions& o, const ensemble::Experiment& e);

// Returns the exit code: 0 done; 3 some realisations were not static or (--no-run) not
// finished (analysed without them); 4 the figures could not be made (everything else done); 1
// failures; 130 when interrupted.
int run_pipeline(const PipelineOptions& options);

}  // namespace forceline::pipeline

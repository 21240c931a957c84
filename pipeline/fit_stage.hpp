#pragma once
// The fit stage: the analysis' drift profile (a Cartesian one folded onto x > 0), every form
// of the geometry fitted to it (eqs. 2.7-2.9; the pile's cubic, eq. 2.7b, as the analysis
// fitted it), the chosen one, and the measured diffusivity D_x, D_y with the D the closure
// takes (the closure's own default where the measured one is unusable).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis_file.hpp"
#include "ensemble/reducers/drift_fits.hpp"

namespace forceline::pipeline {

struct DriftProfile {
  std::vector<double> c, u;
};

// u(c) of the analysis; a Cartesian profile over -R..R is folded onto c > 0 as the odd part
// (u(c) - u(-c)) / 2, the drift of a symmetric packing being odd in x.
DriftProfile fold_drift_profile(const std::vector<double>& c, const std::vector<double>& u,
                                bool axisym);

// D of closure::Problem{} (the paper's value for every case), taken where the measured D is
// not positive and finite.
double fallback_diffusivity();

struct FitInputs {
  const ensemble::Experiment& experiment;
  const ensemble::reducers::AnalysisFile& analysis;
  std::string analysis_path;                         // for messages
  std::string form;                                  // the chosen form (checked by the caller)
  std::optional<std::array<double, 2>> drift_range;  // fit on lo <= x <= hi only
  double bin = 2;  // the analysis' bin, for the advice when no fit is possible
};

struct FitResult {
  DriftProfile profile;                            // every bin (drift_fits.json)
  std::vector<ensemble::reducers::DriftFit> fits;  // every form that could be fitted
  ensemble::reducers::DriftFit chosen;
  double R = 0;            // the forms' scale: the lateral extent
  double D = 0, D_y = 0;   // measured
  double D_closure = 0;    // D, or fallback_diffusivity() where D is unusable
  std::string range_text;  // "lo <= x <= hi" with --drift-range, else ""
  std::string bound_note;  // a warning where the chosen b ran to its search bound
};

// Prints the fits that fail (stderr) and the stage's lines; throws when the chosen form
// cannot be fitted, saying what to change.
FitResult fit_stage(const FitInputs& in);

// DIR/drift_fits.json: the folded profile, every fit, D_x and D_y.
void write_drift_fits(const std::string& path, const FitResult& r, const std::string& form,
                      const std::optional<std::array<double, 2>>& drift_range);

}  // namespace forceline::pipeline

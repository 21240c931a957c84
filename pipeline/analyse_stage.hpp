#pragma once
// The analyse stage: DIR/analysis.h5 (force lines from normal forces, random walks,
// tractions, drift, diffusivity) and DIR/analysis_total.h5 (force lines from total forces,
// for fig. 9), redone only when the states or the settings changed.
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "pipeline/fingerprints.hpp"

namespace forceline::pipeline {

struct AnalyseInputs {
  const ensemble::Experiment& experiment;
  const std::vector<std::string>& states;
  std::string dir;  // DIR
  ensemble::reducers::AnalysisOptions options;
  std::string states_text;  // for the stage's line
};

struct AnalyseResult {
  std::string analysis, analysis_total;  // the files' paths
  std::string fingerprint;               // of the stage's inputs (the figures' depend on it)
};

AnalyseResult analyse_stage(const AnalyseInputs& in, Stamps& stamps);

}  // namespace forceline::pipeline

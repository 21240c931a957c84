#pragma once
// The summary stage: DIR/pipeline_summary.json (the numbers) and DIR/summary.md (the same
// for a reader, with the figures), from every stage's result.
#include <array>
#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "closure/comparison.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis_file.hpp"
#include "pipeline/closure_stage.hpp"
#include "pipeline/fit_stage.hpp"
#include "pipeline/run_stage.hpp"
#include "pipeline/surface_stage.hpp"

namespace forceline::pipeline {

// Per-realisation numbers of DIR/summary.json (the run's), over the realisations analysed.
struct RunStatistics {
  std::vector<double> packing_fraction, coordination, coordination_no_rattlers, angle, wall_seconds,
      particles;
  double wall_total = 0;  // the realisations' wall seconds, summed
};

RunStatistics read_run_statistics(const std::string& dir, bool allow_not_static);

// The static test each analysed state passed (the experiment's, or a run's --stop-energy
// from the start or from a time limit on) with the realisations that passed it.
std::map<std::string, std::vector<long long>> static_tests(const ensemble::Experiment& e,
                                                           const RunResult& run);

struct SummaryInputs {
  std::string experiment_path, out;
  const ensemble::Experiment& experiment;
  const RunResult& run;
  const SurfaceResult& surface;
  const std::string& form;
  const std::optional<std::array<double, 2>>& drift_range;
  const FitResult& fit;
  const ClosureResult& closure;
  const ensemble::reducers::AnalysisFile& analysis;
  const RunStatistics& statistics;
  const std::vector<std::string>& figures;
  std::chrono::steady_clock::time_point start;  // of this invocation
};

nlohmann::json rows_json(const std::vector<closure::ComparisonRow>& rows);
nlohmann::json summary_json(const SummaryInputs& in);
std::string summary_markdown(const SummaryInputs& in);

// Writes both and prints the stage's line.
void summary_stage(const SummaryInputs& in);

}  // namespace forceline::pipeline

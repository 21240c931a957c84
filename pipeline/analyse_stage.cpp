#include "pipeline/analyse_stage.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "ensemble/state_file.hpp"
#include "pipeline/text.hpp"

namespace forceline::pipeline {

namespace {

namespace fs = std::filesystem;
using ensemble::reducers::AnalysisOptions;

std::string options_text(const AnalysisOptions& a) {
  return "bin " + num(a.bin) + " walks " + std::to_string(a.walks_per_start) + " starts " +
         std::to_string(a.max_starts) + " seed " + std::to_string(a.seed) + " walk_force " +
         std::to_string(static_cast<int>(a.network.walk_force)) + " line_force " +
         std::to_string(static_cast<int>(a.network.line_force)) + " window " +
         num(a.depth_window_lo) + " " + num(a.depth_window_hi) + " fit " + num(a.fit_lo) + " " +
         num(a.fit_hi);
}

}  // namespace

AnalyseResult analyse_stage(const AnalyseInputs& in, Stamps& stamps) {
  const fs::path dir(in.dir);
  AnalyseResult r;
  r.analysis = (dir / "analysis.h5").string();
  r.analysis_total = (dir / "analysis_total.h5").string();
  const std::string states_fp = files_fingerprint(in.states, dir);
  AnalysisOptions total_opt = in.options;
  total_opt.network.line_force = ensemble::reducers::ForceChoice::total;
  r.fingerprint = hex(fnv1a(states_fp + options_text(in.options) + options_text(total_opt) +
                            ensemble::code_version()));
  if (stamps.matches("analyse", r.fingerprint, {r.analysis, r.analysis_total})) {
    std::printf("pipeline: [analyse] up to date (%s)\n", in.states_text.c_str());
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("pipeline: [analyse] %s\n", in.states_text.c_str());
  std::fflush(stdout);
  const auto normal = ensemble::reducers::analyse_states(in.experiment, in.states, in.options);
  ensemble::reducers::write_analysis(r.analysis, normal, in.options);
  const auto total = ensemble::reducers::analyse_states(in.experiment, in.states, total_opt);
  ensemble::reducers::write_analysis(r.analysis_total, total, total_opt);
  stamps.record("analyse", r.fingerprint, seconds_since(t0));
  return r;
}

}  // namespace forceline::pipeline

#pragma once
// The run stage: the ensemble run (resumable; finished realisations are never redone) or,
// with --no-run, summarised as it stands; then the states the analysis takes.
#include <map>
#include <string>
#include <vector>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::pipeline {

struct RunInputs {
  ensemble::EnsembleOptions ensemble;  // `resume` is set from `run`
  bool run = true;                     // false (--no-run): run none, take the finished ones
  bool allow_not_static = false;       // take the not static states too
};

struct RunResult {
  int exit_code = -1;           // >= 0: the pipeline stops with it (1 failures, 130 interrupted)
  int not_finished = 0;         // --no-run: realisations without a state yet, left out
  int not_static = 0;           // left out
  int not_static_analysed = 0;  // taken in by --allow-not-static
  std::vector<std::string> states;                         // DIR/realisation_*/state.h5, sorted
  std::map<std::string, ensemble::ParticleState> headers;  // of the states, for the summary
  std::string states_text;  // "2 static states", "... and 1 not static (--allow-not-static)"
};

// Prints the stage's lines; throws when no state is left to analyse.
RunResult run_stage(const RunInputs& in);

}  // namespace forceline::pipeline

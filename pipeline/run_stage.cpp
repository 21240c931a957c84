#include "pipeline/run_stage.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace forceline::pipeline {

namespace {

namespace fs = std::filesystem;

bool report_failures(const ensemble::EnsembleReport& rep) {
  for (const auto& oc : rep.outcomes)
    if (oc.status == ensemble::RealisationOutcome::Status::failed)
      std::fprintf(stderr, "pipeline: realisation %lld failed: %s\n",
                   static_cast<long long>(oc.index), oc.message.c_str());
  if (rep.failed > 0)
    std::fprintf(stderr, "pipeline: stopped after the run (%d realisations failed)\n", rep.failed);
  return rep.failed > 0;
}

// The ensemble run or summarised; sets exit_code where the pipeline stops.
void run_or_summarise(const RunInputs& in, RunResult& r) {
  ensemble::EnsembleOptions eo = in.ensemble;
  eo.resume = !in.run;  // --no-run: DIR must already hold the ensemble
  if (!in.run) {
    const auto rep = ensemble::summarise_ensemble(eo);
    r.not_finished = rep.interrupted;
    std::printf(
        "pipeline: [run] not run (--no-run): %d static, %d not static, %d not finished, %d "
        "failed\n",
        rep.done, rep.not_static, rep.interrupted, rep.failed);
    if (report_failures(rep)) r.exit_code = 1;
    return;
  }
  const auto rep = ensemble::run_ensemble(eo);
  std::printf(
      "pipeline: [run] %d static, %d not static, %d done earlier, %d failed, %d interrupted\n",
      rep.done, rep.not_static, rep.skipped, rep.failed, rep.interrupted);
  if (rep.interrupted > 0 || (eo.stop && eo.stop->load())) {
    std::fprintf(stderr, "pipeline: interrupted; rerun the same command to continue\n");
    r.exit_code = 130;
    return;
  }
  if (report_failures(rep)) r.exit_code = 1;
}

void collect_states(const RunInputs& in, RunResult& r) {
  for (const auto& entry : fs::directory_iterator(fs::path(in.ensemble.out))) {
    const auto name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("realisation_", 0) != 0) continue;
    const auto st = (entry.path() / "state.h5").string();
    if (!fs::exists(st)) continue;
    auto header = ensemble::read_state_header(st);
    const bool is_static = header.is_static;
    if (is_static || in.allow_not_static) {
      r.states.push_back(st);
      r.headers.emplace(st, std::move(header));
      if (!is_static) ++r.not_static_analysed;
    } else {
      ++r.not_static;
    }
  }
  const std::size_t n_static = r.states.size() - static_cast<std::size_t>(r.not_static_analysed);
  r.states_text = std::to_string(n_static) + (n_static == 1 ? " static state" : " static states") +
                  (r.not_static_analysed ? " and " + std::to_string(r.not_static_analysed) +
                                               " not static (--allow-not-static)"
                                         : "");
  std::sort(r.states.begin(), r.states.end());
  if (r.states.empty()) throw std::runtime_error(in.ensemble.out + ": no static state to analyse");
}

}  // namespace

RunResult run_stage(const RunInputs& in) {
  std::printf("pipeline: [run] %s -> %s\n", in.ensemble.experiment.c_str(),
              in.ensemble.out.c_str());
  std::fflush(stdout);
  RunResult r;
  run_or_summarise(in, r);
  if (r.exit_code >= 0) return r;
  collect_states(in, r);
  return r;
}

}  // namespace forceline::pipeline

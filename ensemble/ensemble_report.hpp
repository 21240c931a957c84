#pragma once
// What an ensemble run did to each of its realisations, and the run summary
// (summary.json, docs/FORMATS.md) built from their state files.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ensemble/experiment.hpp"

namespace forceline::ensemble {

struct RealisationOutcome {
  std::int64_t index = 0;
  enum class Status { done, skipped, failed, interrupted, not_static } status = Status::done;
  std::string message;
};

struct EnsembleReport {
  std::vector<RealisationOutcome> outcomes;  // the shard's realisations, in index order
  std::string summary_path;
  int done = 0, skipped = 0, failed = 0, interrupted = 0, not_static = 0;
  bool ok() const { return failed == 0 && interrupted == 0; }
};

// The run summary (summary.json, docs/FORMATS.md) of the realisations in `outcomes`, built
// from their state files in `dir`; `shard`/`shards` are recorded as given.
nlohmann::json ensemble_summary(const Experiment& e, const std::string& dir, std::int64_t n,
                                int shard, int shards,
                                const std::vector<RealisationOutcome>& outcomes, double run_wall);

// Realisations 0 .. n-1 as `dir` holds them: done or not static from each state.h5's
// header; where there is none, failed with the message `failures` has for it, else
// interrupted with `missing` as its message (not finished: never run, running, or stopped).
std::vector<RealisationOutcome> outcomes_on_disk(
    const std::string& dir, std::int64_t n, const std::map<std::int64_t, std::string>& failures,
    const std::string& missing);

}  // namespace forceline::ensemble

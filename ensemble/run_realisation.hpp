#pragma once
// One realisation of an ensemble run (run_ensemble): under its folder's lock, from its
// checkpoint or from scratch to its state file, checkpointed and snapshotted as it goes.
#include <cstdint>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/progress_display.hpp"

namespace forceline::ensemble {

struct RealisationContext {
  const Experiment& e;  // with model.threads = threads per realisation
  const EnsembleOptions& o;
  ProgressDisplay& display;
};

// Runs realisation k to its end, or to a stop (o.stop) with its checkpoint written; the
// errors of this realisation are its outcome's (failed), not thrown.
RealisationOutcome run_realisation(const RealisationContext& cx, std::int64_t k);

}  // namespace forceline::ensemble

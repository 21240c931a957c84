#pragma once
// A realisation's checkpoint on disk (schema in docs/FORMATS.md): everything needed to
// continue the run bitwise (the particles' checkpointed fields, core::SimulationState, the
// depositor and the run's progress). Written atomically and read with validation, as the
// state files are (ensemble/state_file.hpp).
#include <cstdint>
#include <string>

#include "core/particles.hpp"
#include "core/simulation_state.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble {

// Depositor state in a checkpoint.
struct DepositorState {
  std::int64_t inserted = 0, fills = 0, next_id = 1;
  double last_time = 0;
  std::string rng;  // std::mt19937_64 as text
};

struct Checkpoint {
  Provenance provenance;
  core::Particles particles;  // in the simulation's current order, checkpointed fields
  core::SimulationState dynamic;
  DepositorState depositor;
  RunProgress progress;
  double wall_seconds = 0;  // spent on this realisation so far
};

Checkpoint make_checkpoint(const RealisationRunner& r, Provenance prov, double wall_seconds);
void write_checkpoint(const std::string& path, const Checkpoint& c);
Checkpoint read_checkpoint(const std::string& path);

}  // namespace forceline::ensemble
